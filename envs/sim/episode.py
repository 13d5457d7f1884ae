"""``Episode``: a task run one control tick at a time, the steppable core of every interface.

``envs.sim.trial.run_trial`` drives an episode over a timed plan; ``envs.wrappers.gym_env`` drives one from a
policy's actions (a later dm_env interface can do the same). The episode knows nothing of either:
each :meth:`Episode.tick` takes one command (a TCP pose target for the mink IK, or a right-arm
joint target) and a gripper command, runs the joint impedance law at the physics rate and the
monitoring of ``envs.sim.trial`` (its module docstring gives the timeline and the order of checks).

Within one tick, in this order (the first failure wins): log the state at the start of the tick,
gripper events and grasp / loss (on that state), the IK (``ik_failed``; pose commands only), the
physics steps with the contact screen, instability (``unstable_sim``), then a collision found
during those steps. With ``TrialConfig.stop_on_failure`` the episode ends at the first failure;
IK failures and instability always end it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.registry import get_task
from envs.sim import scene
from envs.sim.contacts import (
    AlarmScreen,
    ContactEvent,
    alarm_matrix,
    geom_categories,
    grip_matrix,
    is_held_fast,
    pair_table,
)
from envs.sim.control import ArmIK, ControlConfig, ReachMonitor, arms_impedance
from envs.sim.success import GRASP_TIMEOUT_S, ContactHistory, Verdict, judge, offending_contact
from envs.sim.trial_outcome import EpisodeRows

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv
    from envs.sim.trial import TrialConfig


class Episode:
    """One task scene executed tick by tick under the trial's controller and monitoring.

    Args:
        task: Registered task name.
        env: A freshly made or reset ``envs.TaskEnv`` of that task.
        config: The trial settings (``envs.sim.trial.TrialConfig``).
        control: Controller settings with the control rate of the episode.
        capacity: Most ticks the episode logs (plus one final row).

    Attributes:
        dt: Control period, s (a whole number of physics steps).
        ticks: Ticks run so far.
        reason, detail: The first failure (None while there is none).
        contact: The first offending contact (or None).
        history: Grasp / lift-off / release / loss times.
        ended: True once a tick stopped the episode (a failure that ends it).
    """

    def __init__(
        self, task: str, env: TaskEnv, config: TrialConfig, control: ControlConfig, capacity: int
    ) -> None:
        self.task = task
        self.env = env
        self.config = config
        self.control = control
        self.model, self.data = env.model, env.data
        self.ids = env.ids
        self.task_config = env.config
        m, d, ids = self.model, self.data, self.ids
        self.n_sub = max(1, round(control.control_dt / m.opt.timestep))
        self.dt_phys = float(m.opt.timestep)
        self.dt = self.n_sub * self.dt_phys

        q_right = d.qpos[ids.right.qpos].copy()
        link0 = m.body("right/link0").id
        self.ik = ArmIK(q_right, control, base_pose=(d.xpos[link0].copy(), d.xquat[link0].copy()))
        self.q_left = d.qpos[ids.left.qpos].copy()
        self.impedance = arms_impedance(m, ids, control)
        self.impedance.set_target(np.concatenate([q_right, self.q_left]), np.zeros(14))
        # The law reads these arrays in place: writing them retargets it.
        q_target, qd_target = self.impedance.q_d, self.impedance.qd_d
        rs = self.impedance.slot(0, 7)
        # The right arm's targets as views (its joints are consecutive: ``rs`` is a slice).
        self.q_right, self.qd_right = q_target[rs], qd_target[rs]
        ls = self.impedance.slot(7, 14)
        self.q_left_d, self.qd_left_d = q_target[ls], qd_target[ls]
        if not all(
            np.shares_memory(a, b)
            for a, b in (
                (self.q_right, q_target),
                (self.qd_right, qd_target),
                (self.q_left_d, q_target),
                (self.qd_left_d, qd_target),
            )
        ):
            raise RuntimeError("Each arm's joints must be consecutive in the scene.")
        # The moving-target scenario: the left arm's move after the grasp (envs.target_motion).
        self.motion = env.situation.motion
        self.categories = geom_categories(m, ids)
        self.checks = get_task(task).checks
        # A task's own watch during the trial (e.g. a pour's spill), or None.
        monitor = self.checks.monitor
        self.task_monitor = None if monitor is None else monitor(m, d, ids, self.task_config)

        # Per tick only raw copies are logged (cheap); logs are derived from them.
        n = capacity + 1
        self._time = np.zeros(n)
        self._qpos = np.zeros((n, m.nq))
        self._tcp_pos = np.zeros((n, 3))
        self._tcp_mat = np.zeros((n, 9))
        self._cmd = np.zeros(n)
        self._target_pos = np.full((n, 3), np.nan)
        self._target_quat = np.full((n, 4), np.nan)
        self.capacity = capacity
        self.rows = 0
        self.ticks = 0
        self.ik_errors = np.zeros((capacity, 2))  # (ticks, [m, rad]) the IK's own error per tick
        self.ik_ticks = 0
        self.ik_max = [0.0, 0.0]

        self.history = ContactHistory()
        self.alarms = alarm_matrix(
            self.categories, pair_table(after_lift_off=False, after_release=False)
        )
        self.screen = AlarmScreen(self.alarms)
        self.grip_pairs = grip_matrix(self.categories)
        self.reach = ReachMonitor(control)
        self.reason: str | None = None
        self.detail: str | None = None
        self.contact: ContactEvent | None = None
        self.diverged_at: float | None = None
        self.close_time: float | None = None
        self.not_held_since: float | None = None
        self.prev_cmd = -1.0
        self.ended = False
        self.slow_squared = 0.99 * config.max_joint_speed**2
        # The speed check covers the arms and the object; loose bodies (a pour's balls, added
        # after the object) roll faster than any joint turns.
        self.n_checked_dofs = ids.object_dof + 6
        # Views into the data (its buffers never move): fewer binding calls per tick.
        tcp = ids.right.tcp_site
        self._site_pos, self._site_mat = d.site_xpos[tcp], d.site_xmat[tcp]

    def _log(self, cmd: float, tp: Any, tq: Any) -> None:
        k, d = self.rows, self.data
        self._time[k] = d.time
        self._qpos[k] = d.qpos
        self._tcp_pos[k] = self._site_pos
        self._tcp_mat[k] = self._site_mat
        self._cmd[k] = cmd
        if tp is not None:
            self._target_pos[k] = tp
            self._target_quat[k] = tq
        self.rows = k + 1

    def _gripper(self, t: float, cmd: float) -> None:
        """Gripper events and grasp state at the start of a tick (control rate)."""
        m, d, cfg, history = self.model, self.data, self.config, self.history
        if cmd != self.prev_cmd:
            d.ctrl[self.ids.right.gripper_actuator] = (
                scene.GRIPPER_CLOSED if cmd == 1.0 else scene.GRIPPER_OPEN
            )
            if cmd == 1.0:
                self.close_time = t
            elif history.grasp_time is not None and history.release_time is None:
                history.release_time = t
                self._set_alarms(history.lift_off_time is not None, after_release=True)
            self.prev_cmd = cmd
        if cmd == 1.0 and history.release_time is None:
            held = is_held_fast(m, d, self.grip_pairs)
            if history.grasp_time is None:
                if held:
                    history.grasp_time = t
                elif self.close_time is not None and t - self.close_time > GRASP_TIMEOUT_S:
                    self.reason, self.detail = (
                        "grasp_failed",
                        "the object was not held after closing",
                    )
            else:
                if held:
                    self.not_held_since = None
                elif self.not_held_since is None:
                    self.not_held_since = t
                elif t - self.not_held_since > cfg.lost_grace_s and history.lost_time is None:
                    history.lost_time = self.not_held_since
                    if history.lift_off_time is None:
                        self.reason = "grasp_failed"
                        self.detail = "the object slipped before lift-off"
                    else:
                        self.reason, self.detail = "dropped", "the object was lost during transport"
                if history.lift_off_time is None and self.checks.out_of_source(
                    m, d, self.ids, self.task_config
                ):
                    history.lift_off_time = t
                    self._set_alarms(after_lift_off=True, after_release=False)
                elif (
                    history.lift_off_time is not None
                    and history.place_time is None
                    and self.checks.in_target is not None
                    and self.checks.in_target(m, d, self.ids, self.task_config)
                ):
                    history.place_time = t

    def _set_alarms(self, after_lift_off: bool, after_release: bool) -> None:
        self.alarms = alarm_matrix(self.categories, pair_table(after_lift_off, after_release))
        self.screen.set_alarms(self.alarms)

    def tick(
        self,
        gripper: float,
        pose: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
        changed: bool = True,
        joints: NDArray[np.float64] | None = None,
    ) -> bool:
        """Run one control tick.

        Args:
            gripper: 1.0 closed, 0.0 open.
            pose: TCP target (position (3,), quaternion (4,) wxyz), world, solved by the IK.
            changed: Whether ``pose`` differs from the previous tick's (the IK skips work if not).
            joints: (7,) right-arm joint target, rad (instead of ``pose``; no IK).

        Returns:
            True while the episode goes on, False once this tick ended it (then ``reason`` is set).
        """
        if pose is None and joints is None:
            raise ValueError("A tick needs a TCP pose target or a joint target.")
        if self.ended:
            return False
        if self.ticks >= self.capacity:
            raise RuntimeError(f"The episode is full ({self.capacity} ticks).")
        m, d, cfg = self.model, self.data, self.config
        k = self.ticks
        t = k * self.dt
        self._log(gripper, *(pose if pose is not None else (None, None)))
        self.ticks = k + 1
        self._gripper(t, gripper)
        if self.task_monitor is not None and self.reason is None:
            watched = self.task_monitor(t)
            if watched is not None:
                self.reason, self.detail = watched, f"{watched} at t = {t:.3f} s"
        if self.reason is not None and cfg.stop_on_failure:
            self.ended = True
            return False

        if pose is not None:
            try:
                e_pos, e_rot = self.ik.step(pose[0], pose[1], self.dt, changed)
            except mink.NoSolutionFound:
                self.reason = "ik_failed"
                self.detail = f"the IK QP has no solution at t = {t:.3f} s"
                self.ended = True
                return False
            self.ik_errors[self.ik_ticks] = e_pos, e_rot
            self.ik_ticks += 1
            if e_pos > self.ik_max[0]:
                self.ik_max[0] = e_pos
            if e_rot > self.ik_max[1]:
                self.ik_max[1] = e_rot
            failed = self.reach.update(t, e_pos, e_rot)
            if failed is not None:
                self.reason, self.detail = "ik_failed", failed
                self.ended = True
                return False
            qd = self.ik.qd
            q_end = self.ik.q
        else:
            q_end = np.asarray(joints, dtype=np.float64)
            qd = (q_end - self.q_right) / self.dt
        q_right, qd_right = self.q_right, self.qd_right
        qd_right[:] = qd
        increment = qd * self.dt_phys
        if self.motion is not None and self.history.grasp_time is not None:
            self._move_target(t, increment, q_end)
            return self._after_physics(t)

        # Physics steps: impedance at every step, toward q_d interpolated along the tick.
        apply, step1, step2 = self.impedance.apply, mujoco.mj_step1, mujoco.mj_step2
        any_alarm = self.screen.any_alarm
        for _ in range(self.n_sub):
            q_right += increment
            step1(m, d)
            apply(d)
            step2(m, d)
            if self.contact is None and any_alarm(d):
                self._record_contact()
        q_right[:] = q_end
        return self._after_physics(t)

    def _move_target(
        self, t: float, increment: NDArray[np.float64], q_end: NDArray[np.float64]
    ) -> None:
        """The physics steps of a tick while the left arm follows its target motion: its joint
        target moves along the motion within the tick as the right arm's does."""
        m, d, motion = self.model, self.data, self.motion
        assert motion is not None and self.history.grasp_time is not None
        since = t - self.history.grasp_time
        q_start, qd_left = motion.left_command(self.q_left, since)
        q_stop, _ = motion.left_command(self.q_left, since + self.dt)
        left_increment = (q_stop - q_start) / self.n_sub
        q_left_d = self.q_left_d
        q_left_d[:] = q_start
        self.qd_left_d[:] = qd_left
        q_right = self.q_right
        apply, any_alarm = self.impedance.apply, self.screen.any_alarm
        for _ in range(self.n_sub):
            q_right += increment
            q_left_d += left_increment
            mujoco.mj_step1(m, d)
            apply(d)
            mujoco.mj_step2(m, d)
            if self.contact is None and any_alarm(d):
                self._record_contact()
        q_right[:] = q_end
        q_left_d[:] = q_stop

    def _record_contact(self) -> None:
        """After the screen raised an alarm: keep the first offending contact, if there is one."""
        contact = offending_contact(
            self.model, self.data, self.ids, self.checks, self.task_config, self.alarms
        )
        if contact is not None:
            self.contact = contact
            self.history.first_offending = contact

    def _after_physics(self, t: float) -> bool:
        """The end of a tick after its physics steps: instability, then a collision found."""
        d, cfg = self.data, self.config

        # Instability: MuJoCo resets the data on a bad acceleration (time jumps back), or the
        # state is not finite / too fast (a NaN fails the comparisons). |qvel|^2 well below the
        # squared limit bounds every joint speed: the max is then not needed.
        qvel = d.qvel[: self.n_checked_dofs]
        if not d.time > t or (
            not float(qvel @ qvel) < self.slow_squared
            and not float(np.abs(qvel).max()) <= cfg.max_joint_speed
        ):
            self.reason = "unstable_sim"
            self.detail = f"the simulation diverged at t = {t:.3f} s"
            self.diverged_at = t + self.dt
            self.ended = True
            return False
        contact = self.contact
        if contact is not None and self.reason is None:
            self.reason = contact.reason
            self.detail = f"{contact.geom1} touched {contact.geom2} at t = {contact.time:.3f} s"
            if cfg.stop_on_failure:
                self.ended = True
                return False
        return True

    def final_row(
        self,
        gripper: float,
        pose: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    ) -> None:
        """Log the current state (kinematics recomputed) as the last row, with its command."""
        mujoco.mj_forward(self.model, self.data)
        self._log(gripper, *(pose if pose is not None else (None, None)))

    def judge(self) -> Verdict:
        """The success predicate on the current state and the history (``envs.sim.success.judge``)."""
        return judge(
            self.checks,
            self.model,
            self.data,
            self.ids,
            self.history,
            self.task_config,
            self.categories,
        )

    def logged(self) -> EpisodeRows:
        """Views of the rows logged so far."""
        n = self.rows
        return EpisodeRows(
            time=self._time[:n],
            qpos=self._qpos[:n],
            tcp_pos=self._tcp_pos[:n],
            tcp_mat=self._tcp_mat[:n],
            gripper_cmd=self._cmd[:n],
            target_pos=self._target_pos[:n],
            target_quat=self._target_quat[:n],
        )

    def ik_summary(self) -> dict[str, float]:
        """Largest and 95th-percentile IK error over the ticks so far (m, rad)."""
        e, n = self.ik_errors, self.ik_ticks
        return {
            "ik_max_m": float(self.ik_max[0]),
            "ik_max_rad": float(self.ik_max[1]),
            "ik_p95_m": float(np.percentile(e[:n, 0], 95)) if n else 0.0,
            "ik_p95_rad": float(np.percentile(e[:n, 1], 95)) if n else 0.0,
        }
