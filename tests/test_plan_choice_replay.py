"""``replay_choice``: a trial's plan chosen again from its row, without the checks (videos)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from test_plan_rules import _oriented_demo, fitted
from test_segmentation import pick_place_demo

from experiments.motion import FittedMotion
from experiments.plan_choice import _same_plan, choose_plan, plan_candidates, replay_choice
from experiments.plan_options import PlanOptions
from experiments.runner import FitSpec
from experiments.segments import EXECUTION_SEGMENT_FRAMES
from fwmg import Demonstration, FrameWeightedGenerator, Segmented, Trajectory

SHARED = PlanOptions()


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    rng = np.random.default_rng(21)
    return [_oriented_demo(rng, 0.0), _oriented_demo(rng, math.pi / 2)]


def _row(fields: dict[str, object]) -> dict[str, object]:
    """The fields as a stored row has them (through JSON)."""
    return dict(json.loads(json.dumps(fields)))


@pytest.mark.parametrize("passing", [None, 5, 0])
def test_the_replayed_choice_is_the_checked_one(
    demos: list[Demonstration], passing: int | None
) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(33)).frames
    candidates = plan_candidates(motion, frames, "shared")
    scores = [0.2, 0.5, 0.9, 0.1, 0.9, 0.0, 0.3, 0.4] * 2
    if passing is not None:
        scores[passing] = 1.0
    plans = {
        generate_positions(motion, frames, c): s for c, s in zip(candidates, scores, strict=True)
    }

    def check():  # type: ignore[no-untyped-def]
        return lambda traj: plans[traj.positions.tobytes()]

    chosen = choose_plan(motion, frames, np.random.default_rng(4), SHARED, check)
    row = _row(chosen.row_fields())
    replayed = replay_choice(motion, frames, np.random.default_rng(4), SHARED, row)
    assert replayed is not None
    assert replayed.candidate == chosen.candidate
    assert replayed.checked == chosen.checked and replayed.feasible == chosen.feasible
    assert _same_plan(replayed.trajectory, chosen.trajectory)
    assert replayed.row_fields() == chosen.row_fields()


def generate_positions(motion, frames, candidate) -> bytes:  # type: ignore[no-untyped-def]
    from experiments.plan_choice import generate_motion

    traj: Trajectory = generate_motion(
        motion, frames, np.random.default_rng(4), candidate=candidate
    )
    return traj.positions.tobytes()


def test_a_row_that_names_no_candidate_is_not_replayed(demos: list[Demonstration]) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(33)).frames
    rng = np.random.default_rng(4)
    chosen = choose_plan(motion, frames, rng, SHARED, lambda: lambda traj: 0.5)
    row = _row(chosen.row_fields())
    assert replay_choice(motion, frames, rng, SHARED, {**row, "orientation_reference": 7}) is None
    assert replay_choice(motion, frames, rng, SHARED, {**row, "plans_checked": 99}) is None
    assert replay_choice(motion, frames, rng, SHARED, {**row, "plan_feasible": True}) is None
    assert replay_choice(motion, frames, rng, SHARED, {}) is None
    nearest = PlanOptions(reference="nearest")
    assert replay_choice(motion, frames, rng, nearest, row) is None


class _NoisySegmented(Segmented):
    """A segmented model whose motion draws from the rng it is given (as DMP's or a sampling
    method's would), so that a replay is right only if it draws in the choice's order."""

    def generate(self, frames, rng=None, **kwargs):  # type: ignore[no-untyped-def]
        traj = super().generate(frames, rng=rng, **kwargs)
        assert rng is not None
        noise = rng.normal(0.0, 1e-3, traj.positions.shape)
        return dataclasses.replace(traj, positions=traj.positions + noise)


@pytest.mark.parametrize("passing", [None, 5])
def test_the_replay_draws_from_the_rng_in_the_choices_order(
    demos: list[Demonstration], passing: int | None
) -> None:
    spec = FitSpec(task="flower_in_vase", method="fwmg", demos=(), seed=0)
    model = _NoisySegmented(FrameWeightedGenerator, segment_frames=EXECUTION_SEGMENT_FRAMES)
    motion = FittedMotion(spec=spec, model=model.fit(demos), demos=demos)
    frames = pick_place_demo(np.random.default_rng(33)).frames
    scores = [0.2, 0.5, 0.9, 0.1, 0.9, 0.0, 0.3, 0.4] * 2
    if passing is not None:
        scores[passing] = 1.0
    calls = iter(range(len(scores)))

    def check():  # type: ignore[no-untyped-def]
        return lambda traj: scores[next(calls)]

    chosen = choose_plan(motion, frames, np.random.default_rng(4), SHARED, check)
    row = _row(chosen.row_fields())
    replayed = replay_choice(motion, frames, np.random.default_rng(4), SHARED, row)
    assert replayed is not None and replayed.candidate == chosen.candidate
    np.testing.assert_array_equal(replayed.trajectory.positions, chosen.trajectory.positions)
    assert replayed.row_fields() == chosen.row_fields()
    other = replay_choice(motion, frames, np.random.default_rng(5), SHARED, row)
    assert other is not None  # another rng: the same candidate, other draws
    assert not np.array_equal(other.trajectory.positions, chosen.trajectory.positions)
