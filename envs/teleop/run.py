"""Running a teleop session: in real time in the viewer, or headless through a key script.

:func:`run_viewer` drives a :class:`~envs.teleop.session.TeleopController` in the MuJoCo viewer
(``envs.viewer``; it needs a display, :func:`check_display`); :func:`run_headless` plays a key
script through the same key handling without a window. :class:`EventLog` (``--log-events``)
traces every handled key with the target pose, so a session can be checked from outside.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from envs.teleop.script import KeyPress
from envs.teleop.session import TeleopController
from envs.viewer import NoDisplayError, passive_viewer
from fwmg.frames import Frame


class EventLog:
    """A JSON-lines trace of a teleop session: one object per handled key (and start / end).

    Each line is written and flushed as it happens (so a test or a person can follow a live
    session); it is a log, not a result file, hence not written atomically.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", encoding="utf-8")
        self._wall0 = time.perf_counter()

    def __call__(self, event: dict[str, Any]) -> None:
        event = {"wall_s": round(time.perf_counter() - self._wall0, 4), **event}
        self._file.write(json.dumps(event) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def check_display() -> None:
    """Raise :class:`NoDisplayError` unless a window can be opened."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise NoDisplayError(
            "no display: `fwmg teleop` opens the MuJoCo viewer, and neither DISPLAY nor "
            "WAYLAND_DISPLAY is set. Run it on a desktop session (or `ssh -X`, or a VNC "
            "desktop); headless machines can record demos with `fwmg record` instead."
        )


MAX_TICKS_PER_FRAME = 100
"""Most control ticks simulated between two frames: when rendering is slower than this (1 s
of simulated time per frame), the simulation slows down instead of jumping."""


_HELP = (
    "Up Down: x+ x-    Left Right: y+ y-    PageUp PageDown: z+ z-\n"
    ", . : roll    Home End: tilt x    Insert Delete: tilt y    = - : step size\n"
    "Enter: gripper    R: record    S: save    N: new situation    Q: quit"
)


def _overlay(controller: TeleopController) -> list[Any]:
    labels, values = controller.status()
    small = mujoco.mjtFontScale.mjFONTSCALE_100
    return [
        (small, mujoco.mjtGridPos.mjGRID_TOPLEFT, labels, values),
        (small, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, _HELP, None),
    ]


def set_camera(cam: Any, frames: Sequence[Frame]) -> None:
    """Point the viewer's free camera at the workspace: both containers, from the front."""
    cam.lookat[:] = 0.5 * (frames[0].b + frames[1].b) + np.array([0.0, 0.0, 0.05])
    cam.distance = 1.9
    cam.azimuth = 200.0
    cam.elevation = -25.0


def _drive(controller: TeleopController, viewer: Any) -> None:
    """Step ``controller`` in real time in ``viewer`` until quit, a new situation or the window
    closes (see :func:`run_viewer`)."""
    dt = controller.control_dt
    with viewer.lock():
        set_camera(viewer.cam, controller.env.frames)
    start, done = time.perf_counter(), 0
    while viewer.is_running() and not controller.model_changed and not controller.quit_requested:
        due = int((time.perf_counter() - start) / dt) - done
        if due > MAX_TICKS_PER_FRAME:
            start += (due - MAX_TICKS_PER_FRAME) * dt
            due = MAX_TICKS_PER_FRAME
        if due > 0:
            with viewer.lock():
                controller.step(due)
            done += due
        # Outside the lock: set_texts and sync wait for the render thread (envs.viewer).
        viewer.set_texts(_overlay(controller))
        viewer.sync()
        time.sleep(max(0.0, start + (done + 1) * dt - time.perf_counter()))


def run_viewer(make_controller: Callable[[], TeleopController]) -> TeleopController:
    """Run teleoperation in ``mujoco.viewer.launch_passive`` until quit or the window closes.

    Simulated time follows wall time: each frame runs as many control ticks as the wall clock
    has advanced (at most ``MAX_TICKS_PER_FRAME``), so a recording samples at the control rate
    however fast the window renders. The controller is stepped under ``viewer.lock()``; the
    overlay is set and the frame synced outside it, since ``set_texts`` waits for the render
    thread, which needs that lock (holding it there deadlocks).

    Returns:
        The controller, after the session.

    Raises:
        NoDisplayError: without a display, or when the viewer cannot open a window.
    """
    check_display()
    controller = make_controller()
    while True:
        controller.model_changed = False
        with passive_viewer(
            controller.model, controller.data, key_callback=controller.key, show_ui=False
        ) as viewer:
            _drive(controller, viewer)
        if not controller.model_changed or controller.quit_requested:
            return controller


def run_headless(controller: TeleopController, presses: Sequence[KeyPress]) -> TeleopController:
    """Play a key script without a window, through the same key handling as the viewer, until
    it has finished or pressed ``Q``.

    Returns:
        The controller, after the script.
    """
    controller.play(presses)
    while not controller.script_finished and not controller.quit_requested:
        controller.step()
    return controller
