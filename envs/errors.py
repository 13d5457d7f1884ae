"""Exceptions raised by ``envs``. Every message says what was wrong and what is valid."""

from __future__ import annotations


class EnvsError(ValueError):
    """Base class of every error ``envs`` raises on bad input."""


class UnknownTaskError(EnvsError, KeyError):
    """A task name is not in the registry; the message lists the registered names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class SituationError(EnvsError):
    """A situation is outside its task's ranges, unreachable, or in collision at rest."""


class UnknownSituationSetError(EnvsError, KeyError):
    """A situation-set name is not one of the stored sets; the message lists them."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class MissingExtraError(EnvsError, ImportError):
    """An optional interface needs packages of an extra that is not installed; the message
    names the extra and the command that installs it."""
