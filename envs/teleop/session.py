"""The teleop session: the right hand follows a mocap target that keys (or the mouse) move.

:class:`TeleopController` is the whole logic without a window: feed it key codes
(:meth:`TeleopController.key`) or a key script (:meth:`TeleopController.play`,
``envs.teleop.script``), step it, record, save (``envs.teleop.recording``). Every control tick
the hand's target is the pose of the mocap body ``teleop_target`` (:func:`add_mocap_target`),
and the same controller stack as the trials moves the arm (``envs.sim.control``); the left arm
holds the target container.
"""

from __future__ import annotations

import os
import queue
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs.sampling import sample_situations
from envs.sim.task_env import make
from envs.teleop.keymap import (
    DEFAULT_SPEED_LEVEL,
    KEY_BINDINGS,
    KEYS,
    MOVES,
    ROTATION_STEPS_DEG,
    ROTATIONS,
    TRANSLATION_STEPS,
    KeyBinding,
)
from envs.teleop.recording import TeleopSamples, save_teleop_demo, teleop_record
from envs.teleop.script import KeyPress
from fwmg.demo_file import DemoRecord
from fwmg.errors import DemoFileError
from fwmg.frames import Frame
from fwmg.quaternion import rotations_from_wxyz, wxyz_from_rotations

if TYPE_CHECKING:
    from envs.situation import Situation

Vec = NDArray[np.float64]

MOCAP_BODY = "teleop_target"
"""Name of the mocap body that carries the hand's target."""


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


class TeleopController:
    """Keyboard teleoperation of the right arm, without a window (the viewer wraps it).

    Feed key codes with :meth:`key` (thread-safe: the viewer calls it from its own thread),
    advance with :meth:`step`, record with the ``record`` key and write the demo with ``save``.
    Every control tick the hand's target is the mocap body's pose (so mouse drags count), the
    IK (``envs.sim.control.ArmIK``) moves ``q_d`` toward it and the joint impedance law tracks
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
        situation: Situation | None = None,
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

    def reset(self, situation: Situation | None = None) -> None:
        """Build the scene of a new situation (sampled if None); discard any recording."""
        from envs.sim.control import ArmIK, ControlConfig, arms_impedance

        if situation is None:
            situation = sample_situations(self.task, 1, self.rng)[0]
        self.situation = situation
        env = make(self.task, situation)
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
        self.q_left = d.qpos[ids.left.qpos].copy()
        self.impedance = arms_impedance(self.model, ids, control)
        self.q_target = np.concatenate([d.qpos[ids.right.qpos], self.q_left])
        self.qd_target = np.zeros(14)
        self.impedance.set_target(self.q_target, self.qd_target)
        self.gripper = 0.0
        self.recording = False
        self.samples = TeleopSamples.empty()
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
        if action in MOVES:
            axis, sign = MOVES[action]
            d.mocap_pos[m, axis] += sign * step
        elif action in ROTATIONS:
            axis, sign = ROTATIONS[action]
            rotvec = np.zeros(3)
            rotvec[axis] = sign * np.radians(ROTATION_STEPS_DEG[self.speed_level])
            # Rotation about one of the target's own axes (z is the tool axis): q <- q * R.
            q = rotations_from_wxyz(d.mocap_quat[m]) * Rotation.from_rotvec(rotvec)
            d.mocap_quat[m] = wxyz_from_rotations(q)[0]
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
        self.samples = TeleopSamples.empty()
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

        from envs.sim import scene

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
        """The task's own placement predicate (``envs.sim.success``) in the current state."""
        from envs.registry import get_task

        return bool(
            get_task(self.task).checks.placed(self.model, self.data, self.ids, self.env.config)
        )

    # -- output --------------------------------------------------------------------------

    def record(self) -> DemoRecord:
        """The current recording as a demo record (``source`` ``"teleop"``)."""
        if self.start_frame is None:
            raise DemoFileError(
                "nothing recorded yet: press R to start recording, move, press R again."
            )
        frames = [self.start_frame, *self.env.frames]
        return teleop_record(self.samples, frames, self.task, self.situation, self.seed)

    def save(self) -> Path | None:
        """Stop recording and save it as the next demo file; update ``index.json``."""
        self.recording = False
        try:
            record = self.record()
        except DemoFileError as exc:
            self.message = str(exc)
            return None
        path = save_teleop_demo(self.out_dir, self.task, self.situation, record)
        self.saved.append(path)
        self.samples = TeleopSamples.empty()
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
