"""Teleoperation: show the robot a demonstration with the keyboard (or the mouse) in the viewer.

The right hand follows a target pose, a mocap body ``teleop_target`` added to the scene (so it
can also be dragged with the mouse: double-click it, then Ctrl + right-drag to move it, Ctrl +
left-drag to rotate). Keys nudge the target by one step per press; the step size has five
levels. The same controller stack as the trials moves the arm (``envs.control``: mink IK at
the control rate on the robot-only model, joint impedance at the physics rate), and the left
arm holds the target container. A recording samples, at the control rate, exactly what the
expert's demos hold (``fwmg.demo_file``), with ``metadata["source"] = "teleop"``.

:class:`TeleopController` is the whole logic without a window: feed it key codes
(:meth:`TeleopController.key`) or a key script (:meth:`TeleopController.play`, see
``KEY_SCRIPT_FORMAT``), step it, save. :func:`run_viewer` runs it in real time in the viewer
(``envs.viewer``; it needs a display); :func:`run_headless` plays a key script through the same
key handling without a window. ``on_event`` (``EventLog``: ``--log-events``) traces every
handled key with the target pose, so a session can be checked from outside.
"""

from __future__ import annotations

import json
import os
import queue
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs.recording import append_to_index
from envs.viewer import NoDisplayError, passive_viewer
from fwmg.demo_file import DemoRecord, read_index, save_demo
from fwmg.errors import DemoFileError
from fwmg.frames import Frame

Vec = NDArray[np.float64]

MOCAP_BODY = "teleop_target"
"""Name of the mocap body that carries the hand's target."""

TRANSLATION_STEPS = (0.002, 0.005, 0.01, 0.02, 0.04)
"""Target translation per key press at each speed level, metres."""

ROTATION_STEPS_DEG = (1.0, 2.5, 5.0, 10.0, 20.0)
"""Target rotation about the tool axis per key press at each speed level, degrees."""

DEFAULT_SPEED_LEVEL = 2


class KeyScriptError(ValueError):
    """A key script line is not ``KEY SECONDS`` with a key of the key map."""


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

WAIT = "wait"
"""Key-script name of "no key": only the hold time passes."""

_ROTATIONS: dict[str, tuple[int, float]] = {
    "roll+": (2, 1.0),
    "roll-": (2, -1.0),
    "pitch+": (0, 1.0),
    "pitch-": (0, -1.0),
    "yaw+": (1, 1.0),
    "yaw-": (1, -1.0),
}

_MOVES: dict[str, tuple[int, float]] = {
    "x+": (0, 1.0),
    "x-": (0, -1.0),
    "y+": (1, 1.0),
    "y-": (1, -1.0),
    "z+": (2, 1.0),
    "z-": (2, -1.0),
}


def key_map_text() -> str:
    """The key map as a plain-text table (for ``--help`` and the README)."""
    width = max(len(b.label) for b in KEY_BINDINGS)
    lines = [f"  {b.label:<{width}}  {b.description}" for b in KEY_BINDINGS]
    lines.append(
        "  mouse     double-click the target sphere, then Ctrl + right-drag moves it, "
        "Ctrl + left-drag rotates it"
    )
    return "\n".join(lines)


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


def add_mocap_target(spec: mujoco.MjSpec, pos: Vec, quat: Vec) -> None:
    """Add the ``teleop_target`` mocap body (a translucent sphere, no collisions) to ``spec``."""
    body = spec.worldbody.add_body(name=MOCAP_BODY, mocap=True, pos=pos, quat=quat)
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.015, 0, 0],
        rgba=[0.1, 0.8, 0.2, 0.5],
        contype=0,
        conaffinity=0,
        group=1,
    )
    for axis, rgba in ((0, [1, 0, 0, 0.6]), (1, [0, 1, 0, 0.6]), (2, [0, 0, 1, 0.6])):
        fromto = np.zeros(6)
        fromto[3 + axis] = 0.05
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[0.002, 0, 0],
            fromto=fromto,
            rgba=rgba,
            contype=0,
            conaffinity=0,
            group=1,
        )


@dataclass
class _Samples:
    """Recorded samples, one list per demo-file array."""

    time: list[float]
    tcp_positions: list[Vec]
    tcp_orientations: list[Vec]
    gripper_command: list[float]
    gripper_width: list[float]
    joint_positions: list[Vec]
    object_poses: list[Vec]

    @classmethod
    def empty(cls) -> _Samples:
        return cls([], [], [], [], [], [], [])

    def __len__(self) -> int:
        return len(self.time)


class TeleopController:
    """Keyboard teleoperation of the right arm, without a window (the viewer wraps it).

    Feed key codes with :meth:`key` (thread-safe: the viewer calls it from its own thread),
    advance with :meth:`step`, record with the ``record`` key and write the demo with ``save``.
    Every control tick the hand's target is the mocap body's pose (so mouse drags count), the
    IK (``envs.control.ArmIK``) moves ``q_d`` toward it and the joint impedance law tracks
    ``q_d`` at the physics rate, exactly as in ``envs.run_trial``; the left arm holds.

    Args:
        task: registered task name.
        out_dir: where demos are saved (``{task}_teleop_{k:03d}.npz`` plus ``index.json``).
        seed: seed of the situation sampler used by ``reset`` (and at start).
        situation: the first situation (default: sampled from ``seed``).
        on_event: called with a JSON-safe dict after every handled key (and at each new
            situation): the key, the target pose, gripper, step size, recording state.
    """

    def __init__(
        self,
        task: str,
        out_dir: str | os.PathLike[str],
        seed: int = 0,
        situation: Any = None,
        on_event: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        self.task = task
        self.out_dir = Path(out_dir)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.speed_level = DEFAULT_SPEED_LEVEL
        self.events: queue.SimpleQueue[int] = queue.SimpleQueue()
        self.message = ""
        self.saved: list[Path] = []
        self.model_changed = False
        self.quit_requested = False
        self.on_event = on_event
        self.ticks = 0
        """Control ticks since the session started (not reset by a new situation)."""
        self._script: deque[tuple[int, int | None]] = deque()
        self._script_end = 0
        self.reset(situation)
        self.model_changed = False

    # -- scene ---------------------------------------------------------------------------

    def reset(self, situation: Any = None) -> None:
        """Build the scene of a new situation (sampled if None); discard any recording."""
        import envs
        from envs.control import ArmIK, ControlConfig, JointImpedance

        if situation is None:
            situation = envs.sample_situations(self.task, 1, self.rng)[0]
        self.situation = situation
        env = envs.make(self.task, situation)
        p0, q0 = env.tcp_pose()
        add_mocap_target(env.spec, p0, q0)
        env.rebuild()
        self.env = env
        self.model, self.data, self.ids = env.model, env.data, env.ids
        self.mocap = int(self.model.body(MOCAP_BODY).mocapid[0])
        self.data.mocap_pos[self.mocap] = p0
        self.data.mocap_quat[self.mocap] = q0
        self.control_dt = float(env.config.control_dt)
        control = ControlConfig(control_dt=self.control_dt)
        self.n_sub = max(1, round(self.control_dt / self.model.opt.timestep))
        d, ids = self.data, self.ids
        link0 = self.model.body("right/link0").id
        self.ik = ArmIK(
            d.qpos[ids.right.qpos].copy(),
            control,
            base_pose=(d.xpos[link0].copy(), d.xquat[link0].copy()),
        )
        K, D, L = (
            np.asarray(x, dtype=np.float64)
            for x in (control.stiffness, control.damping, control.torque_limits)
        )
        self.q_left = d.qpos[ids.left.qpos].copy()
        self.impedance = JointImpedance(
            self.model,
            np.concatenate([ids.right.qpos, ids.left.qpos]),
            np.concatenate([ids.right.dof, ids.left.dof]),
            np.concatenate([ids.right.actuators, ids.left.actuators]),
            np.concatenate([K, K]),
            np.concatenate([D, D]),
            np.concatenate([L, L]),
        )
        self.q_target = np.concatenate([d.qpos[ids.right.qpos], self.q_left])
        self.qd_target = np.zeros(14)
        self.impedance.set_target(self.q_target, self.qd_target)
        self.gripper = 0.0
        self.recording = False
        self.samples = _Samples.empty()
        self.record_start = 0.0
        self.start_frame: Frame | None = None
        self.ik_error = (0.0, 0.0)
        self.model_changed = True
        self._emit("situation", None)

    # -- input ---------------------------------------------------------------------------

    def key(self, code: int) -> None:
        """Queue a key press (GLFW key code); it takes effect at the next control tick."""
        self.events.put(code)

    def play(self, presses: Sequence[KeyPress]) -> None:
        """Schedule a key script from the current tick: each key is pressed at its tick, then
        ``hold_s`` (rounded to whole control ticks) passes before the next one."""
        tick = max(self.ticks, self._script_end)
        for press in presses:
            self._script.append((tick, None if press.key is None else press.key.code))
            tick += round(press.hold_s / self.control_dt)
        self._script_end = tick

    @property
    def script_finished(self) -> bool:
        """Whether every scheduled key was pressed and the last hold time has passed."""
        return not self._script and self.ticks >= self._script_end

    def act(self, action: str) -> None:
        """Apply one key-map action now (see ``KEY_BINDINGS``)."""
        d, m = self.data, self.mocap
        step = TRANSLATION_STEPS[self.speed_level]
        if action in _MOVES:
            axis, sign = _MOVES[action]
            d.mocap_pos[m, axis] += sign * step
        elif action in _ROTATIONS:
            axis, sign = _ROTATIONS[action]
            rotvec = np.zeros(3)
            rotvec[axis] = sign * np.radians(ROTATION_STEPS_DEG[self.speed_level])
            # Rotation about one of the target's own axes (z is the tool axis): q <- q * R.
            q = Rotation.from_quat(d.mocap_quat[m][[1, 2, 3, 0]]) * Rotation.from_rotvec(rotvec)
            d.mocap_quat[m] = q.as_quat()[[3, 0, 1, 2]]
        elif action == "faster":
            self.speed_level = min(self.speed_level + 1, len(TRANSLATION_STEPS) - 1)
        elif action == "slower":
            self.speed_level = max(self.speed_level - 1, 0)
        elif action == "gripper":
            self.gripper = 1.0 - self.gripper
        elif action == "record":
            self.toggle_recording()
        elif action == "save":
            self.save()
        elif action == "reset":
            self.reset()
            self.message = "new situation"
        elif action == "quit":
            self.quit_requested = True
        else:
            raise ValueError(
                f"unknown teleop action {action!r}; actions: {[b.action for b in KEY_BINDINGS]}"
            )

    def toggle_recording(self) -> None:
        if self.recording:
            self.recording = False
            self.message = f"recording stopped: {len(self.samples)} samples"
            return
        self.recording = True
        self.samples = _Samples.empty()
        self.record_start = float(self.data.time)
        self.start_frame = Frame.from_pose(*self.env.tcp_pose())
        self.message = "recording"

    # -- simulation ----------------------------------------------------------------------

    def step(self, n_ticks: int = 1) -> None:
        """Advance ``n_ticks`` control ticks; before each, press the script's keys due at it
        and handle the queued keys (in order). Stops early on ``quit``."""
        for _ in range(n_ticks):
            while self._script and self._script[0][0] <= self.ticks:
                code = self._script.popleft()[1]
                if code is not None:
                    self.events.put(code)
            while True:
                try:
                    code = self.events.get_nowait()
                except queue.Empty:
                    break
                binding = KEYS.get(code)
                if binding is not None:
                    self.act(binding.action)
                    self._emit("key", binding)
            if self.quit_requested:
                return
            self._tick()
            self.ticks += 1

    def _emit(self, kind: str, binding: KeyBinding | None) -> None:
        if self.on_event is None:
            return
        d, m = self.data, self.mocap
        event: dict[str, Any] = {"event": kind, "tick": self.ticks}
        if binding is not None:
            event.update(key=binding.label, action=binding.action)
        event.update(
            sim_time_s=float(d.time),
            target_pos=d.mocap_pos[m].tolist(),
            target_quat=d.mocap_quat[m].tolist(),
            tcp_pos=self.env.tcp_pose()[0].tolist(),
            gripper="closed" if self.gripper else "open",
            speed_level=self.speed_level + 1,
            step_m=TRANSLATION_STEPS[self.speed_level],
            step_deg=ROTATION_STEPS_DEG[self.speed_level],
            recording=self.recording,
            n_samples=len(self.samples),
            saved=[str(p) for p in self.saved],
            message=self.message,
            placed=self.placed(),
        )
        if kind == "situation":
            event["situation"] = self.situation.to_dict()
        self.on_event(event)

    def _tick(self) -> None:
        import mink

        from envs import scene

        m, d, ids = self.model, self.data, self.ids
        if self.recording:
            self._sample()
        target_pos = d.mocap_pos[self.mocap].copy()
        target_quat = d.mocap_quat[self.mocap].copy()
        try:
            self.ik_error = self.ik.step(target_pos, target_quat, self.control_dt)
            qd = self.ik.qd
        except mink.NoSolutionFound:
            qd = np.zeros(7)  # hold q_d where it is
        q_prev = self.q_target[:7].copy()
        self.qd_target[:7] = qd
        d.ctrl[ids.right.gripper_actuator] = (
            scene.GRIPPER_CLOSED if self.gripper == 1.0 else scene.GRIPPER_OPEN
        )
        dt = m.opt.timestep
        for j in range(1, self.n_sub + 1):
            self.q_target[:7] = q_prev + qd * (j * dt)
            self.impedance.set_target(self.q_target, self.qd_target)
            mujoco.mj_step1(m, d)
            self.impedance.apply(d)
            mujoco.mj_step2(m, d)
        self.q_target[:7] = self.ik.q

    def _sample(self) -> None:
        d, ids, s = self.data, self.ids, self.samples
        pos, quat = self.env.tcp_pose()
        obj_pos, obj_quat = self.env.object_pose()
        fq = ids.right.finger_qpos
        s.time.append(float(d.time) - self.record_start)
        s.tcp_positions.append(pos)
        s.tcp_orientations.append(quat)
        s.gripper_command.append(self.gripper)
        s.gripper_width.append(float(d.qpos[fq[0]] + d.qpos[fq[1]]))
        s.joint_positions.append(d.qpos[ids.right.qpos].copy())
        s.object_poses.append(np.concatenate([obj_pos, obj_quat]))

    def placed(self) -> bool:
        """The task's own placement predicate (``envs.success``) in the current state."""
        from envs.registry import get_task

        return bool(
            get_task(self.task).checks.placed(self.model, self.data, self.ids, self.env.config)
        )

    # -- output --------------------------------------------------------------------------

    def record(self) -> DemoRecord:
        """The current recording as a demo record (``source`` ``"teleop"``)."""
        if len(self.samples) < 2 or self.start_frame is None:
            raise DemoFileError(
                "nothing recorded yet: press R to start recording, move, press R again."
            )
        s = self.samples
        metadata = {
            "task": self.task,
            "situation": self.situation.to_dict(),
            "source": "teleop",
            "seed": self.seed,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        }
        return DemoRecord(
            time=np.array(s.time),
            tcp_positions=np.array(s.tcp_positions),
            tcp_orientations=np.array(s.tcp_orientations),
            gripper_command=np.array(s.gripper_command),
            gripper_width=np.array(s.gripper_width),
            joint_positions=np.array(s.joint_positions),
            object_poses=np.array(s.object_poses),
            frames=[self.start_frame, *self.env.frames],
            metadata=metadata,
        )

    def save(self) -> Path | None:
        """Stop recording and save it as the next demo file; update ``index.json``."""
        self.recording = False
        try:
            record = self.record()
        except DemoFileError as exc:
            self.message = str(exc)
            return None
        try:
            entries = read_index(self.out_dir)["demos"]
        except DemoFileError:
            entries = []
        prefix = f"{self.task}_teleop_"
        k = sum(str(e["file"]).startswith(prefix) for e in entries)
        while (self.out_dir / f"{prefix}{k:03d}.npz").exists():
            k += 1
        name = f"{prefix}{k:03d}.npz"
        path = save_demo(self.out_dir / name, record)
        entry = {
            "file": name,
            "situation": self.situation.to_dict(),
            "n_samples": len(record),
            "duration_s": float(record.time[-1] - record.time[0]),
        }
        append_to_index(self.out_dir, self.task, "teleop", entry)
        self.saved.append(path)
        self.samples = _Samples.empty()
        self.message = f"saved {path}"
        return path

    def status(self) -> tuple[str, str]:
        """(labels, values) of the on-screen overlay."""
        rec = f"REC {len(self.samples)} samples" if self.recording else "off"
        labels = "task\nstep\ngripper\nrecording\nIK error\nsaved\n"
        values = (
            f"{self.task}\n"
            f"{TRANSLATION_STEPS[self.speed_level] * 1000:.0f} mm, {ROTATION_STEPS_DEG[self.speed_level]:g} deg"
            f" (level {self.speed_level + 1}/{len(TRANSLATION_STEPS)})\n"
            f"{'closed' if self.gripper else 'open'}\n{rec}\n"
            f"{self.ik_error[0] * 1000:.1f} mm\n{len(self.saved)} demos\n"
        )
        if self.message:
            labels += "\n"
            values += self.message
        return labels, values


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
