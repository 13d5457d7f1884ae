"""The scripted expert: the plan's geometry from the frames, its variability, and (slow) its
success in simulation."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pytest

import envs
from envs.expert.planner import ExpertConfig, align_rotation, plan_expert
from envs.sim.plan import quaternion_angle
from fwmg import Frame

if TYPE_CHECKING:
    from conftest import ExpertRun

TOP_DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z pointing down


def _frames(tilt: float = 0.6) -> tuple[Frame, Frame]:
    source = Frame.from_pose([0.5, 0.15, 0.02], [np.cos(0.2), 0.0, 0.0, np.sin(0.2)])
    target = Frame.from_pose([0.25, -0.6, 0.25], [np.cos(tilt / 2), np.sin(tilt / 2), 0.0, 0.0])
    return source, target


def _plan(seed: int, config: ExpertConfig | None = None):
    source, target = _frames()
    start = (np.array([0.3, 0.0, 0.5]), TOP_DOWN)
    grasp = (source.b + np.array([0.0, 0.0, 0.2]), TOP_DOWN)
    return plan_expert(
        start, grasp, source, target, 0.1, config or ExpertConfig(), np.random.default_rng(seed)
    )


def test_align_rotation() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        R = align_rotation(a, b)
        np.testing.assert_allclose(R @ (a / np.linalg.norm(a)), b / np.linalg.norm(b), atol=1e-12)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        # The smallest such rotation: its axis is perpendicular to both directions.
        axis = np.cross(a, b)
        np.testing.assert_allclose(R @ axis, axis, atol=1e-12)
    np.testing.assert_allclose(align_rotation(np.ones(3), np.ones(3)), np.eye(3))
    z = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(align_rotation(z, -z) @ z, -z, atol=1e-12)


@pytest.mark.parametrize("task", envs.task_names())
def test_preferred_grasp_side_tilts_the_object_about_the_approach_axis(task: str) -> None:
    """The expert's preferred side is ``env.grasp_pose()``'s: its approach axis (tool z) is
    within half a grasp step of the tilt axis ``z_s x z_t``, on the side away from the base."""
    for situation in envs.sample_situations(task, 10, np.random.default_rng(0)):
        env = envs.make(task, situation)
        source, target = env.frames[:2]
        position, quat = env.grasp_pose()
        tool_z = Frame.from_pose(position, quat).A[:, 2]
        tilt_axis = np.cross(source.A[:, 2], target.A[:, 2])
        cos = abs(tool_z @ tilt_axis) / np.linalg.norm(tilt_axis)
        assert cos >= np.cos(envs.get_task(task).grasp_yaw_step / 2) - 1e-9
        assert tool_z @ np.array([*position[:2], 0.0]) > 0  # approaching from outside


def test_plan_follows_the_container_axes() -> None:
    source, target = _frames()
    ep = _plan(0)
    v = ep.via_points
    z_s, z_t = source.A[:, 2], target.A[:, 2]
    # Lift along the source axis, place along the target axis.
    lift = v["lift"] - v["grasp"]
    np.testing.assert_allclose(np.cross(lift, z_s), 0.0, atol=1e-12)
    assert lift @ z_s > 0.1
    approach = v["preplace"] - v["place"]
    np.testing.assert_allclose(np.cross(approach, z_t), 0.0, atol=1e-12)
    assert approach @ z_t > 0.05
    # The grasp, carried rigidly from frame 1 to frame 2, is where the object is placed.
    grasp_in_source = source.to_local(np.array([0.5, 0.15, 0.22]))
    place_in_target = target.to_local(v["place"])
    np.testing.assert_allclose(
        np.linalg.norm(place_in_target[:2]), np.linalg.norm(grasp_in_source[:2]), atol=1e-9
    )
    assert place_in_target[2] == pytest.approx(grasp_in_source[2] + ExpertConfig().place_height)
    # The placement orientation aligns the tool with the target exactly as it was with the source.
    R_grasp = Frame.from_pose(np.zeros(3), ep.grasp_quat).A
    R_place = Frame.from_pose(np.zeros(3), ep.place_quat).A
    np.testing.assert_allclose(R_place @ R_grasp.T @ z_s, z_t, atol=1e-9)


def test_plan_gripper_events_and_poses() -> None:
    ep = _plan(1)
    plan = ep.plan
    assert plan.time is not None
    events = plan.gripper_events()
    assert len(events) == 2
    assert plan.gripper[0] == 0 and plan.gripper[events[0]] == 1 and plan.gripper[-1] == 0
    np.testing.assert_allclose(plan.time[events], ep.events)
    # The gripper closes at the grasp and opens at the placement, holding still.
    np.testing.assert_allclose(plan.positions[events[0]], ep.via_points["grasp"], atol=1e-12)
    np.testing.assert_allclose(plan.positions[events[1]], ep.via_points["place"], atol=1e-12)
    assert float(quaternion_angle(plan.orientations[events[1]], ep.place_quat)) < 1e-6
    assert float(quaternion_angle(plan.orientations[events[0]], ep.grasp_quat)) < 1e-6


def test_plan_is_smooth_and_within_limits() -> None:
    config = ExpertConfig()
    ep = _plan(2, config)
    t, X = ep.plan.time, ep.plan.positions
    dt = np.diff(t)
    moving = dt > 0
    speed = np.linalg.norm(np.diff(X, axis=0), axis=1)[moving] / dt[moving]
    assert speed.max() <= config.speed * config.noise.speed_scale[1] * 1.05
    assert np.all(dt >= 0)
    # No jumps: consecutive knots within one control tick of motion.
    assert np.linalg.norm(np.diff(X, axis=0), axis=1).max() < 0.01


def test_same_seed_same_plan_different_seeds_differ() -> None:
    a, b, c = _plan(7), _plan(7), _plan(8)
    np.testing.assert_array_equal(a.plan.positions, b.plan.positions)
    np.testing.assert_array_equal(a.plan.time, b.plan.time)
    assert len(a.plan) != len(c.plan) or not np.allclose(a.plan.positions, c.plan.positions)
    assert np.linalg.norm(a.via_points["pregrasp"] - c.via_points["pregrasp"]) > 1e-4
    assert a.duration != c.duration


# -- in simulation -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def flower_runs():
    """Two runs with the same seed and one with another, in the first training situation."""
    import envs
    from envs.expert.run import run_expert

    situation = envs.situation_set("flower_in_vase", "train")[0]
    return [
        run_expert("flower_in_vase", situation, np.random.default_rng(seed)) for seed in (3, 3, 4)
    ]


@pytest.mark.slow
def test_same_seed_gives_identical_demos(flower_runs) -> None:
    a, b, _ = flower_runs
    assert a.record is not None and b.record is not None
    assert a.record.arrays_equal(b.record)
    assert a.outcome.same_result(b.outcome)


@pytest.mark.slow
def test_demos_differ_and_are_what_the_robot_did(flower_runs) -> None:
    from fwmg import split_at_gripper_events

    a, _, c = flower_runs
    assert a.record is not None and c.record is not None
    assert len(a.record) != len(c.record) or not np.allclose(
        a.record.tcp_positions, c.record.tcp_positions, atol=1e-3
    )
    for run in (a, c):
        rec, log = run.record, run.outcome.log
        assert run.outcome.success and run.outcome.contact is None
        # The demo is the trial log up to the end of the plan (the release), not the retreat.
        n = len(rec)
        np.testing.assert_array_equal(rec.tcp_positions, log.tcp_pos[:n])
        np.testing.assert_array_equal(rec.joint_positions, log.q[:n])
        np.testing.assert_array_equal(rec.object_poses, log.object_pose[:n])
        assert rec.time[-1] <= run.plan.duration + 1e-9 < rec.time[-1] + 0.02
        assert rec.gripper_command[0] == 0 and rec.gripper_command[-1] == 0
        assert rec.gripper_command.max() == 1
        np.testing.assert_allclose(rec.start_frame.b, rec.tcp_positions[0])
        assert rec.metadata["source"] == "scripted" and rec.metadata["task"] == "flower_in_vase"
        reach, transport = split_at_gripper_events(
            rec.to_demonstration(), segment_frames=((0, 1), (1, 2))
        )[:2]
        assert reach.frames[1].allclose(rec.source_frame)
        assert transport.frames[0].allclose(rec.source_frame)
        assert transport.frames[1].allclose(rec.target_frame)
        # The transport ends at the target: the TCP at release is the planned placement.
        np.testing.assert_allclose(transport.positions[-1], run.plan.via_points["place"], atol=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("task", envs.task_names())
def test_expert_succeeds_in_95_percent_of_random_situations(
    task: str, expert_run: ExpertRun
) -> None:
    import envs

    failures = []
    for i in range(len(envs.situation_set(task, "random20"))):
        run = expert_run(task, "random20", i, [0, i])
        if not run.outcome.success:
            failures.append((i, run.outcome.reason, run.outcome.detail))
        else:
            assert run.outcome.contact is None  # collision-free
    assert len(failures) <= 1, failures
