"""A Cartesian plan for the right hand, and the timing of untimed paths.

A ``Plan`` is what a method hands to the simulator: TCP positions (N, 3) in the world frame
(= right arm base frame), TCP orientations (N, 4) as ``wxyz`` unit quaternions, a gripper
command (N,) per point (0 open, 1 closed) and optionally a time stamp (N,) per point.

Timing of an untimed path (``Plan.time is None``), see ``TimingConfig``:

1. The path is cut into segments at gripper events: point ``i`` is an event when its command
   differs from point ``i - 1``'s. A segment runs, with the command of its first point, up to
   and including the next event point, so the hand arrives at the event pose (e.g. the grasp
   pose) before the command changes. Corners of the polyline are not rounded.
2. Along a segment, the path parameter of point ``i`` is
   ``u_i = sum_{k<i} max(|x_{k+1} - x_k| / v_max, angle(q_k, q_{k+1}) / w_max)`` (seconds at
   full speed), so that a pure rotation is timed by the rotation-rate limit ``w_max`` and a pure
   translation by the TCP speed limit ``v_max``.
3. The segment is traversed with a minimum-jerk profile
   ``u(t) = U (10 s^3 - 15 s^4 + 6 s^5)``, ``s = t / T``, whose peak rate is ``1.875 U / T``
   and peak acceleration ``5.7735 U / T^2``. The duration is the smallest ``T`` that keeps the
   TCP speed below ``v_max``, the rotation rate below ``w_max`` and the TCP acceleration
   (path length ``L``) below ``a_max``: ``T = max(1.875 U, sqrt(5.7735 L / a_max), t_min)``.
4. At every gripper event the TCP dwells at the event pose for ``gripper_dwell_s`` with the new
   command, so that the fingers have closed (or opened) before the hand moves on; this includes
   an event at the last point (the final release).

Between path points positions are interpolated linearly and orientations by slerp, both over
``u``. A timed plan is used as given (shifted to start at 0) and interpolated the same way over
time; its gripper command switches at the first point that carries the new value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import InvalidTrajectoryError
from fwmg.quaternion import continuous, normalise, quaternion_angle
from fwmg.quaternion import slerp_rows as slerp
from fwmg.trajectory import gripper_closed

MIN_JERK_PEAK_RATE = 1.875
"""Peak of ``d/ds (10 s^3 - 15 s^4 + 6 s^5)`` on [0, 1] (at s = 1/2)."""

MIN_JERK_PEAK_ACCEL = 10.0 / np.sqrt(3.0)
"""Peak of ``|d^2/ds^2 (10 s^3 - 15 s^4 + 6 s^5)|`` on [0, 1] (at s = 1/2 -+ sqrt(3)/6)."""


class InvalidPlanError(InvalidTrajectoryError):
    """A plan's arrays are malformed (shapes, NaN, non-unit quaternions, gripper values, time)."""


@dataclass(frozen=True)
class TimingConfig:
    """Limits used to time an untimed path (see the module docstring).

    Attributes:
        max_speed: Maximum TCP speed ``v_max``, m/s.
        max_acceleration: Maximum TCP acceleration ``a_max``, m/s^2.
        max_rotation_rate: Maximum TCP rotation rate ``w_max``, rad/s.
        min_segment_duration: Shortest duration ``t_min`` of a segment, s.
        gripper_dwell_s: Time the TCP holds still at each gripper event, s.
    """

    max_speed: float = 0.25
    max_acceleration: float = 1.0
    max_rotation_rate: float = 1.0
    min_segment_duration: float = 0.2
    gripper_dwell_s: float = 0.8

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_acceleration", "max_rotation_rate"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidPlanError(
                    f"TimingConfig.{name} must be a positive number, got {value}."
                )
        for name in ("min_segment_duration", "gripper_dwell_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidPlanError(f"TimingConfig.{name} must be >= 0, got {value}.")


def min_jerk(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` on s in [0, 1] (clipped)."""
    s = np.clip(s, 0.0, 1.0)
    return np.asarray(s**3 * (10.0 - 15.0 * s + 6.0 * s**2))


@dataclass(frozen=True, eq=False)
class Plan:
    """A Cartesian plan for the right hand's TCP.

    Attributes:
        positions: (N, 3) TCP positions, world frame, metres.
        orientations: (N, 4) TCP orientations, unit ``wxyz`` quaternions (normalised here and
            made sign-continuous).
        gripper: (N,) gripper command per point, 0 (open) or 1 (closed).
        time: (N,) non-decreasing seconds, or None to time the path with ``TimingConfig``.
    """

    positions: NDArray[np.float64]
    orientations: NDArray[np.float64]
    gripper: NDArray[np.float64]
    time: NDArray[np.float64] | None = None
    _cache: dict[str, object] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        X = np.array(self.positions, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != 3 or X.shape[0] < 1:
            raise InvalidPlanError(
                f"Plan positions must have shape (N, 3) with N >= 1, got {X.shape}."
            )
        n = X.shape[0]
        Q = np.array(self.orientations, dtype=np.float64)
        if Q.shape != (n, 4):
            raise InvalidPlanError(
                f"Plan orientations must have shape ({n}, 4) (wxyz quaternions), got {Q.shape}."
            )
        G = np.array(self.gripper, dtype=np.float64)
        if G.shape != (n,):
            raise InvalidPlanError(f"Plan gripper must have shape ({n},), got {G.shape}.")
        for what, arr in (("positions", X), ("orientations", Q), ("gripper", G)):
            if not np.all(np.isfinite(arr)):
                raise InvalidPlanError(f"Plan {what} contain NaN or inf; they must be finite.")
        norms = np.linalg.norm(Q, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-3):
            worst = float(norms[np.argmax(np.abs(norms - 1.0))])
            raise InvalidPlanError(
                f"Plan orientations must be unit wxyz quaternions (|q| = 1 within 1e-3); "
                f"found a norm of {worst:.6g}."
            )
        if not np.all((G == 0.0) | (G == 1.0)):
            bad = sorted({float(g) for g in G[(G != 0.0) & (G != 1.0)]})[:5]
            raise InvalidPlanError(
                f"Plan gripper values must be 0 (open) or 1 (closed); got {bad}."
            )
        T = None
        if self.time is not None:
            T = np.array(self.time, dtype=np.float64)
            if T.shape != (n,):
                raise InvalidPlanError(f"Plan time must have shape ({n},), got {T.shape}.")
            if not np.all(np.isfinite(T)):
                raise InvalidPlanError("Plan time contains NaN or inf; it must be finite.")
            if np.any(np.diff(T) < 0):
                raise InvalidPlanError("Plan time must be non-decreasing.")
        Q = continuous(normalise(Q), positive_first=False)
        for array in (X, Q, G, T):
            if array is not None:
                array.setflags(write=False)
        object.__setattr__(self, "positions", X)
        object.__setattr__(self, "orientations", Q)
        object.__setattr__(self, "gripper", G)
        object.__setattr__(self, "time", T)

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @classmethod
    def from_trajectory(cls, trajectory: object, gripper_default: float = 0.0) -> Plan:
        """A plan from a ``fwmg.Trajectory``-like object.

        Args:
            trajectory: Anything with ``positions`` (N, 3), ``orientations`` (N, 4) ``wxyz``,
                and optionally ``gripper`` (N,) and ``time`` (N,). A continuous gripper value
                is thresholded at 0.5.
            gripper_default: Gripper command used when the trajectory carries none.

        Raises:
            InvalidPlanError: When orientations are missing or any array is malformed.
        """
        positions = np.asarray(getattr(trajectory, "positions", None), dtype=np.float64)
        orientations = getattr(trajectory, "orientations", None)
        if orientations is None:
            raise InvalidPlanError(
                "The trajectory has no orientations; a plan needs (N, 4) wxyz TCP orientations."
            )
        gripper = getattr(trajectory, "gripper", None)
        n = positions.shape[0] if positions.ndim >= 1 else 0
        if gripper is None:
            grip = np.full(n, float(gripper_default))
        else:
            grip = gripper_closed(np.asarray(gripper, dtype=np.float64)).astype(np.float64)
        return cls(positions, np.asarray(orientations), grip, getattr(trajectory, "time", None))

    def gripper_events(self) -> NDArray[np.intp]:
        """Indices ``i >= 1`` where the gripper command differs from point ``i - 1``."""
        return np.flatnonzero(np.diff(self.gripper) != 0) + 1

    def timed(self, timing: TimingConfig) -> TimedPlan:
        """The plan with a time stamp per knot (see the module docstring), cached per config."""
        key = repr(timing)
        cached = self._cache.get(key)
        if isinstance(cached, TimedPlan):
            return cached
        result = self._time_given() if self.time is not None else self._time_untimed(timing)
        self._cache[key] = result
        return result

    def _time_given(self) -> TimedPlan:
        assert self.time is not None
        return TimedPlan(
            time=self.time - self.time[0],
            positions=self.positions,
            orientations=self.orientations,
            gripper=self.gripper,
        )

    def _time_untimed(self, timing: TimingConfig) -> TimedPlan:
        """Knots of the piecewise path with min-jerk segments and gripper dwells.

        Each segment is emitted as dense knots (the min-jerk profile sampled every 10 ms), so
        that interpolation over time reproduces the profile at the control rate.
        """
        X, Q, G = self.positions, self.orientations, self.gripper
        n = len(self)
        bounds = [0, *self.gripper_events().tolist(), n]
        times: list[NDArray[np.float64]] = [np.zeros(1)]
        pos: list[NDArray[np.float64]] = [X[:1]]
        quat: list[NDArray[np.float64]] = [Q[:1]]
        grip: list[NDArray[np.float64]] = [G[:1]]
        t0 = 0.0
        for k in range(len(bounds) - 1):
            lo, hi = bounds[k], bounds[k + 1]
            # The segment runs with command G[lo] up to the event point X[hi] (included).
            seg_X, seg_Q = X[lo : min(hi + 1, n)], Q[lo : min(hi + 1, n)]
            if len(seg_X) >= 2:
                dx = np.linalg.norm(np.diff(seg_X, axis=0), axis=1)
                dth = quaternion_angle(seg_Q[:-1], seg_Q[1:])
                du = np.maximum(dx / timing.max_speed, dth / timing.max_rotation_rate)
                u = np.concatenate([[0.0], np.cumsum(du)])
                U, L = float(u[-1]), float(dx.sum())
                duration = max(
                    MIN_JERK_PEAK_RATE * U,
                    float(np.sqrt(MIN_JERK_PEAK_ACCEL * L / timing.max_acceleration)),
                    timing.min_segment_duration,
                )
                # Dense samples of the profile (every 10 ms), the first one already emitted.
                n_samples = max(2, int(np.ceil(duration / 0.01)) + 1)
                s = np.linspace(0.0, 1.0, n_samples)[1:]
                u_s = U * min_jerk(s) if U > 0 else np.zeros_like(s)
                p_s, q_s = _interpolate_path(u, seg_X, seg_Q, u_s)
                times.append(t0 + s * duration)
                pos.append(p_s)
                quat.append(q_s)
                grip.append(np.full(len(s), G[lo]))
                t0 += duration
            if hi < n:
                # Dwell at the event pose with the new command before moving on.
                times.append(np.array([t0, t0 + timing.gripper_dwell_s]))
                pos.append(np.repeat(X[hi : hi + 1], 2, axis=0))
                quat.append(np.repeat(Q[hi : hi + 1], 2, axis=0))
                grip.append(np.full(2, G[hi]))
                t0 += timing.gripper_dwell_s
        return TimedPlan(
            time=np.concatenate(times),
            positions=np.concatenate(pos),
            orientations=np.concatenate(quat),
            gripper=np.concatenate(grip),
        )


def _interpolate_path(
    u: NDArray[np.float64],
    X: NDArray[np.float64],
    Q: NDArray[np.float64],
    u_query: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Positions (M, 3) and orientations (M, 4) of the polyline (u, X, Q) at ``u_query`` (M,).

    ``u`` is non-decreasing; knots with equal ``u`` (repeated points) are handled by taking the
    later knot.
    """
    idx = np.clip(np.searchsorted(u, u_query, side="right") - 1, 0, len(u) - 2)
    span = u[idx + 1] - u[idx]
    frac = np.where(span > 0, (u_query - u[idx]) / np.where(span > 0, span, 1.0), 1.0)
    frac = np.clip(frac, 0.0, 1.0)
    P = X[idx] + frac[:, None] * (X[idx + 1] - X[idx])
    R = slerp(Q[idx], Q[idx + 1], frac)
    return P, R


@dataclass(frozen=True, eq=False)
class TimedPlan:
    """Knots of a timed plan: time (K,) from 0, positions (K, 3), wxyz orientations (K, 4),
    gripper (K,). Sampled with linear interpolation / slerp (zero-order hold for the gripper)."""

    time: NDArray[np.float64]
    positions: NDArray[np.float64]
    orientations: NDArray[np.float64]
    gripper: NDArray[np.float64]

    @property
    def duration(self) -> float:
        return float(self.time[-1])

    def sample(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Pose and gripper command at times ``t`` (M,): positions (M, 3), quats (M, 4), (M,).

        Times beyond the end hold the last knot; the gripper command at ``t`` is that of the
        last knot with ``time <= t``.
        """
        tq = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if len(self.time) == 1:
            m = len(tq)
            return (
                np.repeat(self.positions, m, axis=0),
                np.repeat(self.orientations, m, axis=0),
                np.repeat(self.gripper, m),
            )
        P, R = _interpolate_path(self.time, self.positions, self.orientations, tq)
        g_idx = np.clip(np.searchsorted(self.time, tq, side="right") - 1, 0, len(self.time) - 1)
        return P, R, self.gripper[g_idx]
