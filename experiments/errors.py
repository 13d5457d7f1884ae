"""Errors of the command line: bad arguments or inputs, reported with exit code 2."""

from __future__ import annotations


class UsageError(Exception):
    """A command-line argument or input is invalid; the message says what is valid."""
