"""``run_trial(task, situation, plan) -> TrialOutcome``: execute a plan in simulation, honestly.

Timeline of a trial (simulation time from 0):

1. The plan is timed (``Plan.timed``) and sampled at every control tick; the controller
   (``envs.control``) tracks it: IK at the control rate, joint impedance at the physics rate,
   the gripper actuator commanded open (``scene.GRIPPER_OPEN``) or closed (``GRIPPER_CLOSED``).
2. After the plan, if its last gripper command is open and a release happened, the TCP retreats
   along its own tool -z axis by ``retreat_distance`` (minimum-jerk, ``retreat_duration_s``).
3. The arm then holds for ``settle_s`` (1 s) and the success predicate is evaluated
   (``envs.success.judge``).

Monitoring: contacts at every physics step (``envs.success.offending_contact``; the first
offending contact ends the trial), grasp / lift-off / release / loss of the object at every
control tick, and instability at every control tick: the data was reset by MuJoCo after a bad
acceleration (its time went back), or a joint speed is not finite or above
``max_joint_speed``; the trial then stops cleanly with ``unstable_sim``. A trial that would run
past ``horizon_s`` (the task's, 30 s, by default) stops there with ``timeout``. The run never
raises on a bad plan: IK failures, collisions and blow-ups are outcomes. Within one tick the
checks run in this order, the first failure wins: grasp / loss (on the state at the start of
the tick), the IK (``ik_failed``), the physics steps, instability (``unstable_sim``), then a
collision found during those steps.

Log (``TrialLog``), one row per control tick from t = 0 (the state at the start of the tick,
with that tick's command) plus, when the trial ran to its end, a row with the final state that
was judged: everything a ``fwmg.DemoRecord`` needs. A tick whose physics diverged is not
logged, so the log is always finite. ``check_ik`` runs the trial's IK alone (no physics): the
IK is open loop on ``q_d``, so it predicts the trial's ``ik_failed`` exactly, cheaply.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs import scene
from envs.control import ArmIK, ControlConfig, ReachMonitor, arms_impedance
from envs.plan import Plan, TimingConfig, _normalise_quaternions, min_jerk, quaternion_angle
from envs.success import (
    GRASP_TIMEOUT_S,
    AlarmScreen,
    ContactEvent,
    ContactHistory,
    alarm_matrix,
    geom_categories,
    grip_matrix,
    is_held_fast,
    judge,
    offending_contact,
    pair_table,
    task_checks,
)

Observer = Callable[[mujoco.MjModel, mujoco.MjData, float], None]
"""Called after every control tick with (model, data, time); used by ``render_trial``."""


@dataclass(frozen=True)
class TrialConfig:
    """Settings of a trial (defaults documented in the module docstring).

    Attributes:
        control: Controller settings; ``control.control_dt`` is replaced by the task's
            ``control_dt`` when ``use_task_rates``.
        timing: Limits used to time an untimed plan.
        retreat_distance: Retreat along the tool -z axis after the final release, m.
        retreat_duration_s: Duration of the retreat, s.
        settle_s: Hold after the retreat before the success check, s.
        horizon_s: Longest trial, s; None uses the task's ``horizon_s``.
        lost_grace_s: How long the object may be not held (while the gripper is closed after
            a grasp) before it counts as lost, s.
        max_joint_speed: A joint speed (rad/s or m/s) above this is an unstable simulation.
        stop_on_failure: End the trial at the first failure (otherwise run to the end and keep
            the first failure; used for videos).
        use_task_rates: Take ``control_dt`` from the task config.
    """

    control: ControlConfig = field(default_factory=ControlConfig)
    timing: TimingConfig = field(default_factory=TimingConfig)
    retreat_distance: float = 0.08
    retreat_duration_s: float = 0.8
    settle_s: float = 1.0
    horizon_s: float | None = None
    lost_grace_s: float = 0.1
    max_joint_speed: float = 50.0
    stop_on_failure: bool = True
    use_task_rates: bool = True


def _floats(a: NDArray[np.float64]) -> list[Any]:
    return np.asarray(a, dtype=np.float64).tolist()  # type: ignore[no-any-return]


@dataclass(frozen=True, eq=False)
class TrialLog:
    """The executed trial at the control rate (K rows).

    Attributes:
        time: (K,) s.
        tcp_pos: (K, 3) right TCP position, world.
        tcp_quat: (K, 4) right TCP orientation, wxyz.
        gripper_cmd: (K,) gripper command, 0 open / 1 closed.
        gripper_width: (K,) opening between the right pads (finger joint sum), m.
        q: (K, 7) right arm joint positions, rad.
        object_pose: (K, 7) carried object position and wxyz quaternion, world.
        target_pos: (K, 3) commanded TCP position (plan, then retreat), world.
        target_quat: (K, 4) commanded TCP orientation, wxyz.
    """

    time: NDArray[np.float64]
    tcp_pos: NDArray[np.float64]
    tcp_quat: NDArray[np.float64]
    gripper_cmd: NDArray[np.float64]
    gripper_width: NDArray[np.float64]
    q: NDArray[np.float64]
    object_pose: NDArray[np.float64]
    target_pos: NDArray[np.float64]
    target_quat: NDArray[np.float64]

    FIELDS = (
        "time",
        "tcp_pos",
        "tcp_quat",
        "gripper_cmd",
        "gripper_width",
        "q",
        "object_pose",
        "target_pos",
        "target_quat",
    )

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def get(self, name: str, default: Any = None) -> Any:
        return getattr(self, name, default) if name in self.FIELDS else default

    def to_dict(self) -> dict[str, list[Any]]:
        return {name: _floats(getattr(self, name)) for name in self.FIELDS}


@dataclass(frozen=True, eq=False)
class TrialOutcome:
    """What a trial did.

    Attributes:
        task: Task name.
        success: Whether the success predicate held.
        reason: None on success, else one of ``envs.success.FAILURE_REASONS``.
        contact: The first offending contact (or None).
        log: The executed trajectory at the control rate.
        tracking_error: Summary of the TCP error against the commanded pose over the plan
            (``rms_m``, ``max_m``, ``rms_rad``, ``max_rad``) and of the IK's own error, the
            distance between the plan's pose and the IK solution's, over the control ticks
            (``ik_max_m``, ``ik_max_rad``, 95th percentiles ``ik_p95_m``, ``ik_p95_rad``).
        wall_time_s: Wall-clock duration of the trial (simulation only, the scene build
            excluded: ``build_time_s``).
        sim_time_s: Simulated duration.
        plan_duration_s: Duration of the timed plan.
        events: Grasp / lift-off / release / loss times (``ContactHistory.to_dict``).
        detail: A sentence on why the trial failed (or None).
        build_time_s: Wall time to build the scene and the controller.
    """

    task: str
    success: bool
    reason: str | None
    contact: ContactEvent | None
    log: TrialLog
    tracking_error: dict[str, float]
    wall_time_s: float
    sim_time_s: float
    plan_duration_s: float
    events: dict[str, Any]
    detail: str | None = None
    build_time_s: float = 0.0

    def to_dict(self, include_log: bool = True) -> dict[str, Any]:
        """JSON-safe dict (no NaN: the log holds finite rows only)."""
        out: dict[str, Any] = {
            "task": self.task,
            "success": self.success,
            "reason": self.reason,
            "contact": None if self.contact is None else self.contact.to_dict(),
            "tracking_error": dict(self.tracking_error),
            "wall_time_s": self.wall_time_s,
            "sim_time_s": self.sim_time_s,
            "plan_duration_s": self.plan_duration_s,
            "events": self.events,
            "detail": self.detail,
            "build_time_s": self.build_time_s,
        }
        if include_log:
            out["log"] = self.log.to_dict()
        return out

    def same_result(self, other: TrialOutcome) -> bool:
        """Identical outcome and log (wall times aside): the determinism check."""
        a, b = self.to_dict(), other.to_dict()
        for d in (a, b):
            d.pop("wall_time_s")
            d.pop("build_time_s")
        return a == b


def _plan_from(plan: Any) -> Plan:
    return plan if isinstance(plan, Plan) else Plan.from_trajectory(plan)


def _retreat_poses(
    pos: NDArray[np.float64], quat: NDArray[np.float64], distance: float, s: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(M, 3) TCP positions moved by ``distance * min_jerk(s)`` along the tool's -z axis."""
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, quat)
    tool_z = R.reshape(3, 3)[:, 2]
    return np.asarray(pos[None, :] - (distance * min_jerk(s))[:, None] * tool_z[None, :])


class _Trial:
    """One trial's state; ``run`` executes it (see the module docstring)."""

    def __init__(self, task: str, situation: Any, plan: Plan, config: TrialConfig, env: Any = None):
        import envs  # the package API (make); imported late as envs/__init__ imports this module

        self.task = task
        self.config = config
        self.env = env if env is not None else envs.make(task, situation)
        self.model, self.data = self.env.model, self.env.data
        self.ids = self.env.ids
        self.task_config = self.env.config
        m, ids = self.model, self.ids
        control = config.control
        if config.use_task_rates:
            control = replace(control, control_dt=float(self.task_config.control_dt))
        self.control = control
        self.n_sub = max(1, round(control.control_dt / m.opt.timestep))
        self.dt_phys = float(m.opt.timestep)
        self.dt = self.n_sub * self.dt_phys
        horizon = config.horizon_s if config.horizon_s is not None else self.task_config.horizon_s
        self.horizon = float(horizon)

        d = self.data
        q_right = d.qpos[ids.right.qpos].copy()
        link0 = m.body("right/link0").id
        self.ik = ArmIK(q_right, control, base_pose=(d.xpos[link0].copy(), d.xquat[link0].copy()))
        self.q_left = d.qpos[ids.left.qpos].copy()
        self.impedance = arms_impedance(m, ids, control)
        self.impedance.set_target(np.concatenate([q_right, self.q_left]), np.zeros(14))
        # The law reads these arrays in place: writing them retargets it.
        self.q_target, self.qd_target = self.impedance.q_d, self.impedance.qd_d
        self.categories = geom_categories(m, ids)
        self.checks = task_checks(task)
        self.plan = plan
        self.timed = plan.timed(config.timing)
        self._schedule()

    def _schedule(self) -> None:
        """Commanded TCP pose and gripper per control tick: plan, retreat, settle."""
        cfg, timed = self.config, self.timed
        self.plan_duration = timed.duration
        n_plan = math.floor(self.plan_duration / self.dt + 1e-9) + 1
        t_plan = np.arange(n_plan) * self.dt
        P, Q, G = timed.sample(t_plan)
        released = bool(G[-1] == 0.0 and np.any(G == 1.0))
        n_ret = math.ceil(cfg.retreat_duration_s / self.dt) if released else 0
        n_settle = math.ceil(cfg.settle_s / self.dt)
        s = np.arange(1, n_ret + 1) / max(n_ret, 1)
        P_ret = _retreat_poses(P[-1], Q[-1], cfg.retreat_distance, s)
        P_end = P_ret[-1:] if n_ret else P[-1:]
        self.target_pos = np.concatenate([P, P_ret, np.repeat(P_end, n_settle, axis=0)])
        self.target_quat = np.concatenate([Q, np.repeat(Q[-1:], n_ret + n_settle, axis=0)])
        self.gripper = np.concatenate([G, np.full(n_ret + n_settle, G[-1])])
        self.n_plan = n_plan
        self.n_ticks = len(self.gripper)
        changed = np.ones(self.n_ticks, dtype=bool)
        changed[1:] = np.any(self.target_pos[1:] != self.target_pos[:-1], axis=1) | np.any(
            self.target_quat[1:] != self.target_quat[:-1], axis=1
        )
        self.target_changed = changed

    def _make_log(
        self,
        rows: int,
        time_log: NDArray[np.float64],
        qpos_log: NDArray[np.float64],
        tcp_pos_log: NDArray[np.float64],
        tcp_mat_log: NDArray[np.float64],
    ) -> TrialLog:
        """The ``TrialLog`` of the first ``rows`` ticks from the raw per-tick copies."""
        ids = self.ids
        qpos = qpos_log[:rows]
        quat = Rotation.from_matrix(tcp_mat_log[:rows].reshape(-1, 3, 3)).as_quat()
        quat = _normalise_quaternions(np.roll(quat, 1, axis=1))  # xyzw -> wxyz, continuous
        idx = np.minimum(np.arange(rows), self.n_ticks - 1)
        oq = ids.object_qpos
        return TrialLog(
            time=time_log[:rows].copy(),
            tcp_pos=tcp_pos_log[:rows].copy(),
            tcp_quat=quat,
            gripper_cmd=self.gripper[idx].copy(),
            gripper_width=qpos[:, ids.right.finger_qpos].sum(axis=1),
            q=qpos[:, ids.right.qpos].copy(),
            object_pose=qpos[:, oq : oq + 7].copy(),
            target_pos=self.target_pos[idx].copy(),
            target_quat=self.target_quat[idx].copy(),
        )

    def ik_dry_run(self) -> tuple[float | None, str | None]:
        """The trial's IK over the plan without physics: (time of ``ik_failed``, detail) or
        (None, None). The IK is open loop on ``q_d``, so this is exactly the IK of the trial;
        it restores the IK to its initial state afterwards."""
        ik = self.ik
        q0 = ik.configuration.q.copy()
        monitor = ReachMonitor(self.control)
        try:
            for k in range(self.n_ticks):
                t = k * self.dt
                try:
                    e_pos, e_rot = ik.step(self.target_pos[k], self.target_quat[k], self.dt)
                except mink.NoSolutionFound:
                    return t, f"the IK QP has no solution at t = {t:.3f} s"
                failed = monitor.update(t, e_pos, e_rot)
                if failed is not None:
                    assert monitor.bad_since is not None
                    return monitor.bad_since, failed
            return None, None
        finally:
            ik.reset(q0)

    def run(self, observer: Observer | None = None) -> TrialOutcome:
        wall0 = _time.perf_counter()
        m, d, ids, cfg = self.model, self.data, self.ids, self.config
        n_max = min(self.n_ticks, math.floor(self.horizon / self.dt + 1e-9))
        timed_out = n_max < self.n_ticks
        # Per tick only raw copies are logged (cheap); the log is derived after the loop.
        qpos_log = np.zeros((n_max + 1, m.nq))
        tcp_pos_log = np.zeros((n_max + 1, 3))
        tcp_mat_log = np.zeros((n_max + 1, 9))
        time_log = np.zeros(n_max + 1)
        history = ContactHistory()
        cats = self.categories
        alarms = alarm_matrix(cats, pair_table(after_lift_off=False, after_release=False))
        screen = AlarmScreen(alarms)
        any_alarm = screen.any_alarm
        grip_pairs = grip_matrix(cats)
        ik_max = [0.0, 0.0]
        ik_errors = np.zeros((n_max, 2))  # (ticks, [m, rad]) the IK's own error per tick
        ik_ticks = 0
        tcp = ids.right.tcp_site
        grip_act = ids.right.gripper_actuator
        imp = self.impedance
        apply, step1, step2 = imp.apply, mujoco.mj_step1, mujoco.mj_step2
        q_target, qd_target = self.q_target, self.qd_target
        rs = imp.slot(0, 7)
        # The right arm's targets as views (its joints are consecutive: ``rs`` is a slice).
        q_right, qd_right = q_target[rs], qd_target[rs]
        if not (np.shares_memory(q_right, q_target) and np.shares_memory(qd_right, qd_target)):
            raise RuntimeError("The right arm's joints must be consecutive in the scene.")
        dt_phys, n_sub = self.dt_phys, self.n_sub
        slow_squared = 0.99 * cfg.max_joint_speed**2
        reason: str | None = None
        detail: str | None = None
        contact: ContactEvent | None = None
        reach = ReachMonitor(self.control)
        diverged_at: float | None = None
        close_time: float | None = None
        not_held_since: float | None = None
        prev_cmd = -1.0
        k = 0
        rows = 0
        # Views into the data (its buffers never move): fewer binding calls per tick.
        qpos, qvel, tcp_pos, tcp_mat = d.qpos, d.qvel, d.site_xpos[tcp], d.site_xmat[tcp]
        ik = self.ik
        gripper, changed = self.gripper.tolist(), self.target_changed.tolist()
        for k in range(n_max):
            t = k * self.dt
            cmd = gripper[k]
            tp, tq = self.target_pos[k], self.target_quat[k]
            # Log the state at the start of the tick (with this tick's command).
            time_log[k] = d.time
            qpos_log[k] = qpos
            tcp_pos_log[k] = tcp_pos
            tcp_mat_log[k] = tcp_mat
            rows = k + 1

            # Gripper events and grasp state (control rate).
            if cmd != prev_cmd:
                d.ctrl[grip_act] = scene.GRIPPER_CLOSED if cmd == 1.0 else scene.GRIPPER_OPEN
                if cmd == 1.0:
                    close_time = t
                elif history.grasp_time is not None and history.release_time is None:
                    history.release_time = t
                    alarms = alarm_matrix(
                        cats, pair_table(history.lift_off_time is not None, after_release=True)
                    )
                    screen.set_alarms(alarms)
                prev_cmd = cmd
            if cmd == 1.0 and history.release_time is None:
                held = is_held_fast(m, d, grip_pairs)
                if history.grasp_time is None:
                    if held:
                        history.grasp_time = t
                    elif close_time is not None and t - close_time > GRASP_TIMEOUT_S:
                        reason, detail = "grasp_failed", "the object was not held after closing"
                else:
                    if held:
                        not_held_since = None
                    elif not_held_since is None:
                        not_held_since = t
                    elif t - not_held_since > cfg.lost_grace_s and history.lost_time is None:
                        history.lost_time = not_held_since
                        if history.lift_off_time is None:
                            reason, detail = "grasp_failed", "the object slipped before lift-off"
                        else:
                            reason, detail = "dropped", "the object was lost during transport"
                    if history.lift_off_time is None and self.checks.out_of_source(
                        m, d, ids, self.task_config
                    ):
                        history.lift_off_time = t
                        alarms = alarm_matrix(
                            cats, pair_table(after_lift_off=True, after_release=False)
                        )
                        screen.set_alarms(alarms)
            if reason is not None and cfg.stop_on_failure:
                break

            # IK tick.
            try:
                e_pos, e_rot = ik.step(tp, tq, self.dt, changed[k])
            except mink.NoSolutionFound:
                reason, detail = "ik_failed", f"the IK QP has no solution at t = {t:.3f} s"
                break
            ik_errors[ik_ticks] = e_pos, e_rot
            ik_ticks += 1
            if e_pos > ik_max[0]:
                ik_max[0] = e_pos
            if e_rot > ik_max[1]:
                ik_max[1] = e_rot
            failed = reach.update(t, e_pos, e_rot)
            if failed is not None:
                reason, detail = "ik_failed", failed
                break
            qd = ik.qd
            qd_right[:] = qd
            increment = qd * dt_phys

            # Physics steps: impedance at every step, toward q_d interpolated along the tick.
            for _ in range(n_sub):
                q_right += increment
                step1(m, d)
                apply(d)
                step2(m, d)
                if contact is None and any_alarm(d):
                    contact = offending_contact(m, d, ids, self.task, self.task_config, alarms)
                    if contact is not None:
                        history.first_offending = contact
            q_right[:] = ik.q

            # Instability: MuJoCo resets the data on a bad acceleration (time jumps back), or
            # the state is not finite / too fast (a NaN fails the comparisons). |qvel|^2 well
            # below the squared limit bounds every joint speed: the max is then not needed.
            if not d.time > t or (
                not float(qvel @ qvel) < slow_squared
                and not float(np.abs(qvel).max()) <= cfg.max_joint_speed
            ):
                reason, detail = "unstable_sim", f"the simulation diverged at t = {t:.3f} s"
                diverged_at = t + self.dt
                break
            if contact is not None and reason is None:
                reason = contact.reason
                detail = f"{contact.geom1} touched {contact.geom2} at t = {contact.time:.3f} s"
                if cfg.stop_on_failure:
                    break
            if observer is not None:
                observer(m, d, float(d.time))
        else:
            # Final row: the state the verdict is taken on.
            mujoco.mj_forward(m, d)
            k = n_max
            time_log[k] = d.time
            qpos_log[k] = d.qpos
            tcp_pos_log[k] = d.site_xpos[tcp]
            tcp_mat_log[k] = d.site_xmat[tcp]
            rows = n_max + 1
            if reason is None:
                if timed_out:
                    reason = "timeout"
                    detail = (
                        f"the plan, retreat and settling need {self.n_ticks * self.dt:.2f} s, "
                        f"more than the horizon of {self.horizon:.2f} s"
                    )
                else:
                    verdict = judge(
                        self.task, m, d, ids, history, self.task_config, self.categories
                    )
                    reason = verdict.reason
                    if reason is not None:
                        detail = f"final check: {reason}"

        trial_log = self._make_log(rows, time_log, qpos_log, tcp_pos_log, tcp_mat_log)
        wall = _time.perf_counter() - wall0
        n_eval = min(rows, self.n_plan)
        ep = np.linalg.norm(trial_log.tcp_pos[:n_eval] - trial_log.target_pos[:n_eval], axis=1)
        er = quaternion_angle(trial_log.tcp_quat[:n_eval], trial_log.target_quat[:n_eval])
        tracking = {
            "rms_m": float(np.sqrt(np.mean(ep**2))) if n_eval else 0.0,
            "max_m": float(ep.max()) if n_eval else 0.0,
            "rms_rad": float(np.sqrt(np.mean(er**2))) if n_eval else 0.0,
            "max_rad": float(er.max()) if n_eval else 0.0,
            "ik_max_m": float(ik_max[0]),
            "ik_max_rad": float(ik_max[1]),
            "ik_p95_m": float(np.percentile(ik_errors[:ik_ticks, 0], 95)) if ik_ticks else 0.0,
            "ik_p95_rad": float(np.percentile(ik_errors[:ik_ticks, 1], 95)) if ik_ticks else 0.0,
        }
        sim_time = float(d.time) if diverged_at is None else diverged_at
        return TrialOutcome(
            task=self.task,
            success=reason is None,
            reason=reason,
            contact=contact,
            log=trial_log,
            tracking_error=tracking,
            wall_time_s=wall,
            sim_time_s=sim_time,
            plan_duration_s=self.plan_duration,
            events=history.to_dict(),
            detail=detail,
        )


def check_ik(
    task: str,
    situation: Any,
    plan: Plan | Any,
    config: TrialConfig | None = None,
    env: Any = None,
) -> tuple[float | None, str | None]:
    """Kinematic check of a plan: the trial's own IK over the plan, no physics (fast).

    Returns:
        (time, detail) of the first ``ik_failed`` the trial would report, or (None, None).
    """
    return _Trial(task, situation, _plan_from(plan), config or TrialConfig(), env=env).ik_dry_run()


def run_trial(
    task: str,
    situation: Any,
    plan: Plan | Any,
    config: TrialConfig | None = None,
    observer: Observer | None = None,
    env: Any = None,
) -> TrialOutcome:
    """Execute ``plan`` in ``situation`` of ``task`` and judge it (see the module docstring).

    Args:
        task: Registered task name.
        situation: ``envs.Situation`` of that task.
        plan: A ``Plan`` or a ``fwmg.Trajectory``-like object (``Plan.from_trajectory``).
        config: Trial settings (defaults: ``TrialConfig()``).
        observer: Called after every control tick with (model, data, time).
        env: A freshly made or reset ``envs.make(task, situation)`` to reuse (optional).

    Returns:
        The outcome; failures are outcomes, never exceptions.
    """
    t0 = _time.perf_counter()
    trial = _Trial(task, situation, _plan_from(plan), config or TrialConfig(), env=env)
    build = _time.perf_counter() - t0
    outcome = trial.run(observer)
    return replace(outcome, build_time_s=build)
