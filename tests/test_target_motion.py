"""The moving-target scenario: motions drawn with their situations, stored, checked, executed."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

import envs
from envs.errors import SituationError
from envs.moving_sets import moving_situation_set
from envs.sim.trial import TrialConfig, run_trial
from envs.target_motion import (
    DELAY_S,
    DURATION_S,
    MAX_SHIFT_M,
    MAX_TURN_RAD,
    TargetMotion,
    check_motion,
    pose_change,
    sample_motion,
    second_situation,
)
from envs.validation import situation_frames

TASKS = envs.task_names()


def test_static_situation_dicts_are_unchanged_and_motions_round_trip() -> None:
    static = envs.situation_set("flower_in_vase", "random20")[0]
    assert "motion" not in static.to_dict()  # stored rows and trial identities stay valid
    moving = moving_situation_set("flower_in_vase", "random20")[0]
    assert envs.Situation.from_dict(moving.to_dict()) == moving
    assert replace(moving, motion=None) == static


@pytest.mark.parametrize("task", TASKS)
def test_stored_moving_sets_pair_with_the_static_ones_and_respect_the_bounds(task: str) -> None:
    static = envs.situation_set(task, "random20")
    moving = moving_situation_set(task, "random20")
    assert len(moving) == len(static) == 20
    for s, m in zip(static, moving):
        assert replace(m, motion=None) == s  # the same first pose: the scenarios pair up
        assert m.motion is not None
        shift, turn = pose_change(m)
        assert 0.0 < shift <= MAX_SHIFT_M + 1e-9 and turn <= MAX_TURN_RAD + 1e-9
        assert DELAY_S[0] <= m.motion.delay_s <= DELAY_S[1]
        assert DURATION_S[0] <= m.motion.duration_s <= DURATION_S[1]


def test_stored_moving_situations_pass_the_motion_checks() -> None:
    refused = []
    for task in TASKS:
        for i, m in enumerate(moving_situation_set(task, "random20")[:3]):
            try:
                check_motion(m)
            except SituationError as exc:
                refused.append(f"{task}[{i}]: {exc}")
    assert refused == []


def test_sampling_is_deterministic_under_a_seed() -> None:
    s = envs.situation_set("roller_on_holder", "random20")[5]
    a = sample_motion(s, np.random.default_rng([1, 2]))
    b = sample_motion(s, np.random.default_rng([1, 2]))
    c = sample_motion(s, np.random.default_rng([1, 3]))
    assert a == b and a != c


def test_a_motion_out_of_bounds_is_refused_with_what_is_wrong() -> None:
    m = moving_situation_set("flower_in_vase", "random20")[0]
    assert m.motion is not None
    far = replace(
        m,
        motion=replace(
            m.motion,
            target_position=tuple(np.asarray(m.target_position) + np.array([0.0, 0.0, 0.3])),
            duration_s=5.0,
        ),
    )
    with pytest.raises(SituationError, match=r"shift 0\.300 m > 0\.15 m.*duration 5\.00 s"):
        check_motion(far)
    with pytest.raises(SituationError, match="delay_s >= 0"):
        replace(m.motion, delay_s=-1.0)
    with pytest.raises(SituationError, match="Target motion dict needs exactly the keys"):
        TargetMotion.from_dict({"delay_s": 1.0})


def test_the_left_command_is_a_minimum_jerk_path_with_its_rate() -> None:
    m = moving_situation_set("flower_in_vase", "random20")[1].motion
    assert m is not None
    q0 = np.zeros(7)
    q_end = np.asarray(m.left_q)
    before, rate0 = m.left_command(q0, m.delay_s - 0.1)
    after, rate1 = m.left_command(q0, m.delay_s + m.duration_s + 0.1)
    assert np.array_equal(before, q0) and np.array_equal(after, q_end)
    assert not rate0.any() and not rate1.any()
    # The rate is the derivative of the position (central differences).
    t, h = m.delay_s + 0.37 * m.duration_s, 1e-6
    fd = (m.left_command(q0, t + h)[0] - m.left_command(q0, t - h)[0]) / (2 * h)
    np.testing.assert_allclose(m.left_command(q0, t)[1], fd, rtol=1e-6, atol=1e-9)
    mid, _ = m.left_command(q0, m.delay_s + 0.5 * m.duration_s)
    np.testing.assert_allclose(mid, 0.5 * q_end, atol=1e-12)


@pytest.mark.slow
def test_after_the_grasp_the_left_arm_carries_the_target_to_the_second_pose() -> None:
    """The expert's (open-loop) plan in a moving situation: the container starts moving after
    the grasp, not before, and ends at the second pose; the scene steps without warnings."""
    from envs.expert.run import run_expert

    task = "flower_in_vase"
    moving = moving_situation_set(task, "random20")[0]
    plan = run_expert(task, replace(moving, motion=None), np.random.default_rng(0)).plan.plan
    _, first = situation_frames(envs.get_task(task), replace(moving, motion=None))
    _, second = situation_frames(envs.get_task(task), second_situation(moving))
    env = envs.make(task, moving)
    site = env.ids.target_site
    seen: list[tuple[float, np.ndarray]] = []

    def observer(model: object, data: object, t: float) -> None:
        seen.append((t, env.data.site_xpos[site].copy()))

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        outcome = run_trial(
            task, moving, plan, TrialConfig(stop_on_failure=False), observer=observer, env=env
        )
    grasp = outcome.events["grasp_time"]
    assert grasp is not None and moving.motion is not None
    start = grasp + moving.motion.delay_s
    still = [p for t, p in seen if t < start - 0.05]
    assert max(np.linalg.norm(p - first.b) for p in still) < 0.01
    end = [p for t, p in seen if t > start + moving.motion.duration_s + 1.0]
    assert end and np.linalg.norm(end[-1] - second.b) < 0.01
    assert not math.isnan(float(env.data.time)) and env.data.warning.number.sum() == 0
