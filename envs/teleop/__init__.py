"""Teleoperation: show the robot a demonstration with the keyboard (or the mouse) in the viewer.

The right hand follows a target pose, a mocap body ``teleop_target`` added to the scene (so it
can also be dragged with the mouse: double-click it, then Ctrl + right-drag to move it, Ctrl +
left-drag to rotate). Keys nudge the target by one step per press; the step size has five
levels. The same controller stack as the trials moves the arm (``envs.sim.control``: mink IK at
the control rate on the robot-only model, joint impedance at the physics rate), and the left
arm holds the target container. A recording samples, at the control rate, exactly what the
expert's demos hold (``fwmg.demo_file``), with ``metadata["source"] = "teleop"``.

:class:`TeleopController` is the whole logic without a window: feed it key codes
(:meth:`TeleopController.key`) or a key script (:meth:`TeleopController.play`, see
``KEY_SCRIPT_FORMAT``), step it, save. :func:`run_viewer` runs it in real time in the viewer
(``envs.viewer``; it needs a display); :func:`run_headless` plays a key script through the same
key handling without a window. ``on_event`` (``EventLog``: ``--log-events``) traces every
handled key with the target pose, so a session can be checked from outside.

The pieces, one concept a module: ``envs.teleop.keymap`` (keys, step sizes),
``envs.teleop.script`` (key scripts), ``envs.teleop.session`` (``TeleopController``, the mocap
target), ``envs.teleop.recording`` (samples, demo files), ``envs.teleop.run`` (viewer, headless,
event log); ``envs.teleop.keys`` writes key scripts that follow a plan. This module is their
public API (``fwmg teleop``: ``experiments.cli.commands.teleop``).
"""

from __future__ import annotations

from envs.teleop.keymap import (
    DEFAULT_SPEED_LEVEL,
    KEY_BINDINGS,
    KEYS,
    KEYS_BY_LABEL,
    ROTATION_STEPS_DEG,
    TRANSLATION_STEPS,
    KeyBinding,
    key_map_text,
)
from envs.teleop.run import (
    MAX_TICKS_PER_FRAME,
    EventLog,
    check_display,
    run_headless,
    run_viewer,
    set_camera,
)
from envs.teleop.script import (
    KEY_SCRIPT_FORMAT,
    WAIT,
    KeyPress,
    KeyScriptError,
    format_key_script,
    load_key_script,
    parse_key_script,
)
from envs.teleop.session import MOCAP_BODY, TeleopController, add_mocap_target
from envs.viewer import NoDisplayError

__all__ = [
    "DEFAULT_SPEED_LEVEL",
    "KEYS",
    "KEYS_BY_LABEL",
    "KEY_BINDINGS",
    "KEY_SCRIPT_FORMAT",
    "MAX_TICKS_PER_FRAME",
    "MOCAP_BODY",
    "ROTATION_STEPS_DEG",
    "TRANSLATION_STEPS",
    "WAIT",
    "EventLog",
    "KeyBinding",
    "KeyPress",
    "KeyScriptError",
    "NoDisplayError",
    "TeleopController",
    "add_mocap_target",
    "check_display",
    "format_key_script",
    "key_map_text",
    "load_key_script",
    "parse_key_script",
    "run_headless",
    "run_viewer",
    "set_camera",
]
