"""Online re-generation: the command stays smooth while the plan follows a moving frame, the
trial is deterministic, and every method can be replanned."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import envs
from envs.moving_sets import moving_situation_set
from envs.sim.plan import InvalidPlanError, Plan, TimingConfig, min_jerk
from envs.sim.replanning import OnlineCommand, Replanner
from envs.sim.trial import run_trial
from experiments.motion import FittedMotion
from experiments.plan_choice import choose_plan
from experiments.plan_options import PlanOptions
from experiments.plan_rules import ik_check
from experiments.runner import FitSpec
from experiments.situations import situation_frames
from experiments.trial_pipeline import SimPipeline, online_replanner
from fwmg import Frame

DT = 0.01
N_POINTS = 401
DURATION = 8.0
SHIFT = np.array([0.0, 0.12, -0.09])  # 15 cm
MOVE_START, MOVE_DURATION = 3.0, 1.0


def _base_plan() -> tuple[Plan, np.ndarray]:
    """A straight 0.4 m path over 8 s (min-jerk in time), gripper closed over points 20-380,
    and the weight w (N,) with which frame 2's shift moves each point (0 -> 1 along the path)."""
    s = np.linspace(0.0, 1.0, N_POINTS)
    positions = np.array([0.4, 0.0, 0.3]) + min_jerk(s)[:, None] * np.array([0.0, -0.4, 0.0])
    gripper = np.zeros(N_POINTS)
    gripper[20:381] = 1.0
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (N_POINTS, 1))
    weight = min_jerk((s - 0.05) / 0.9)
    return Plan(positions, quat, gripper, s * DURATION), weight


def _observed(t: float) -> Frame:
    """Frame 2 moving 15 cm along a minimum-jerk path from t = 3 s to 4 s."""
    return Frame(np.eye(3), min_jerk(np.array([(t - MOVE_START) / MOVE_DURATION]))[0] * SHIFT)


def _commands(blend: bool) -> tuple[np.ndarray, OnlineCommand]:
    plan, weight = _base_plan()

    def generate(frame2: Frame) -> Plan:
        return Plan(
            plan.positions + weight[:, None] * frame2.b[None, :],
            plan.orientations,
            plan.gripper,
            plan.time,
        )

    n_plan = round(DURATION / DT) + 1
    n = n_plan + 20
    clock = [0.0]
    command = OnlineCommand(
        plan,
        TimingConfig(),
        Replanner(generate, rate_hz=50.0),
        DT,
        np.zeros((n, 3)),
        np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
        n_plan,
        lambda p, q: np.repeat(p[None], 10, axis=0),
        lambda: _observed(clock[0]),
    )
    out = np.zeros((n_plan, 3))
    for k in range(n_plan):
        clock[0] = k * DT
        pos, _, _ = command.pose(k)
        if not blend:  # what switching to each new plan at once would command
            pos = command.cur.sample(np.array([k * DT]))[0][0]
        out[k] = pos
    return out, command


def _rates(x: np.ndarray) -> tuple[float, float]:
    v = np.diff(x, axis=0) / DT
    a = np.diff(v, axis=0) / DT
    return float(np.linalg.norm(v, axis=1).max()), float(np.linalg.norm(a, axis=1).max())


def test_the_replanned_command_stays_within_the_velocity_and_acceleration_limits() -> None:
    timing = TimingConfig()
    shift = float(np.linalg.norm(SHIFT))
    # The plan's own limits plus what following the target adds at its peak (min-jerk peaks).
    v_limit = timing.max_speed + 1.875 * shift / MOVE_DURATION
    a_limit = timing.max_acceleration + 5.7735 * shift / MOVE_DURATION**2
    online, command = _commands(blend=True)
    v, a = _rates(online)
    assert command.summary()["replans"] > 300
    assert v < v_limit and a < a_limit, (v, a)
    # The command follows the target: at the end of the path it has moved by the whole shift.
    plan, _ = _base_plan()
    np.testing.assert_allclose(online[-1] - plan.positions[-1], SHIFT, atol=1e-6)
    # The test can fail: jumping to each new plan at once breaks the acceleration limit.
    _, a_naive = _rates(_commands(blend=False)[0])
    assert a_naive > 3 * a_limit, a_naive


def test_the_replanner_refuses_bad_rates_and_plans_that_change_their_timing() -> None:
    with pytest.raises(ValueError, match=r"rate_hz must be in \[20, 100\] Hz, got 5"):
        Replanner(lambda f: None, rate_hz=5)
    plan, _ = _base_plan()
    n_plan = round(DURATION / DT) + 1

    def slower(frame2: Frame) -> Plan:
        return Plan(plan.positions, plan.orientations, plan.gripper, 2 * plan.time)

    command = OnlineCommand(
        plan,
        TimingConfig(),
        Replanner(slower),
        DT,
        np.zeros((n_plan, 3)),
        np.zeros((n_plan, 4)),
        n_plan,
        lambda p, q: p[None],
        lambda: _observed(0.0),
    )
    with pytest.raises(InvalidPlanError, match="must keep the first plan's points, time stamps"):
        for k in range(n_plan):
            command.pose(k)


@pytest.fixture(scope="module")
def demos(train_demos_copy: Callable[[str], Path]) -> tuple[str, ...]:
    from experiments.demos import dataset_files

    return tuple(dataset_files(train_demos_copy("flower_in_vase") / "flower_in_vase" / "train"))


def _online_trial(
    method: str, demos: tuple[str, ...], index: int, motion: FittedMotion | None = None
) -> envs.TrialOutcome:
    """A trial replanned online in moving situation ``index``, with ``motion`` (fitted here on
    ``demos`` when None, as the trial pool's workers do once per fit and reuse)."""
    task = "flower_in_vase"
    situation = moving_situation_set(task, "random20")[index]
    if motion is None:
        motion = SimPipeline().fit(FitSpec(task, method, demos, 0))
    frames = situation_frames(task, situation)
    options = PlanOptions(replan="online")
    chosen = choose_plan(
        motion, frames, np.random.default_rng(0), options, lambda: ik_check(task, situation)
    )
    replanner = online_replanner(
        motion, frames, chosen.candidate, options, lambda: np.random.default_rng(0)
    )
    plan = Plan.from_trajectory(chosen.trajectory)
    return run_trial(task, situation, plan, replanner=replanner)


@pytest.mark.slow
def test_a_replanned_trial_is_deterministic_and_its_command_has_no_jump(
    demos: tuple[str, ...],
) -> None:
    a = _online_trial("fwmg", demos, 0)
    b = _online_trial("fwmg", demos, 0)
    assert a.same_result(b)
    assert a.replan is not None and a.replan["replans"] > 100 and a.success
    timing = TimingConfig()
    log = a.log
    n = int(np.searchsorted(log.time, a.plan_duration_s))
    step = np.linalg.norm(np.diff(log.target_pos[:n], axis=0), axis=1)
    dt = float(np.diff(log.time[:2])[0])
    # No jump: never faster than the plan's speed limit plus the target's peak speed (0.15 m
    # over at least 1 s: 1.875 * 0.15 m/s), with 20 % for the plan's stretch.
    assert step.max() / dt < 1.2 * (timing.max_speed + 1.875 * 0.15)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["fwmg", "tpgmm", "tpgmm-augmented"])
def test_every_method_can_be_replanned(method: str, demos: tuple[str, ...]) -> None:
    """The pipeline's re-generation for frame 2 moved by 10 cm keeps the plan's time stamps
    and gripper commands and carries the place point along; a replanned trial runs."""
    task = "flower_in_vase"
    situation = moving_situation_set(task, "random20")[0]
    motion = SimPipeline().fit(FitSpec(task, method, demos, 0))
    frames = situation_frames(task, situation)
    options = PlanOptions(reference="nearest", replan="online")
    chosen = choose_plan(motion, frames, np.random.default_rng(0), options)
    generate = online_replanner(
        motion, frames, chosen.candidate, options, lambda: np.random.default_rng(0)
    ).generate
    same = Plan.from_trajectory(generate(frames[2]))
    first = Plan.from_trajectory(chosen.trajectory)
    np.testing.assert_array_equal(same.positions, first.positions)  # full re-generation
    moved = Plan.from_trajectory(
        generate(Frame(frames[2].A, frames[2].b + np.array([0.0, 0.1, 0.0])))
    )
    np.testing.assert_array_equal(moved.time, first.time)
    np.testing.assert_array_equal(moved.gripper, first.gripper)
    release = int(np.flatnonzero(first.gripper == 1.0)[-1])
    shift = moved.positions[release] - first.positions[release]
    # within 2.5 cm: TP-GMM's release follows frame 2 only as far as its source frame lets it
    np.testing.assert_allclose(shift, [0.0, 0.1, 0.0], atol=0.025)
    outcome = _online_trial(method, demos, 0, motion)  # the same fit, not a second one
    assert outcome.replan is not None and outcome.replan["rate_hz"] == 50.0


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--scenario", "moving", "--situations", "validation"], "--scenario moving has no"),
        (["--replan", "bogus"], "--replan 'bogus': unknown rule 'bogus'; valid: none, online"),
        (["--scenario", "sideways"], "invalid choice: 'sideways'"),
    ],
)
def test_bad_scenario_or_replan_arguments_exit_2_naming_the_valid_ones(
    argv: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from experiments.cli import entry_point as cli

    try:
        rc = cli.main(["evaluate", "--task", "flower_in_vase", "--out", str(tmp_path), *argv])
    except SystemExit as exc:  # argparse's own choices
        rc = int(exc.code or 0)
    assert rc == 2 and expected in capsys.readouterr().err
    assert not (tmp_path / "demos").exists()  # refused before any recording
