"""The reachability IK's QP (``envs.sim.reach.ReachIK.velocity``) is ``mink.solve_ik``'s, bit
for bit, and so are whole solves."""

from __future__ import annotations

import mink
import numpy as np
import pytest

from envs.sim import scene
from envs.sim.reach import ReachIK, seed_grid
from fwmg import Frame


def _random_goal(rng: np.random.Generator) -> Frame:
    quat = rng.normal(size=4)
    position = [rng.uniform(0.2, 0.7), rng.uniform(-0.4, 0.4), rng.uniform(0.0, 0.6)]
    return Frame.from_pose(position, quat / np.linalg.norm(quat))


def test_velocity_is_mink_solve_ik_bit_for_bit() -> None:
    ik = ReachIK()
    rng = np.random.default_rng(3)
    low, high = ik.joint_range[:, 0], ik.joint_range[:, 1]
    on_limit = 0
    for _ in range(300):
        q = np.concatenate([rng.uniform(low, high), ik.finger_q])
        if rng.uniform() < 0.3:  # on a joint limit: the box is active
            j = int(rng.integers(7))
            q[j] = high[j] if rng.uniform() < 0.5 else low[j]
            on_limit += 1
        ik.configuration.update(q)
        ik.posture_task.set_target(np.concatenate([rng.uniform(low, high), ik.finger_q]))
        goal = _random_goal(rng)
        ik.frame_task.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3(goal.quat_wxyz), goal.b)
        )
        np.testing.assert_array_equal(ik.velocity(), ik.mink_velocity())
    assert on_limit > 50


def test_solves_are_those_of_mink_solve_ik(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(8)
    goals = [_random_goal(rng) for _ in range(16)]
    ours = [ReachIK().solve_from_seeds(g, seed_grid(g)) for g in goals]
    monkeypatch.setattr(ReachIK, "velocity", ReachIK.mink_velocity)
    theirs = [ReachIK().solve_from_seeds(g, seed_grid(g)) for g in goals]
    assert sum(r.converged for r in ours) >= 3  # both outcomes are compared
    assert sum(not r.converged for r in ours) >= 1
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
        assert (a.converged, a.iterations) == (b.converged, b.iterations)
        assert (a.position_error, a.orientation_error) == (b.position_error, b.orientation_error)


def test_home_posture_solve_matches(monkeypatch: pytest.MonkeyPatch) -> None:
    goal = Frame(np.diag([1.0, -1.0, -1.0]), [0.5, 0.1, 0.25])
    ours = ReachIK().solve(goal, scene.HOME_Q, posture=scene.HOME_Q)
    monkeypatch.setattr(ReachIK, "velocity", ReachIK.mink_velocity)
    theirs = ReachIK().solve(goal, scene.HOME_Q, posture=scene.HOME_Q)
    assert ours.converged
    np.testing.assert_array_equal(ours.q, theirs.q)


def test_without_minks_compiled_kernels_its_own_path_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    from envs.sim import reach

    goal = Frame(np.diag([1.0, -1.0, -1.0]), [0.45, -0.1, 0.3])
    ours = ReachIK().solve(goal, scene.HOME_Q)
    monkeypatch.setattr(reach, "LIE", None)
    theirs = ReachIK().solve(goal, scene.HOME_Q)
    assert ours.converged
    np.testing.assert_array_equal(ours.q, theirs.q)
