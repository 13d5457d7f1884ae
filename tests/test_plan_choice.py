"""How a fitted method's output becomes the executed plan: the rules, their names, and the
feasible-reference choice (with a stand-in check here; the robot's IK check in test_cli)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from test_segmentation import pick_place_demo

from experiments.motion import FittedMotion
from experiments.plan_choice import (
    PlanCandidate,
    PlanCheck,
    choose_plan,
    generate_motion,
    plan_candidates,
)
from experiments.plan_options import (
    ORIENTATION_RULES,
    PLAN_RULES,
    REFERENCE_RULES,
    PlanOptions,
)
from experiments.runner import FitSpec
from fwmg import Demonstration, FrameWeightedGenerator, Segmented, Trajectory
from fwmg.baselines.tpgmm import TPGMM


def test_variant_names_the_non_default_rules_and_round_trips() -> None:
    assert PlanOptions().variant == ""
    assert PlanOptions(orientation="slerp").variant == "slerp"
    assert PlanOptions(reference="nearest").variant == "nearest"
    assert PlanOptions("method", "nearest").variant == "method+nearest"
    assert PlanOptions(rules="paper").variant == "paper"
    assert PlanOptions("slerp", rules="paper").variant == "slerp+paper"
    for o, r, rules in itertools.product(ORIENTATION_RULES, REFERENCE_RULES, PLAN_RULES):
        options = PlanOptions(o, r, rules=rules)
        assert PlanOptions.from_variant(options.variant) == options


def test_unknown_rules_list_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="unknown reference rule 'best'; valid rules: feasible"):
        PlanOptions(reference="best")
    with pytest.raises(ValueError, match=r"unknown orientation rule 'euler'.*paced-slerp"):
        PlanOptions(orientation="euler")
    with pytest.raises(ValueError, match=r"'fast' in variant 'slerp\+fast'.*nearest"):
        PlanOptions.from_variant("slerp+fast")


PAPER = PlanOptions(rules="paper")
"""The paper rules: the candidates of :func:`plan_candidates`'s default (the shared rules' own
candidates are tested in test_plan_rules)."""


def with_orientations(demo: Demonstration, rng: np.random.Generator) -> Demonstration:
    """``demo`` with a hand that turns steadily by a random rotation (wxyz)."""
    from scipy.spatial.transform import Rotation, Slerp

    ends = Rotation.from_rotvec(rng.normal(0, 0.5, (2, 3)))
    R = Slerp([0, 1], ends)(np.linspace(0, 1, len(demo)))
    quat = np.roll(R.as_quat(), 1, axis=1)
    return dataclasses.replace(demo, orientations=quat)


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    rng = np.random.default_rng(5)
    return [with_orientations(pick_place_demo(rng), rng) for _ in range(2)]


def fitted(demos: list[Demonstration], method=FrameWeightedGenerator) -> FittedMotion:  # type: ignore[no-untyped-def]
    spec = FitSpec(task="flower_in_vase", method="fwmg", demos=(), seed=0)
    return FittedMotion(spec=spec, model=Segmented(method).fit(demos), demos=demos)


class CountingCheck:
    """A stand-in for the robot's IK check: accepts the plans of ``accept`` only."""

    def __init__(self, motion: FittedMotion, frames, accept: set[PlanCandidate]) -> None:  # type: ignore[no-untyped-def]
        rng = np.random.default_rng(0)
        self.plans = {
            c: _key(generate_motion(motion, frames, rng, candidate=c))
            for c in plan_candidates(motion, frames)
        }
        self.accept = {self.plans[r] for r in accept}
        self.made = 0
        self.calls = 0

    def __call__(self) -> PlanCheck:
        self.made += 1

        def feasible(traj: Trajectory) -> bool:
            self.calls += 1
            return _key(traj) in self.accept

        return feasible


def _key(traj: Trajectory) -> bytes:
    assert traj.orientations is not None
    return traj.positions.tobytes() + traj.orientations.tobytes()


def test_feasible_rule_takes_the_first_candidate_the_check_accepts(
    demos: list[Demonstration],
) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(9)).frames
    candidates = plan_candidates(motion, frames)
    assert len(candidates) == 4
    assert all(c.orientation == c.segments[1] for c in candidates if c.segments)
    rng = np.random.default_rng(0)
    nearest = choose_plan(motion, frames, rng, PlanOptions(rules="paper", reference="nearest"))
    assert nearest.candidate == candidates[0] and nearest.checked == 0
    assert nearest.feasible is None
    np.testing.assert_array_equal(
        nearest.trajectory.positions, generate_motion(motion, frames, rng).positions
    )

    check = CountingCheck(motion, frames, accept={candidates[2], candidates[3]})
    chosen = choose_plan(motion, frames, rng, PAPER, check)
    assert chosen.candidate == candidates[2] and chosen.checked == 3 and chosen.feasible
    assert check.made == 1 and check.calls == 3
    expected = generate_motion(motion, frames, rng, candidate=candidates[2])
    np.testing.assert_array_equal(chosen.trajectory.positions, expected.positions)
    np.testing.assert_array_equal(chosen.trajectory.orientations, expected.orientations)
    assert chosen.row_fields() == {
        "reference": list(candidates[2].segments),
        "orientation_reference": candidates[2].orientation,
        "plans_checked": 3,
        "plan_feasible": True,
    }

    # The first candidate is the nearest plan itself, orientations included.
    first = choose_plan(motion, frames, rng, PAPER, CountingCheck(motion, frames, {candidates[0]}))
    assert first.checked == 1 and first.candidate == candidates[0]
    for field in ("positions", "orientations", "gripper", "time"):
        np.testing.assert_array_equal(
            getattr(first.trajectory, field), getattr(nearest.trajectory, field)
        )

    # Nothing passes: the nearest plan is executed, marked infeasible.
    none = choose_plan(motion, frames, rng, PAPER, CountingCheck(motion, frames, set()))
    assert none.candidate == candidates[0] and none.checked == 4 and none.feasible is False
    np.testing.assert_array_equal(none.trajectory.positions, nearest.trajectory.positions)


def test_orientations_follow_the_transport_reference(demos: list[Demonstration]) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(10)).frames
    rng = np.random.default_rng(0)
    a = generate_motion(motion, frames, rng, candidate=PlanCandidate((0, 1), 1))
    b = generate_motion(motion, frames, rng, candidate=PlanCandidate((1, 1), 1))
    c = generate_motion(motion, frames, rng, candidate=PlanCandidate((1, 0), 0))
    assert a.orientations is not None and b.orientations is not None
    assert c.orientations is not None
    # Same transport reference: the same orientation targets, so the same final orientation.
    np.testing.assert_allclose(a.orientations[-1], b.orientations[-1], atol=1e-12)
    assert not np.allclose(b.orientations[-1], c.orientations[-1], atol=1e-6)


def test_methods_without_references_choose_the_demo_their_orientations_come_from(
    demos: list[Demonstration],
) -> None:
    """TP-GMM's positions do not depend on a reference; its executed orientations do. Its
    candidates are the orientation references, nearest first, checked like any method's."""
    motion = fitted(demos, lambda: TPGMM(n_components=3))
    frames = pick_place_demo(np.random.default_rng(11)).frames
    candidates = plan_candidates(motion, frames)
    assert [c.segments for c in candidates] == [None, None]
    assert sorted(c.orientation for c in candidates) == [0, 1]
    rng = np.random.default_rng(0)
    plans = [generate_motion(motion, frames, rng, candidate=c) for c in candidates]
    np.testing.assert_array_equal(plans[0].positions, plans[1].positions)
    assert not np.allclose(plans[0].orientations, plans[1].orientations)

    nearest = choose_plan(motion, frames, rng, PlanOptions(rules="paper", reference="nearest"))
    assert nearest.candidate == candidates[0] and nearest.checked == 0
    check = CountingCheck(motion, frames, accept={candidates[1]})
    chosen = choose_plan(motion, frames, rng, PAPER, check)
    assert chosen.candidate == candidates[1] and chosen.checked == 2 and chosen.feasible
    assert chosen.row_fields()["reference"] is None
    assert chosen.row_fields()["orientation_reference"] == candidates[1].orientation
    first = choose_plan(motion, frames, rng, PlanOptions(rules="paper", reference="first"))
    assert first.candidate.orientation == 0 and first.checked == 0


def test_first_rule_takes_demo_0_for_every_segment(demos: list[Demonstration]) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(13)).frames
    first = choose_plan(
        motion, frames, np.random.default_rng(0), PlanOptions(rules="paper", reference="first")
    )
    assert first.candidate == PlanCandidate((0, 0), 0) and first.feasible is None


def test_identical_plans_are_checked_once(demos: list[Demonstration]) -> None:
    """With the method's own orientations (``method``) a TP-GMM without orientations falls
    back to paced-slerp; a fake method that makes its own gives one plan for every reference."""

    class Own(TPGMM):
        def generate(self, frames, rng=None, **kw):  # type: ignore[no-untyped-def]
            traj = super().generate(frames, rng=rng, **kw)
            quat = np.tile([1.0, 0.0, 0.0, 0.0], (len(traj), 1))
            return Trajectory(traj.positions, quat, traj.gripper, traj.time)

    motion = fitted(demos, lambda: Own(n_components=3))
    frames = pick_place_demo(np.random.default_rng(14)).frames
    check = CountingCheck(motion, frames, accept=set())
    chosen = choose_plan(
        motion, frames, np.random.default_rng(0), PlanOptions("method", rules="paper"), check
    )
    assert check.calls == 1 and chosen.feasible is False and chosen.checked == 2


def test_feasible_rule_needs_a_check(demos: list[Demonstration]) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(12)).frames
    with pytest.raises(ValueError, match="needs a plan check"):
        choose_plan(motion, frames, np.random.default_rng(0), PAPER)
