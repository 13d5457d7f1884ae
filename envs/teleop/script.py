"""Teleop key scripts: a session typed in advance, one ``KEY SECONDS`` line a key press.

The format is ``KEY_SCRIPT_FORMAT``; :func:`parse_key_script` and :func:`format_key_script` are
each other's inverse. ``envs.teleop.keys`` writes scripts that follow a plan.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from envs.teleop.keymap import KEY_BINDINGS, KEYS_BY_LABEL, KeyBinding


class KeyScriptError(ValueError):
    """A key script line is not ``KEY SECONDS`` with a key of the key map."""


WAIT = "wait"
"""Key-script name of "no key": only the hold time passes."""

KEY_SCRIPT_FORMAT = """\
key script (--keys FILE): one key press per line, `KEY SECONDS`: KEY is a key name of the
key map above (case-insensitive) or `wait` (no key); SECONDS (>= 0) is how long the key is
held, in simulated time, before the next line: the key acts once when pressed, then the
simulation runs SECONDS (rounded to whole control ticks) with no other key. Blank lines and
text after `#` are ignored. Example:
  R 0.5        # start recording
  PageDown 0.2
  Enter 1.0    # close the gripper, wait a second
  R 0
  S 0          # save
  Q 0          # quit"""


@dataclass(frozen=True)
class KeyPress:
    """One line of a key script: a key (None for ``wait``) and its hold time, s."""

    key: KeyBinding | None
    hold_s: float


def parse_key_script(text: str, source: str = "key script") -> tuple[KeyPress, ...]:
    """Parse a key script (see ``KEY_SCRIPT_FORMAT``).

    Raises:
        KeyScriptError: naming the line, what is wrong and the valid key names.
    """
    presses = []
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        where = f"{source} line {n} ({raw.strip()!r})"
        if len(parts) != 2:
            raise KeyScriptError(f"{where}: expected `KEY SECONDS`, e.g. `Up 0.1`.")
        name, hold = parts
        try:
            hold_s = float(hold)
        except ValueError:
            hold_s = float("nan")
        if not (np.isfinite(hold_s) and hold_s >= 0):
            raise KeyScriptError(f"{where}: the hold time must be a number of seconds >= 0.")
        if name.lower() == WAIT:
            presses.append(KeyPress(None, hold_s))
        elif name.lower() in KEYS_BY_LABEL:
            presses.append(KeyPress(KEYS_BY_LABEL[name.lower()], hold_s))
        else:
            valid = [b.label for b in KEY_BINDINGS] + [WAIT]
            raise KeyScriptError(f"{where}: unknown key {name!r}; valid keys: {valid}.")
    return tuple(presses)


def load_key_script(path: str | os.PathLike[str]) -> tuple[KeyPress, ...]:
    """Read and parse a key-script file.

    Raises:
        KeyScriptError: if the file cannot be read or a line is invalid.
    """
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise KeyScriptError(f"cannot read key script {str(path)!r}: {exc}") from None
    return parse_key_script(text, str(path))


def format_key_script(presses: Sequence[KeyPress]) -> str:
    """The text of a key script (the inverse of :func:`parse_key_script`)."""
    return "".join(f"{WAIT if k.key is None else k.key.label} {k.hold_s:.6g}\n" for k in presses)
