"""The teleop key map: which key does what, and the step sizes of the five speed levels.

Key codes are GLFW's (what ``mujoco.viewer`` passes to key callbacks); the labels are the key
names of key scripts (``envs.teleop.script``) and of ``fwmg teleop --help``.
"""

from __future__ import annotations

from dataclasses import dataclass

TRANSLATION_STEPS = (0.002, 0.005, 0.01, 0.02, 0.04)
"""Target translation per key press at each speed level, metres."""

ROTATION_STEPS_DEG = (1.0, 2.5, 5.0, 10.0, 20.0)
"""Target rotation about the tool axis per key press at each speed level, degrees."""

DEFAULT_SPEED_LEVEL = 2


@dataclass(frozen=True)
class KeyBinding:
    """A key of the teleop key map: GLFW key code, label, action name and what it does."""

    code: int
    label: str
    action: str
    description: str


# GLFW key codes (what mujoco.viewer passes to key callbacks).
KEY_BINDINGS: tuple[KeyBinding, ...] = (
    KeyBinding(265, "Up", "x+", "target +x (away from the robot)"),
    KeyBinding(264, "Down", "x-", "target -x (towards the robot)"),
    KeyBinding(263, "Left", "y+", "target +y (left)"),
    KeyBinding(262, "Right", "y-", "target -y (right)"),
    KeyBinding(266, "PageUp", "z+", "target +z (up)"),
    KeyBinding(267, "PageDown", "z-", "target -z (down)"),
    KeyBinding(44, ",", "roll+", "rotate the target about the tool axis, counter-clockwise"),
    KeyBinding(46, ".", "roll-", "rotate the target about the tool axis, clockwise"),
    KeyBinding(268, "Home", "pitch+", "tilt the target about its own x axis"),
    KeyBinding(269, "End", "pitch-", "tilt the target about its own x axis, the other way"),
    KeyBinding(260, "Insert", "yaw+", "tilt the target about its own y axis"),
    KeyBinding(261, "Delete", "yaw-", "tilt the target about its own y axis, the other way"),
    KeyBinding(61, "=", "faster", "larger steps (5 levels)"),
    KeyBinding(45, "-", "slower", "smaller steps"),
    KeyBinding(257, "Enter", "gripper", "close / open the gripper"),
    KeyBinding(82, "R", "record", "start / stop recording"),
    KeyBinding(83, "S", "save", "save the recording as a demo file"),
    KeyBinding(78, "N", "reset", "reset to a new random situation (discards the recording)"),
    KeyBinding(81, "Q", "quit", "quit (closing the window quits too; unsaved recordings are lost)"),
)
KEYS: dict[int, KeyBinding] = {b.code: b for b in KEY_BINDINGS}
KEYS_BY_LABEL: dict[str, KeyBinding] = {b.label.lower(): b for b in KEY_BINDINGS}

ROTATIONS: dict[str, tuple[int, float]] = {
    "roll+": (2, 1.0),
    "roll-": (2, -1.0),
    "pitch+": (0, 1.0),
    "pitch-": (0, -1.0),
    "yaw+": (1, 1.0),
    "yaw-": (1, -1.0),
}
"""Rotation actions: (axis of the target's own frame, sign); z is the tool axis."""

MOVES: dict[str, tuple[int, float]] = {
    "x+": (0, 1.0),
    "x-": (0, -1.0),
    "y+": (1, 1.0),
    "y-": (1, -1.0),
    "z+": (2, 1.0),
    "z-": (2, -1.0),
}
"""Translation actions: (world axis, sign)."""


def key_map_text() -> str:
    """The key map as a plain-text table (for ``--help`` and the README)."""
    width = max(len(b.label) for b in KEY_BINDINGS)
    lines = [f"  {b.label:<{width}}  {b.description}" for b in KEY_BINDINGS]
    lines.append(
        "  mouse     double-click the target sphere, then Ctrl + right-drag moves it, "
        "Ctrl + left-drag rotates it"
    )
    return "\n".join(lines)
