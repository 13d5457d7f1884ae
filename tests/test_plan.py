"""Plan validation and the timing of untimed paths (pure numpy, no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from envs.sim.plan import (
    MIN_JERK_PEAK_ACCEL,
    MIN_JERK_PEAK_RATE,
    InvalidPlanError,
    Plan,
    TimingConfig,
    min_jerk,
    quaternion_angle,
    slerp,
)
from fwmg.trajectory import Trajectory

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # TCP z pointing down


def _plan(positions, gripper=None, orientations=None, time=None) -> Plan:
    X = np.asarray(positions, dtype=float)
    Q = np.tile(DOWN, (len(X), 1)) if orientations is None else orientations
    G = np.zeros(len(X)) if gripper is None else np.asarray(gripper, dtype=float)
    return Plan(X, Q, G, time)


def test_validation_messages() -> None:
    with pytest.raises(InvalidPlanError, match=r"shape \(N, 3\)"):
        Plan(np.zeros((3, 2)), np.tile(DOWN, (3, 1)), np.zeros(3))
    with pytest.raises(InvalidPlanError, match="orientations must have shape"):
        Plan(np.zeros((3, 3)), np.tile(DOWN, (2, 1)), np.zeros(3))
    with pytest.raises(InvalidPlanError, match="NaN"):
        _plan([[0, 0, 0], [np.nan, 0, 0]])
    with pytest.raises(InvalidPlanError, match="unit wxyz"):
        _plan([[0, 0, 0], [1, 0, 0]], orientations=np.tile([0.0, 2.0, 0.0, 0.0], (2, 1)))
    with pytest.raises(InvalidPlanError, match="0 \\(open\\) or 1"):
        _plan([[0, 0, 0], [1, 0, 0]], gripper=[0, 0.5])
    with pytest.raises(InvalidPlanError, match="non-decreasing"):
        _plan([[0, 0, 0], [1, 0, 0]], time=[1.0, 0.5])
    with pytest.raises(InvalidPlanError, match="max_speed"):
        TimingConfig(max_speed=0.0)


def test_quaternions_are_made_sign_continuous() -> None:
    Q = np.array([DOWN, -DOWN, DOWN])
    plan = _plan([[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]], orientations=Q)
    assert np.allclose(plan.orientations, DOWN)


def test_min_jerk_constants() -> None:
    s = np.linspace(0.0, 1.0, 200001)
    u = min_jerk(s)
    du = np.gradient(u, s)
    ddu = np.gradient(du, s)
    assert u[0] == 0.0 and u[-1] == pytest.approx(1.0)
    assert du.max() == pytest.approx(MIN_JERK_PEAK_RATE, rel=1e-4)
    assert np.abs(ddu[100:-100]).max() == pytest.approx(MIN_JERK_PEAK_ACCEL, rel=1e-3)


def test_untimed_path_respects_speed_and_acceleration() -> None:
    timing = TimingConfig(max_speed=0.2, max_acceleration=1.0, gripper_dwell_s=0.5)
    line = np.linspace([0.3, 0.0, 0.5], [0.3, 0.4, 0.5], 41)
    timed = _plan(line).timed(timing)
    t = np.arange(0.0, timed.duration, 0.001)
    P, _, _ = timed.sample(t)
    v = np.linalg.norm(np.diff(P, axis=0), axis=1) / 0.001
    assert v.max() <= 0.2 * 1.01
    assert v.max() >= 0.2 * 0.95  # the speed limit is what sets the duration here
    # Acceleration at the resolution of the plan's knots (10 ms; linear in between).
    P10, _, _ = timed.sample(np.arange(0.0, timed.duration, 0.01))
    v10 = np.linalg.norm(np.diff(P10, axis=0), axis=1) / 0.01
    assert (np.abs(np.diff(v10)) / 0.01).max() <= 1.0 * 1.05
    assert np.allclose(P[0], line[0]) and np.allclose(timed.sample(timed.duration)[0][0], line[-1])


def test_rotation_rate_limit_times_a_pure_rotation() -> None:
    q0 = DOWN
    q1 = np.array([0.0, np.cos(0.5), np.sin(0.5), 0.0])  # 1 rad about z from q0
    timing = TimingConfig(max_rotation_rate=0.5)
    timed = _plan([[0.3, 0, 0.5], [0.3, 0, 0.5]], orientations=np.array([q0, q1])).timed(timing)
    angle = float(quaternion_angle(q0, q1))
    assert timed.duration == pytest.approx(MIN_JERK_PEAK_RATE * angle / 0.5, rel=1e-6)
    t = np.arange(0.0, timed.duration, 0.001)
    _, Q, _ = timed.sample(t)
    rate = quaternion_angle(Q[:-1], Q[1:]) / 0.001
    assert rate.max() <= 0.5 * 1.01


def test_gripper_events_dwell_at_the_event_pose() -> None:
    timing = TimingConfig(gripper_dwell_s=0.7)
    X = [[0.3, 0, 0.5], [0.4, 0, 0.5], [0.4, 0, 0.6], [0.5, 0, 0.6]]
    plan = _plan(X, gripper=[0, 1, 1, 0])
    assert plan.gripper_events().tolist() == [1, 3]
    timed = plan.timed(timing)
    t = np.arange(0.0, timed.duration + 0.01, 0.01)
    P, _, G = timed.sample(t)
    close = int(np.flatnonzero(G == 1)[0])
    # The hand arrives at the grasp point with the gripper open, closes there and stays.
    assert np.allclose(P[close], X[1], atol=1e-9)
    dwell = (t >= t[close]) & (t <= t[close] + 0.7 - 1e-9)
    assert np.allclose(P[dwell], X[1], atol=1e-9)
    # The final release happens at the last point, followed by a dwell there.
    opened = int(np.flatnonzero((G == 0) & (t > t[close]))[0])
    assert np.allclose(P[opened], X[3], atol=1e-9)
    assert timed.duration - t[opened] == pytest.approx(0.7, abs=0.011)


def test_timed_plan_is_used_as_given() -> None:
    plan = _plan([[0, 0, 0], [1, 0, 0], [1, 1, 0]], gripper=[0, 1, 1], time=[2.0, 3.0, 5.0])
    timed = plan.timed(TimingConfig())
    assert timed.duration == pytest.approx(3.0)
    P, _, G = timed.sample([0.5, 1.0, 2.0])
    assert np.allclose(P, [[0.5, 0, 0], [1, 0, 0], [1, 0.5, 0]])
    assert G.tolist() == [0.0, 1.0, 1.0]


def test_from_trajectory() -> None:
    X = np.linspace([0.3, 0.0, 0.5], [0.4, 0.1, 0.4], 5)
    traj = Trajectory(X, orientations=np.tile(DOWN, (5, 1)), gripper=[0.0, 0.2, 0.7, 1.0, 1.0])
    plan = Plan.from_trajectory(traj)
    assert plan.gripper.tolist() == [0.0, 0.0, 1.0, 1.0, 1.0]
    assert plan.time is None
    with pytest.raises(InvalidPlanError, match="no orientations"):
        Plan.from_trajectory(Trajectory(X))


def test_slerp_endpoints_and_midpoint() -> None:
    q0 = np.tile(DOWN, (3, 1))
    q1 = np.tile([0.0, np.cos(0.5), np.sin(0.5), 0.0], (3, 1))
    out = slerp(q0, q1, np.array([0.0, 0.5, 1.0]))
    assert np.allclose(out[0], q0[0]) and np.allclose(out[2], q1[0])
    assert quaternion_angle(out[1], q0[1]) == pytest.approx(0.5, abs=1e-9)
