"""envs.sim.ik_replay: the trial takes its plan's IK from the check that ran it, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scripted_plans import expert_plan_in

import envs
from envs.expert.planner import expert_config
from envs.sim import ik_replay
from envs.sim.arm_ik import ArmIK
from envs.sim.plan import Plan
from envs.sim.plan_check import check_plan
from envs.sim.trial import NO_RETREAT, TrialConfig, run_trial

TASK = "flower_in_vase"


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    """random20[0] of the flower and the expert's plan at its first grasp rotation."""
    situation = envs.situation_set(TASK, "random20")[0]
    env = envs.make(TASK, situation)
    expert = expert_plan_in(env, expert_config(TASK).grasp_rotations[0])
    return env, situation, expert.plan


def _outcome(env, situation, plan: Plan, config: TrialConfig) -> dict:  # type: ignore[no-untyped-def]
    out = run_trial(TASK, situation, plan, config=config, env=env).to_dict(include_log=True)
    return {k: v for k, v in out.items() if k not in ("wall_time_s", "build_time_s")}


def _counting_steps(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    solved = [0]
    solve = ArmIK._solve

    def counted(self, dt, target=None):  # type: ignore[no-untyped-def]
        solved[0] += 1
        return solve(self, dt, target)

    monkeypatch.setattr(ArmIK, "_solve", counted)
    return solved


@pytest.mark.parametrize("config", [NO_RETREAT, TrialConfig()], ids=["no-retreat", "retreat"])
def test_a_trial_after_its_check_is_the_trial_without_it(
    scene, config: TrialConfig, monkeypatch: pytest.MonkeyPatch
) -> None:  # type: ignore[no-untyped-def]
    env, situation, plan = scene
    ik_replay.clear()
    alone = _outcome(env, situation, plan, config)
    solved = _counting_steps(monkeypatch)
    alone_solves = _outcome(env, situation, plan, config) and solved[0]
    env.reset()
    check_plan(env, plan, trial=config)
    solved[0] = 0
    replayed = _outcome(env, situation, plan, config)
    assert replayed == alone
    assert solved[0] < alone_solves / 2, "the plan's ticks come from the check's record"
    ik_replay.clear()


def test_a_check_stopped_early_hands_over_what_it_solved(
    scene, monkeypatch: pytest.MonkeyPatch
) -> None:  # type: ignore[no-untyped-def]
    """A plan sent out of reach for its last second: the check stops there, the trial replays
    up to that tick and solves on (and fails where it would without the record)."""
    env, situation, plan = scene
    far = np.array(plan.positions, dtype=float)
    last = far.shape[0] - max(2, far.shape[0] // 20)
    far[last:] += np.array([0.0, 0.0, 0.6])
    bad = dataclasses.replace(plan, positions=far)
    ik_replay.clear()
    alone = _outcome(env, situation, bad, NO_RETREAT)
    env.reset()
    result = check_plan(env, bad, trial=NO_RETREAT)
    assert not result.ok
    (record,) = ik_replay._RECORDS.values()
    assert 0 < record.n
    assert _outcome(env, situation, bad, NO_RETREAT) == alone
    ik_replay.clear()


def test_records_are_bounded() -> None:
    ik_replay.clear()
    rec = ik_replay.IKRecord(np.zeros((1, 7)), np.zeros((1, 7)), np.zeros((1, 2)))
    for i in range(ik_replay.MAX_RECORDS + 5):
        ik_replay.record(bytes([i]), rec)
    assert len(ik_replay._RECORDS) == ik_replay.MAX_RECORDS
    assert ik_replay.replay_for(bytes([0])) is None
    assert ik_replay.replay_for(bytes([ik_replay.MAX_RECORDS + 4])) is rec
    ik_replay.clear()


def test_a_check_under_other_controller_settings_is_not_replayed(
    scene, monkeypatch: pytest.MonkeyPatch
) -> None:  # type: ignore[no-untyped-def]
    """The record is keyed by every input of the IK: a trial whose IK differs (here its
    velocity limits) solves every tick itself and ends as it does alone."""
    env, situation, plan = scene
    slower = dataclasses.replace(
        NO_RETREAT, control=dataclasses.replace(NO_RETREAT.control, velocity_scale=0.5)
    )
    ik_replay.clear()
    solved = _counting_steps(monkeypatch)
    alone = _outcome(env, situation, plan, slower)
    alone_solves = solved[0]
    env.reset()
    check_plan(env, plan, trial=NO_RETREAT)
    assert len(ik_replay._RECORDS) == 1
    solved[0] = 0
    assert _outcome(env, situation, plan, slower) == alone
    assert solved[0] == alone_solves
    ik_replay.clear()
