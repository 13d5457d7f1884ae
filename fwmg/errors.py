"""Exceptions raised by fwmg. Every message says what was wrong and what is valid."""

from __future__ import annotations


class FwmgError(ValueError):
    """Base class of every error fwmg raises on bad input."""


class InvalidFrameError(FwmgError):
    """A task frame is malformed: ``A`` is not a rotation or ``b`` is not a 3-vector."""


class InvalidTrajectoryError(FwmgError):
    """Positions, orientations, gripper or time arrays are malformed."""


class InvalidDemonstrationError(FwmgError):
    """A set of demonstrations cannot be used together (e.g. different frame counts)."""


class NotFittedError(FwmgError):
    """A model was used before ``fit`` was called."""


class FitError(FwmgError):
    """Fitting failed or was given too little data."""


class DemoFileError(FwmgError):
    """A demonstration file is missing, corrupt or does not follow the schema."""


class UnknownMethodError(FwmgError, KeyError):
    """A method name is not in the registry; the message lists the registered names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class MethodImportError(UnknownMethodError):
    """A method given by import path or entry point cannot be loaded, or is not a method."""


class ModelFileError(FwmgError):
    """A saved model file is missing, corrupt or not a model of the expected kind."""


class SingleDemoWarning(UserWarning):
    """A model was fitted on one demonstration: it can only replay that demo's shape."""
