"""Errors of the command line: bad arguments or inputs, reported with exit code 2."""

from __future__ import annotations


class UsageError(Exception):
    """A command-line argument or input is invalid; the message says what is valid."""


class MethodFailedError(Exception):
    """A method raised while fitting: a bug in the method, not an outcome of the task (exit
    code 3). Its trials are not recorded, so a rerun after the fix runs them."""
