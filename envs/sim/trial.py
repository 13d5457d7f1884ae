"""``run_trial(task, situation, plan) -> TrialOutcome``: execute a plan in simulation, honestly.

Timeline of a trial (simulation time from 0):

1. The plan is timed (``Plan.timed``) and sampled at every control tick; the controller
   (``envs.sim.control``) tracks it: IK at the control rate, joint impedance at the physics rate,
   the gripper actuator commanded open (``scene.GRIPPER_OPEN``) or closed (``GRIPPER_CLOSED``).
2. After the plan, if its last gripper command is open and a release happened, the TCP retreats
   along its own tool -z axis by ``retreat_distance`` (minimum-jerk, ``retreat_duration_s``);
   not under :data:`NO_RETREAT`, for plans that end with their own withdrawal.
3. The arm then holds for ``settle_s`` (1 s) and the success predicate is evaluated
   (``envs.sim.success.judge``).

Monitoring: contacts at every physics step (``envs.sim.success.offending_contact``; the first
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
from typing import TYPE_CHECKING, Any

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import SituationError
from envs.sim.control import ControlConfig, ReachMonitor
from envs.sim.episode import Episode
from envs.sim.ik_replay import ik_key, replay_for
from envs.sim.plan import Plan, TimingConfig, min_jerk, quaternion_angle
from envs.sim.replanning import OnlineCommand, Replanner
from envs.sim.task_env import make
from envs.sim.trial_outcome import TrialOutcome, log_from_rows
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.plan import TimedPlan
    from envs.sim.task_config import AnyTaskConfig
    from envs.sim.task_env import TaskEnv
    from envs.situation import Situation

Observer = Callable[[mujoco.MjModel, mujoco.MjData, float], None]
"""Called after every control tick with (model, data, time); used by ``render_trial``."""


@dataclass(frozen=True)
class TrialConfig:
    """Settings of a trial (defaults documented in the module docstring).

    Attributes:
        control: Controller settings; ``control.control_dt`` is replaced by the task's
            ``control_dt`` when ``use_task_rates``.
        timing: Limits used to time an untimed plan.
        retreat_distance: Retreat along the tool -z axis after the final release, m; 0: none
            (the plan has its own withdrawal: ``NO_RETREAT``).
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


NO_RETREAT = TrialConfig(retreat_distance=0.0)
"""The trial of a plan that ends with its own withdrawal (``experiments.plan_rules``'s shared
rules): no retreat after the plan."""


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


@dataclass(frozen=True, eq=False)
class Schedule:
    """The commands of a trial per control tick: the plan, the retreat, the settling.

    Attributes:
        target_pos: (N, 3) commanded TCP position, world.
        target_quat: (N, 4) commanded TCP orientation, wxyz.
        gripper: (N,) gripper command, 0 open / 1 closed.
        changed: (N,) whether the pose differs from the previous tick's.
        n_plan: Ticks of the plan itself (the first ``n_plan`` rows).
        dt: Control period, s.
    """

    target_pos: NDArray[np.float64]
    target_quat: NDArray[np.float64]
    gripper: NDArray[np.float64]
    changed: NDArray[np.bool_]
    n_plan: int
    dt: float

    def __len__(self) -> int:
        return int(self.gripper.shape[0])


def schedule_plan(timed: TimedPlan, dt: float, config: TrialConfig) -> Schedule:
    """Sample a timed plan at every control tick, then add the retreat and the settling."""
    n_plan = math.floor(timed.duration / dt + 1e-9) + 1
    t_plan = np.arange(n_plan) * dt
    P, Q, G = timed.sample(t_plan)
    released = bool(G[-1] == 0.0 and np.any(G == 1.0))
    retreats = released and config.retreat_distance > 0
    n_ret = math.ceil(config.retreat_duration_s / dt) if retreats else 0
    n_settle = math.ceil(config.settle_s / dt)
    s = np.arange(1, n_ret + 1) / max(n_ret, 1)
    P_ret = _retreat_poses(P[-1], Q[-1], config.retreat_distance, s)
    P_end = P_ret[-1:] if n_ret else P[-1:]
    target_pos = np.concatenate([P, P_ret, np.repeat(P_end, n_settle, axis=0)])
    target_quat = np.concatenate([Q, np.repeat(Q[-1:], n_ret + n_settle, axis=0)])
    gripper = np.concatenate([G, np.full(n_ret + n_settle, G[-1])])
    changed = pose_changes(target_pos, target_quat)
    return Schedule(target_pos, target_quat, gripper, changed, n_plan, dt)


def pose_changes(
    target_pos: NDArray[np.float64], target_quat: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(N,) whether each pose differs from the one before (the first always does): what
    ``ArmIK.step`` would find by comparing, given to it instead."""
    changed = np.ones(len(target_pos), dtype=bool)
    changed[1:] = np.any(target_pos[1:] != target_pos[:-1], axis=1) | np.any(
        target_quat[1:] != target_quat[:-1], axis=1
    )
    return changed


def trial_control(config: TrialConfig, task_config: AnyTaskConfig) -> ControlConfig:
    """The controller settings of a trial: the task's control rate when ``use_task_rates``."""
    if config.use_task_rates:
        return replace(config.control, control_dt=float(task_config.control_dt))
    return config.control


class _Trial:
    """One trial: an ``Episode`` driven by a timed plan; ``run`` executes it (module docstring)."""

    def __init__(
        self,
        task: str,
        situation: Situation,
        plan: Plan,
        config: TrialConfig,
        env: TaskEnv | None = None,
        replanner: Replanner | None = None,
    ):
        self.task = task
        self.config = config
        self.env = make(task, situation) if env is None else _reset_scene(env, task, situation)
        self.task_config = self.env.config
        control = trial_control(config, self.task_config)
        self.control = control
        n_sub = max(1, round(control.control_dt / self.env.model.opt.timestep))
        self.dt = n_sub * float(self.env.model.opt.timestep)
        horizon = config.horizon_s if config.horizon_s is not None else self.task_config.horizon_s
        self.horizon = float(horizon)
        self.plan = plan
        self.timed = plan.timed(config.timing)
        self.plan_duration = self.timed.duration
        self.schedule = schedule_plan(self.timed, self.dt, config)
        self.n_ticks = len(self.schedule)
        self.n_max = min(self.n_ticks, math.floor(self.horizon / self.dt + 1e-9))
        self.episode = Episode(task, self.env, config, control, capacity=self.n_max)
        self.ik = self.episode.ik
        self.online = None if replanner is None else self._online(replanner)
        if replanner is None:  # the plan's IK, when a check of this plan ran it already
            sched = self.schedule
            n = sched.n_plan
            key = ik_key(self.ik, self.dt, sched.target_pos[:n], sched.target_quat[:n])
            record = replay_for(key)
            if record is not None:
                self.ik.replay(record)

    def _online(self, replanner: Replanner) -> OnlineCommand:
        """The online command over this trial's schedule (``envs.sim.replanning``)."""
        sched, config, env = self.schedule, self.config, self.env
        n_settle = math.ceil(config.settle_s / self.dt)
        n_ret = len(sched) - sched.n_plan - n_settle
        s = np.arange(1, n_ret + 1) / max(n_ret, 1)
        data, site = env.data, env.ids.target_site

        def retreat(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
            return _retreat_poses(p, q, config.retreat_distance, s)

        def observe() -> Frame:
            return Frame(data.site_xmat[site].reshape(3, 3), data.site_xpos[site])

        return OnlineCommand(
            self.plan,
            config.timing,
            replanner,
            self.dt,
            sched.target_pos,
            sched.target_quat,
            sched.n_plan,
            retreat,
            observe,
        )

    def ik_dry_run(self) -> tuple[float | None, str | None]:
        """The trial's IK over the plan without physics: (time of ``ik_failed``, detail) or
        (None, None). The IK is open loop on ``q_d``, so this is exactly the IK of the trial;
        it restores the IK to its initial state afterwards."""
        ik, sched = self.ik, self.schedule
        q0 = ik.configuration.q.copy()
        monitor = ReachMonitor(self.control)
        try:
            for k in range(self.n_ticks):
                t = k * self.dt
                try:
                    e_pos, e_rot = ik.step(sched.target_pos[k], sched.target_quat[k], self.dt)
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
        ep, sched, n_max = self.episode, self.schedule, self.n_max
        m, d = ep.model, ep.data
        timed_out = n_max < self.n_ticks
        gripper, changed = sched.gripper.tolist(), sched.changed.tolist()
        target_pos, target_quat = sched.target_pos, sched.target_quat
        tick, online = ep.tick, self.online
        for k in range(n_max):
            if online is None:
                going_on = tick(gripper[k], (target_pos[k], target_quat[k]), changed[k])
            else:
                p, q, moved = online.pose(k)
                going_on = tick(gripper[k], (p, q), moved)
            if not going_on:
                break
            if observer is not None:
                observer(m, d, float(d.time))
        else:
            # Final row: the state the verdict is taken on.
            last = min(n_max, self.n_ticks - 1)
            if online is not None:
                target_pos, target_quat = online.target_pos, online.target_quat
            ep.final_row(gripper[last], (target_pos[last], target_quat[last]))
            if ep.reason is None:
                if timed_out:
                    ep.reason = "timeout"
                    ep.detail = (
                        f"the plan, retreat and settling need {self.n_ticks * self.dt:.2f} s, "
                        f"more than the horizon of {self.horizon:.2f} s"
                    )
                else:
                    ep.reason = ep.judge().reason
                    if ep.reason is not None:
                        ep.detail = f"final check: {ep.reason}"

        trial_log = log_from_rows(ep.logged(), ep.ids)
        wall = _time.perf_counter() - wall0
        n_eval = min(len(trial_log), sched.n_plan)
        e_p = np.linalg.norm(trial_log.tcp_pos[:n_eval] - trial_log.target_pos[:n_eval], axis=1)
        e_r = quaternion_angle(trial_log.tcp_quat[:n_eval], trial_log.target_quat[:n_eval])
        tracking = {
            "rms_m": float(np.sqrt(np.mean(e_p**2))) if n_eval else 0.0,
            "max_m": float(e_p.max()) if n_eval else 0.0,
            "rms_rad": float(np.sqrt(np.mean(e_r**2))) if n_eval else 0.0,
            "max_rad": float(e_r.max()) if n_eval else 0.0,
            **ep.ik_summary(),
        }
        sim_time = float(d.time) if ep.diverged_at is None else ep.diverged_at
        return TrialOutcome(
            task=self.task,
            success=ep.reason is None,
            reason=ep.reason,
            contact=ep.contact,
            log=trial_log,
            tracking_error=tracking,
            wall_time_s=wall,
            sim_time_s=sim_time,
            plan_duration_s=self.plan_duration,
            events=ep.history.to_dict(),
            detail=ep.detail,
            replan=None if online is None else online.summary(),
        )


def check_ik(
    task: str,
    situation: Situation,
    plan: Plan | Any,
    config: TrialConfig | None = None,
    env: TaskEnv | None = None,
) -> tuple[float | None, str | None]:
    """Kinematic check of a plan: the trial's own IK over the plan, no physics (fast).

    Returns:
        (time, detail) of the first ``ik_failed`` the trial would report, or (None, None).
    """
    return _Trial(task, situation, _plan_from(plan), config or TrialConfig(), env=env).ik_dry_run()


def _reset_scene(env: TaskEnv, task: str, situation: Situation) -> TaskEnv:
    """``env`` back at its start, after checking that it is the scene of ``situation``: a
    trial on a scene left where an earlier trial ended would start from that end."""
    if env.task.name != task or env.situation != situation:
        raise SituationError(
            f"the env given to the trial is a scene of {env.task.name!r} in another situation "
            f"than the trial's ({task!r}): pass envs.make({task!r}, situation) or env=None."
        )
    env.reset()
    return env


def run_trial(
    task: str,
    situation: Situation,
    plan: Plan | Any,
    config: TrialConfig | None = None,
    observer: Observer | None = None,
    env: TaskEnv | None = None,
    replanner: Replanner | None = None,
) -> TrialOutcome:
    """Execute ``plan`` in ``situation`` of ``task`` and judge it (see the module docstring).

    Args:
        task: Registered task name.
        situation: ``envs.Situation`` of that task.
        plan: A ``Plan`` or a ``fwmg.Trajectory``-like object (``Plan.from_trajectory``).
        config: Trial settings (defaults: ``TrialConfig()``).
        observer: Called after every control tick with (model, data, time).
        env: An ``envs.make(task, situation)`` to reuse (optional); the trial resets it first.
        replanner: Re-generate the plan online from the observed target frame
            (``envs.sim.replanning``); None executes ``plan`` open loop.

    Returns:
        The outcome; failures are outcomes, never exceptions.
    """
    t0 = _time.perf_counter()
    trial = _Trial(
        task, situation, _plan_from(plan), config or TrialConfig(), env=env, replanner=replanner
    )
    build = _time.perf_counter() - t0
    outcome = trial.run(observer)
    return replace(outcome, build_time_s=build)
