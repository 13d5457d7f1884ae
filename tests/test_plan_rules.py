"""The shared plan rules (experiments.plan_rules): equivalent source frames, one demo per
candidate, the generated withdrawal, the choice by the check's progress; and the stage of a
failure (envs.sim.failure_stage)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_segmentation import pick_place_demo

from envs.sim.failure_stage import STAGES, failure_stage, row_stage
from experiments.motion import FittedMotion
from experiments.plan_choice import choose_plan, generate_motion, plan_candidates
from experiments.plan_options import PlanOptions
from experiments.plan_rules import MAX_TURNS, shared_order, source_turns, world_yaw, wrap
from experiments.runner import FitSpec
from experiments.segments import EXECUTION_SEGMENT_FRAMES
from fwmg import Demonstration, Frame, FrameWeightedGenerator, Segmented, Trajectory
from fwmg.baselines.tpgmm import TPGMM
from fwmg.quaternion import rotations_from_wxyz
from fwmg.trajectory import gripper_closed

SHARED = PlanOptions()
PAPER = PlanOptions(rules="paper")


def _yaw_frame(yaw: float) -> Frame:
    return Frame(Rotation.from_euler("z", yaw).as_matrix(), np.zeros(3))


@pytest.mark.parametrize(
    ("demo_deg", "new_deg", "expected"),
    [
        (30.0, 0.0, [0, 90, -90, 180]),
        (100.0, 0.0, [90, 180, 0, -90]),
        (-170.0, 20.0, [180, 90, -90, 0]),  # wanted: +170 deg
    ],
)
def test_source_turns_are_the_equivalent_yaws_nearest_the_demo_first(
    demo_deg: float, new_deg: float, expected: list[int]
) -> None:
    turns = source_turns(
        _yaw_frame(math.radians(new_deg)), _yaw_frame(math.radians(demo_deg)), math.pi / 2
    )
    assert [round(math.degrees(t)) for t in turns] == expected


def test_a_body_of_revolution_gets_the_demo_yaw_then_quarter_turns() -> None:
    turns = source_turns(_yaw_frame(0.3), _yaw_frame(1.0), 0.0)
    assert turns[0] == pytest.approx(0.7)
    offsets = sorted(round(math.degrees(wrap(t - 0.7))) for t in turns)
    assert offsets == [-90, 0, 90, 180]


def _oriented_demo(rng: np.random.Generator, side: float) -> Demonstration:
    """A pick-and-place demo whose hand grasps from azimuth ``side`` (rad) in the source frame
    and keeps its grasp rigid with the object (two demos may grasp from different sides)."""
    demo = pick_place_demo(rng)
    source = demo.frames[1]
    grasp = source.A @ Rotation.from_euler("zy", [side, math.pi / 2]).as_matrix()
    start = Rotation.from_euler("y", math.pi / 2).as_matrix()
    n = len(demo)
    closed = np.flatnonzero(gripper_closed(demo.gripper))
    k = int(closed[0])
    key = Rotation.from_matrix(np.stack([start, grasp]))
    from scipy.spatial.transform import Slerp

    R = np.concatenate(
        [
            Slerp([0, 1], key)(np.linspace(0, 1, k + 1)).as_matrix(),
            np.repeat(grasp[None], n - k - 1, axis=0),
        ]
    )
    quat = np.roll(Rotation.from_matrix(R).as_quat(), 1, axis=1)
    return dataclasses.replace(demo, orientations=quat)


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    """Two demos that grasp from sides 90 degrees apart, as the roller's do."""
    rng = np.random.default_rng(21)
    return [_oriented_demo(rng, 0.0), _oriented_demo(rng, math.pi / 2)]


def fitted(demos: list[Demonstration], method=FrameWeightedGenerator) -> FittedMotion:  # type: ignore[no-untyped-def]
    spec = FitSpec(task="flower_in_vase", method="fwmg", demos=(), seed=0)
    model = Segmented(method, segment_frames=EXECUTION_SEGMENT_FRAMES).fit(demos)
    return FittedMotion(spec=spec, model=model, demos=demos)


def _grasp_in_source(traj: Trajectory, source: Frame) -> np.ndarray:
    """The commanded TCP rotation at the close command, in the source frame (3, 3)."""
    assert traj.gripper is not None and traj.orientations is not None
    k = int(np.flatnonzero(gripper_closed(traj.gripper))[0])
    return np.asarray(source.A.T @ rotations_from_wxyz(traj.orientations[k]).as_matrix())


def _demo_grasp_in_source(demo: Demonstration) -> np.ndarray:
    assert demo.gripper is not None and demo.orientations is not None
    k = int(np.flatnonzero(gripper_closed(demo.gripper))[0])
    R = rotations_from_wxyz(demo.orientations[k]).as_matrix()
    return np.asarray(demo.frames[1].A.T @ R)


def _angle(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(A.T @ B) - 1) / 2, -1.0, 1.0)))


@pytest.mark.parametrize("method", ["fwmg", "tpgmm"])
def test_every_shared_candidate_grasps_as_its_reach_reference(
    demos: list[Demonstration], method: str
) -> None:
    """Positions and orientations of a candidate's segments come from one demo: the commanded
    grasp, in the (turned) source frame, is its reference demo's grasp in its source frame."""
    factory = FrameWeightedGenerator if method == "fwmg" else (lambda: TPGMM(n_components=3))
    motion = fitted(demos, factory)
    frames = pick_place_demo(np.random.default_rng(30)).frames
    candidates = plan_candidates(motion, frames, "shared")
    assert len(candidates) == 2 * MAX_TURNS  # two demos, each with its nearest grasp sides
    rng = np.random.default_rng(0)
    for c in candidates:
        if c.segments is not None:
            assert set(c.segments) == {c.orientation}
        traj = generate_motion(motion, frames, rng, candidate=c)
        mine = _grasp_in_source(traj, c.frames_for(frames)[1])
        theirs = _demo_grasp_in_source(demos[c.orientation])
        assert _angle(mine, theirs) < 1e-6


def test_the_paper_rules_mix_demos_and_the_grasp_check_sees_it(
    demos: list[Demonstration],
) -> None:
    """The failure the shared rules remove: a paper candidate with its reach from one demo and
    its orientations from the other arrives turned by the 90 degrees between their grasps."""
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(30)).frames
    mixed = [c for c in plan_candidates(motion, frames, "paper") if c.segments[0] != c.orientation]  # type: ignore[index]
    assert mixed
    traj = generate_motion(motion, frames, np.random.default_rng(0), candidate=mixed[0])
    reach_reference = demos[mixed[0].segments[0]]  # type: ignore[index]
    wrong = _angle(_grasp_in_source(traj, frames[1]), _demo_grasp_in_source(reach_reference))
    assert wrong == pytest.approx(math.pi / 2, abs=1e-6)


def test_candidates_are_ordered_turn_rank_first_then_reference(
    demos: list[Demonstration],
) -> None:
    frames = pick_place_demo(np.random.default_rng(31)).frames
    order = shared_order(demos, frames, math.pi / 2)
    assert len(order) == 8
    refs = [r for r, _, _ in order]
    assert refs[:2] in ([0, 1], [1, 0]) and refs[:2] == refs[2:4] == refs[4:6] == refs[6:]
    for r, turn, offset in order[:2]:  # each demo's nearest yaw is within 45 degrees of it
        assert abs(offset) <= math.pi / 4 + 1e-9
        turned = world_yaw(frames[1]) + turn
        assert wrap(turned - world_yaw(demos[r].frames[1])) == pytest.approx(offset)
    # the turned source stays an equivalent frame: same origin, same axis
    c = plan_candidates(fitted(demos), frames, "shared")[3]
    turned = c.frames_for(frames)
    np.testing.assert_allclose(turned[1].b, frames[1].b)
    np.testing.assert_allclose(turned[1].A[:, 2], frames[1].A[:, 2], atol=1e-12)
    assert turned[2] is frames[2] and turned[0] is frames[0]


def test_the_shared_plan_ends_with_the_generated_withdrawal(demos: list[Demonstration]) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(32)).frames
    rng = np.random.default_rng(0)
    shared = plan_candidates(motion, frames, "shared")[0]
    traj = generate_motion(motion, frames, rng, candidate=shared)
    demo = demos[shared.orientation]
    target, demo_target = frames[2], demo.frames[2]
    end = target.A.T @ (traj.positions[-1] - target.b)
    demo_end = demo_target.A.T @ (demo.positions[-1] - demo_target.b)
    np.testing.assert_allclose(end, demo_end, atol=1e-9)  # the demo's withdrawal, in frame 2
    assert traj.gripper is not None and traj.gripper[-1] == 0.0
    # the paper rules end at the release and hold still there
    paper = plan_candidates(motion, frames, "paper")[0]
    old = generate_motion(motion, frames, rng, candidate=paper)
    assert old.gripper is not None
    release = int(np.flatnonzero(old.gripper[1:] < old.gripper[:-1])[0]) + 1
    np.testing.assert_array_equal(
        old.positions[release:], old.positions[[release]].repeat(len(old) - release, 0)
    )
    assert np.linalg.norm(traj.positions[-1] - old.positions[-1]) > 0.1


def test_feasible_executes_the_first_passing_else_the_furthest(
    demos: list[Demonstration],
) -> None:
    motion = fitted(demos)
    frames = pick_place_demo(np.random.default_rng(33)).frames
    rng = np.random.default_rng(0)
    candidates = plan_candidates(motion, frames, "shared")
    scores = [0.2, 0.5, 0.9, 0.1, 0.9, 0.0, 0.3, 0.4] * 2
    progress = {c: p for c, p in zip(candidates, scores, strict=True)}
    plans = {
        c: generate_motion(motion, frames, rng, candidate=c).positions.tobytes() for c in candidates
    }

    def check():  # type: ignore[no-untyped-def]
        def score(traj: Trajectory) -> float:
            (c,) = [c for c, p in plans.items() if p == traj.positions.tobytes()]
            return progress[c]

        return score

    chosen = choose_plan(motion, frames, rng, SHARED, check)
    assert chosen.candidate == candidates[2] and chosen.feasible is False
    assert chosen.checked == len(candidates)
    progress[candidates[5]] = 1.0
    chosen = choose_plan(motion, frames, rng, SHARED, check)
    assert chosen.candidate == candidates[5] and chosen.feasible and chosen.checked == 6
    fields = chosen.row_fields()
    assert fields["source_turn_deg"] == pytest.approx(math.degrees(candidates[5].source_turn))
    assert abs(fields["yaw_offset_deg"]) <= 180.0
    assert (
        "source_turn_deg"
        not in choose_plan(
            motion, frames, rng, PlanOptions(rules="paper", reference="nearest")
        ).row_fields()
    )


def _tilted_after(demo: Demonstration, k: int, degrees: float) -> Demonstration:
    """``demo`` with its hand tilted from point ``k`` on, by up to ``degrees`` about the
    target's x axis at the end: the arm giving way to a contact inside the target."""
    assert demo.orientations is not None
    n = len(demo)
    angle = np.zeros(n)
    angle[k:] = np.linspace(0.0, math.radians(degrees), n - k)
    tilt = Rotation.from_rotvec(angle[:, None] * demo.frames[2].A[:, 0][None, :])
    R = tilt * rotations_from_wxyz(demo.orientations)
    return dataclasses.replace(demo, orientations=np.roll(R.as_quat(), 1, axis=1))


def _in_target(demo_or_plan: Demonstration | Trajectory, k: int, target: Frame) -> np.ndarray:
    assert demo_or_plan.orientations is not None
    return np.asarray(target.A.T @ rotations_from_wxyz(demo_or_plan.orientations[k]).as_matrix())


def test_an_insertion_keeps_the_orientation_of_the_demos_entry(
    demos: list[Demonstration],
) -> None:
    """The shared rules key a held place on each demo's orientation at its place event: the
    plan ends (release and withdrawal) at the reference's entry orientation in the target
    frame, not at the tilt the demo recorded after it; ``release-orientation`` keeps the
    tilt. The reach is the same under both."""
    n_reach = int(np.flatnonzero(gripper_closed(demos[0].gripper))[0])  # type: ignore[arg-type]
    entry = n_reach + 10 + 29 + 3  # three points into the descent into the target
    tilted = [_tilted_after(d, entry, 4.0) for d in demos]
    assert tilted[0].time is not None
    times: list[float | None] = [float(d.time[entry]) for d in tilted]  # type: ignore[index]
    spec = FitSpec(task="roller_on_holder", method="fwmg", demos=(), seed=0)
    model = Segmented(FrameWeightedGenerator, segment_frames=EXECUTION_SEGMENT_FRAMES).fit(tilted)
    motion = FittedMotion(spec=spec, model=model, demos=tilted, place_times=times)
    frames = pick_place_demo(np.random.default_rng(34)).frames
    held = plan_candidates(motion, frames, "shared")[0]
    kept = plan_candidates(motion, frames, "release-orientation")[0]
    assert held.entry_hold and not kept.entry_hold and held.orientation == kept.orientation
    a = generate_motion(motion, frames, np.random.default_rng(0), candidate=held)
    b = generate_motion(motion, frames, np.random.default_rng(0), candidate=kept)
    demo = tilted[held.orientation]
    at_entry = _in_target(demo, entry, demo.frames[2])
    at_release = _in_target(demo, len(demo) - 7, demo.frames[2])  # its first open point
    assert _angle(at_entry, at_release) > math.radians(1.5)
    assert a.gripper is not None
    release = int(np.flatnonzero(a.gripper[1:] < a.gripper[:-1])[0]) + 1
    for k in (release, len(a) - 1):
        assert _angle(_in_target(a, k, frames[2]), at_entry) < 1e-9
    assert _angle(_in_target(b, release, frames[2]), at_release) < 1e-9
    assert a.orientations is not None and b.orientations is not None
    np.testing.assert_array_equal(a.orientations[:n_reach], b.orientations[:n_reach])
    np.testing.assert_array_equal(a.positions, b.positions)
    # a task whose place is not an insertion (the pour) keeps the demos' orientations
    pour_spec = dataclasses.replace(spec, task="cup_pour")
    pour = FittedMotion(spec=pour_spec, model=model, demos=tilted, place_times=times)
    c = generate_motion(pour, frames, np.random.default_rng(0), candidate=held)
    assert c.orientations is not None
    np.testing.assert_array_equal(c.orientations, b.orientations)


EVENTS = {
    "grasp_time": 5.0,
    "lift_off_time": 6.0,
    "place_time": 12.0,
    "release_time": 14.0,
    "lost_time": None,
}


@pytest.mark.parametrize(
    ("reason", "time", "events", "contact", "final", "stage"),
    [
        (None, 20.0, EVENTS, None, False, None),
        ("ik_failed", 3.0, {}, None, False, "reach"),
        ("collision_source", 9.0, EVENTS, 4.9, False, "reach"),
        ("grasp_failed", 5.5, {}, None, False, "grasp"),
        ("grasp_failed", 5.5, {"grasp_time": 5.0}, None, False, "lift"),
        ("collision_source", 5.5, EVENTS, 5.5, False, "lift"),
        ("self_collision", 8.0, EVENTS, 8.0, False, "transport"),
        ("collision_target", 12.5, EVENTS, 12.5, False, "place"),
        ("dropped", 13.5, {**EVENTS, "lost_time": 11.0}, None, False, "transport"),
        ("collision_target", 14.5, EVENTS, 14.5, False, "withdrawal"),
        ("not_placed", 17.0, EVENTS, None, True, "place"),
        ("ik_failed", 10.0, {**EVENTS, "place_time": None}, None, False, "transport"),
    ],
)
def test_failure_stage(
    reason: str | None,
    time: float,
    events: dict,
    contact: float | None,
    final: bool,
    stage: str | None,
) -> None:
    assert failure_stage(reason, time, events, contact, final) == stage
    assert stage is None or stage in STAGES
    row = {
        "success": reason is None,
        "reason": reason,
        "sim_time_s": time,
        "events": events,
        "contact": None if contact is None else {"time": contact},
        "detail": "final check: x" if final else "something",
    }
    assert row_stage(row) == stage


@pytest.mark.slow
def test_the_expert_row_replans_in_the_situation_under_either_rule_set() -> None:
    """``--method expert``: the scripted expert planned in the trial's situation, checked with
    the rules' check; under the shared rules its plan ends with its own withdrawal."""
    import envs
    from experiments.expert_method import EXPERT_METHOD
    from experiments.trial_pipeline import SimPipeline, trial_specs

    situations = envs.situation_set("roller_on_holder", "random20")[:1]
    rows = {}
    for options in (SHARED, PAPER):
        (spec,) = trial_specs(
            "roller_on_holder", [EXPERT_METHOD], "random20", situations, [], 0, options=options
        )
        pipeline = SimPipeline()
        rows[options.rules] = pipeline.trial(pipeline.fit(spec.fit), spec)
    for row in rows.values():
        assert row["success"] and row["stage"] is None and row["plans_checked"] >= 1
    # after the plan: the settling (1 s) alone under the shared rules, the 0.8 s retreat first
    # under the paper rules
    extra = {k: r["sim_time_s"] - r["plan_duration_s"] for k, r in rows.items()}
    assert extra["shared"] == pytest.approx(1.0, abs=0.03)
    assert extra["paper"] == pytest.approx(1.8, abs=0.03)


def test_the_grasp_side_turns_are_the_half_turn_nearest_the_demo() -> None:
    """At the 22.5-degree step the 8 turns tried lie within a quarter turn of the demo's yaw
    (half a turn of sides), nearest first, every one a multiple of the step."""
    step = math.pi / 8
    turns = source_turns(_yaw_frame(0.0), _yaw_frame(math.radians(30.0)), step)
    assert len(turns) == MAX_TURNS == 8
    degrees = [round(math.degrees(t), 6) for t in turns]
    assert degrees[:3] == [22.5, 45.0, 0.0]
    assert all(abs(math.remainder(t, step)) < 1e-12 for t in turns)
    distances = [abs(wrap(t - math.radians(30.0))) for t in turns]
    assert distances == sorted(distances) and max(distances) <= math.pi / 2 + 1e-9
