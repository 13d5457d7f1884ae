"""The dataset formats ``fwmg dataset`` and ``fwmg export`` write, and the check of a
``--format`` (without numpy, so that ``fwmg list`` can name them)."""

from __future__ import annotations

from experiments.errors import UsageError

FORMATS = ("robomimic",)
"""Dataset formats written. LeRobot is left out: see docs/datasets.md."""


def check_format(value: str) -> str:
    if value == "lerobot":
        raise UsageError(
            "the LeRobot format is not written: the lerobot library does not install in this "
            "project's CI (see docs/datasets.md); valid formats: " + ", ".join(FORMATS) + "."
        )
    if value not in FORMATS:
        raise UsageError(f"unknown format {value!r}; valid formats: {', '.join(FORMATS)}.")
    return value
