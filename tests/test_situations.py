"""Situations: value type, registry, sampling determinism, checks, the stored sets."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import envs
from envs.sampling import TRAIN_PAIR_DISTANCE, frame2_in_frame1, sample_training_pair
from envs.sim import scene
from envs.situation_files import set_seed
from envs.stored_sets import SAMPLED_SETS, SITUATION_SETS
from experiments.paper import PAPER_TASKS

TASKS = envs.task_names()


def test_registry_is_explicit_and_unknown_names_list_the_valid_ones():
    assert {"roller_on_holder", "flower_in_vase"} <= set(TASKS)
    # The tasks beyond the paper after the paper's two (the order decides no seed).
    assert TASKS[2:] == ["flower_past_obstacle", "cup_pour"]
    assert list(envs.TASKS) == TASKS
    for name in TASKS:
        assert envs.get_task(name).name == name
    with pytest.raises(
        envs.UnknownTaskError, match=r"cup_pour, flower_in_vase, .*roller_on_holder"
    ):
        envs.get_task("vase_in_flower")


@pytest.mark.parametrize("task", TASKS)
def test_config_is_frozen_and_complete(task):
    config = envs.get_task(task).config
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.physics_dt = 0.01
    assert config.physics_dt in (0.001, 0.002)
    assert config.control_dt >= config.physics_dt and config.horizon_s > 0
    assert 0 < config.object_width < scene.GRIPPER_OPEN
    assert 0 < config.left_gripper_width < scene.GRIPPER_OPEN
    r = config.ranges
    if task in PAPER_TASKS:  # the real set-up's range; a pour needs a nearly level bowl
        assert np.isclose(r.target_tilt.low, np.radians(30)) and np.isclose(
            r.target_tilt.high, np.radians(45)
        )
    assert 0.0 <= r.target_tilt.low <= r.target_tilt.high < np.pi / 2
    assert r.target_y.low == -0.70 and r.target_y.high == -0.55


def _situation(task, **changes):
    base = envs.situation_set(task, "train")[0]
    return dataclasses.replace(base, **changes)


def test_situation_round_trips_through_json():
    s = envs.situation_set("roller_on_holder", "validation")[1]
    again = envs.Situation.from_dict(json.loads(json.dumps(s.to_dict())))
    assert again == s


def test_situation_rejects_malformed_values():
    d = envs.situation_set("flower_in_vase", "train")[0].to_dict()
    with pytest.raises(envs.SituationError, match="missing \\['left_q'\\]"):
        envs.Situation.from_dict({k: v for k, v in d.items() if k != "left_q"})
    with pytest.raises(envs.SituationError, match="left_q must be 7"):
        envs.Situation.from_dict({**d, "left_q": [0.0] * 6})
    with pytest.raises(envs.SituationError, match="target_tilt"):
        envs.Situation.from_dict({**d, "target_tilt": float("nan")})


@pytest.mark.parametrize("task", TASKS)
def test_sampling_is_deterministic_and_seed_dependent(task):
    a = envs.sample_situations(task, 2, np.random.default_rng(7))
    b = envs.sample_situations(task, 2, np.random.default_rng(7))
    c = envs.sample_situations(task, 2, np.random.default_rng(8))
    assert a == b
    assert a != c
    for s in a + c:
        assert s.task == task
        envs.check_situation(s)


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_stored_sets_have_their_sizes_and_pass_their_own_checks(task):
    for name, (size, _) in SITUATION_SETS.items():
        situations = envs.situation_set(task, name)
        assert len(situations) == size
        assert all(s.task == task for s in situations)
        assert len(set(situations)) == size
    for name in SITUATION_SETS:
        for s in envs.situation_set(task, name):
            envs.check_situation(s)


@pytest.mark.parametrize("task", TASKS)
def test_stored_train_set_is_what_its_seed_generates(task):
    regenerated = sample_training_pair(task, np.random.default_rng(set_seed(task, "train")))
    stored = envs.situation_set(task, "train")
    for s, t in zip(regenerated, stored, strict=True):
        np.testing.assert_allclose(s.source_xy_yaw, t.source_xy_yaw, atol=1e-12)
        np.testing.assert_allclose(s.target_position, t.target_position, atol=1e-12)
        np.testing.assert_allclose(s.left_q, t.left_q, atol=1e-9)


SAMPLED_HEAD = 6
"""Situations of a stored sampled set compared with a fresh sample (its head: the sampler keeps
its draws in order, so the first k of 200 are what sampling k gives)."""


@pytest.mark.parametrize("task", TASKS)
def test_stored_sampled_sets_hold_what_their_seed_samples(task):
    for name, (count, seed) in SAMPLED_SETS.items():
        stored = envs.stored_sample(task, count, seed)
        assert stored is not None, name
        assert len(stored) == count == len(set(stored))
        assert all(s.task == task for s in stored)
        fresh = envs.sample_situations(task, SAMPLED_HEAD, envs.sampled_rng(task, seed))
        for s, t in zip(fresh, stored[:SAMPLED_HEAD], strict=True):
            np.testing.assert_allclose(s.source_xy_yaw, t.source_xy_yaw, atol=1e-12)
            np.testing.assert_allclose(s.target_position, t.target_position, atol=1e-12)
            np.testing.assert_allclose(s.left_q, t.left_q, atol=1e-9)
            assert (s.obstacle is None) == (t.obstacle is None)
            if s.obstacle is not None:
                np.testing.assert_allclose(s.obstacle, t.obstacle, atol=1e-12)


@pytest.mark.parametrize("task", TASKS)
def test_training_pair_differs_like_two_demos_by_one_person(task):
    """The paper's real pair: frame 2 seen from frame 1 differs by 0.18 m."""
    pair = envs.situation_set(task, "train")
    gap = np.linalg.norm(frame2_in_frame1(task, pair[0]) - frame2_in_frame1(task, pair[1]))
    assert TRAIN_PAIR_DISTANCE[0] <= gap <= TRAIN_PAIR_DISTANCE[1]


def test_training_pair_without_a_partner_in_range_raises():
    with pytest.raises(envs.SituationError, match="no second training situation"):
        sample_training_pair(
            "flower_in_vase", np.random.default_rng(0), distance=(5.0, 6.0), max_draws=2
        )


@pytest.mark.parametrize("task", TASKS)
def test_situation_outside_the_ranges_raises(task):
    s = _situation(task, target_position=(0.2, -0.6, 2.0))
    with pytest.raises(envs.SituationError, match="target_z = 2 not in"):
        envs.check_situation(s)
    s = _situation(task, source_xy_yaw=(1.5, 0.0, 0.0))
    with pytest.raises(envs.SituationError, match="source_x"):
        envs.check_situation(s)


@pytest.mark.parametrize("task", TASKS)
def test_situation_whose_left_q_does_not_hold_the_target_raises(task):
    s = _situation(task, left_q=tuple(scene.HOME_Q))
    with pytest.raises(envs.SituationError, match="left_q does not hold the target"):
        envs.check_situation(s)


def test_unreachable_target_raises():
    # In range for the real data but too far for the left arm with the holder in its hand.
    with pytest.raises(envs.SituationError, match="left arm cannot hold"):
        envs.solve_left_q("roller_on_holder", (1.2, -0.6, 0.3), 0.6, 0.0)


def test_make_situation_solves_left_q_and_checks():
    s = envs.make_situation("flower_in_vase", (0.5, 0.0, 0.1), (0.2, -0.6, 0.25), 0.6, 0.0)
    env = envs.make("flower_in_vase", s)
    np.testing.assert_allclose(env.frames[1].b, [0.2, -0.6, 0.25], atol=1e-3)


def test_unknown_situation_set_lists_the_stored_ones():
    with pytest.raises(envs.UnknownSituationSetError, match="train, validation, random20"):
        envs.situation_set("flower_in_vase", "test")


@pytest.mark.parametrize("task", TASKS)
def test_make_rejects_a_bad_situation_early(task):
    with pytest.raises(envs.SituationError, match="target_z = 2 not in"):
        envs.make(task, _situation(task, target_position=(0.2, -0.6, 2.0)))
    with pytest.raises(envs.SituationError, match="left_q does not hold the target"):
        envs.make(task, _situation(task, left_q=tuple(scene.HOME_Q)))
