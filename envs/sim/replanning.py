"""Online re-generation of a trial's plan from the target frame observed while it moves.

``run_trial(..., replanner=Replanner(generate, rate_hz))``: during the transport (from the plan's
first closed-gripper knot to its release) the trial reads frame 2 from the simulation every
``1 / rate_hz`` seconds (the target container's ``target_frame`` site, as a tracker would report
it) and asks ``generate(frame2)`` for the whole plan in the frames observed then. The new plan
keeps the first plan's time stamps and gripper commands: the motion goes on from the current
progress index, only the path ahead changes.

Smoothness (:class:`OnlineCommand`): the command does not jump to a new plan. Between replans at
``t_j`` and ``t_j + T`` it moves linearly from the previous plan to the new one,
``x(t) = P_{j-1}(t) + (t - t_j) / T (P_j(t) - P_{j-1}(t))`` (orientations by slerp with the same
fraction), which is continuous at every replan: at ``t_j + T`` it equals ``P_j``, where the next
blend starts. The command lags the observation by one period; its velocity changes at a replan by
the change in the plans' rate of change over a period, which is of the order of the target's
acceleration times ``T``, not of the target's displacement over ``T`` (what switching plans at
once would give).

After the plan, the retreat and the settling start from the last command, as in
``envs.sim.trial.schedule_plan``.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.sim.plan import InvalidPlanError, Plan, TimedPlan, TimingConfig
from fwmg.frames import Frame
from fwmg.quaternion import slerp_rows

REPLAN_RATE_HZ = 50.0
"""Default re-generation rate, Hz."""
RATE_RANGE_HZ = (20.0, 100.0)
"""Allowed re-generation rates, Hz."""


@dataclass(frozen=True)
class Replanner:
    """How a trial re-generates its plan online (module docstring).

    Attributes:
        generate: Frame 2 (world, observed) -> the whole plan for it: a ``Plan`` or a
            ``fwmg.Trajectory``-like object with the first plan's number of points, time stamps
            and gripper commands.
        rate_hz: Re-generation rate (:data:`RATE_RANGE_HZ`).
    """

    generate: Callable[[Frame], Any]
    rate_hz: float = REPLAN_RATE_HZ

    def __post_init__(self) -> None:
        lo, hi = RATE_RANGE_HZ
        if not (isinstance(self.rate_hz, (int, float)) and lo <= self.rate_hz <= hi):
            raise ValueError(
                f"Replanner.rate_hz must be in [{lo:g}, {hi:g}] Hz, got {self.rate_hz!r}."
            )


def _as_plan(plan: Any) -> Plan:
    return plan if isinstance(plan, Plan) else Plan.from_trajectory(plan)


class OnlineCommand:
    """The commanded TCP pose per control tick of a replanned trial (module docstring).

    Args:
        plan: The first plan (what the trial would execute open loop).
        timing: The trial's timing config (the plan's knots).
        replanner: The re-generation.
        dt: Control period, s.
        target_pos, target_quat: (N, 3), (N, 4) the open-loop schedule's commands (plan,
            retreat, settling), overwritten tick by tick here.
        n_plan: Ticks of the plan itself.
        retreat: ``(P_last, Q_last) -> (n_ret, 3)`` retreat positions from the last command.
        observe: () -> frame 2 observed now (world).
    """

    def __init__(
        self,
        plan: Plan,
        timing: TimingConfig,
        replanner: Replanner,
        dt: float,
        target_pos: NDArray[np.float64],
        target_quat: NDArray[np.float64],
        n_plan: int,
        retreat: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
        observe: Callable[[], Frame],
    ) -> None:
        if plan.time is None:
            raise InvalidPlanError(
                "Online re-generation needs time-stamped plans (the protocol's methods give "
                "them); this plan has no time stamps."
            )
        self.plan = plan
        self.first_time: NDArray[np.float64] = plan.time
        self.timing = timing
        self.replanner = replanner
        self.dt = dt
        self.period = max(1, round(1.0 / (replanner.rate_hz * dt)))
        self.target_pos = target_pos.copy()
        self.target_quat = target_quat.copy()
        self.n_plan = n_plan
        self.retreat = retreat
        self.observe = observe
        timed = plan.timed(timing)
        closed = np.flatnonzero(timed.gripper == 1.0)
        if closed.size:
            t_close = float(timed.time[closed[0]])
            opened = closed[-1] + 1
            t_open = float(timed.time[opened]) if opened < len(timed.time) else timed.duration
        else:
            t_close = t_open = float("inf")
        # Replans at the ticks of the transport, every ``period`` ticks from its first.
        self.first_tick = int(np.ceil(t_close / dt - 1e-9)) if np.isfinite(t_close) else n_plan
        self.last_tick = min(n_plan, int(np.ceil(t_open / dt - 1e-9)))
        self.prev: TimedPlan = timed
        self.cur: TimedPlan = timed
        self.cur_tick = 0
        self.latencies_s: list[float] = []
        self.largest_change_m = 0.0

    def _replan(self, k: int) -> None:
        frame2 = self.observe()
        t0 = _time.perf_counter()
        new = _as_plan(self.replanner.generate(frame2))
        self.latencies_s.append(_time.perf_counter() - t0)
        first = self.plan
        same_time = new.time is not None and np.array_equal(new.time, self.first_time)
        if len(new) != len(first) or not (same_time and np.array_equal(new.gripper, first.gripper)):
            raise InvalidPlanError(
                "A re-generated plan must keep the first plan's points, time stamps and gripper "
                f"commands ({len(first)} points); got {len(new)} points with other "
                "time stamps or gripper commands."
            )
        timed = new.timed(self.timing)
        change = np.linalg.norm(timed.positions - self.cur.positions, axis=1).max()
        self.largest_change_m = max(self.largest_change_m, float(change))
        self.prev, self.cur, self.cur_tick = self.cur, timed, k

    def pose(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
        """(position, quaternion, changed) commanded at tick ``k`` (ticks in order from 0)."""
        if k < self.n_plan:
            if self.first_tick <= k < self.last_tick and (k - self.first_tick) % self.period == 0:
                self._replan(k)
            t = np.array([k * self.dt])
            p_cur, q_cur, _ = self.cur.sample(t)
            alpha = min(1.0, (k - self.cur_tick) / self.period)
            if alpha < 1.0:
                p_prev, q_prev, _ = self.prev.sample(t)
                p = p_prev + alpha * (p_cur - p_prev)
                q = slerp_rows(q_prev, q_cur, np.array([alpha]))
            else:
                p, q = p_cur, q_cur
            self.target_pos[k], self.target_quat[k] = p[0], q[0]
            if k == self.n_plan - 1:
                self._tail(p[0], q[0])
        changed = k == 0 or bool(
            np.any(self.target_pos[k] != self.target_pos[k - 1])
            or np.any(self.target_quat[k] != self.target_quat[k - 1])
        )
        return self.target_pos[k], self.target_quat[k], changed

    def _tail(self, p_last: NDArray[np.float64], q_last: NDArray[np.float64]) -> None:
        """Retreat and settling from the last command of the plan."""
        n = self.n_plan
        P_ret = self.retreat(p_last, q_last)
        n_ret = len(P_ret)
        self.target_pos[n : n + n_ret] = P_ret
        self.target_pos[n + n_ret :] = P_ret[-1] if n_ret else p_last
        self.target_quat[n:] = q_last

    def summary(self) -> dict[str, Any]:
        """Rate, number of replans, latency (median, p99, ms) and the largest plan change (m)."""
        lat = np.asarray(self.latencies_s) * 1e3
        return {
            "rate_hz": float(self.replanner.rate_hz),
            "replans": len(lat),
            "latency_median_ms": float(np.median(lat)) if lat.size else None,
            "latency_p99_ms": float(np.percentile(lat, 99)) if lat.size else None,
            "largest_change_m": self.largest_change_m,
        }
