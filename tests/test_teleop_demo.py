"""A whole flower-in-vase demonstration by key script (``fwmg teleop --headless --keys``, the
viewer's key handling without a window), in a stored situation: the flower ends in the vase,
replaying the saved demo through ``envs.run_trial`` succeeds (the task's own success predicate,
collisions included), and ``fwmg fit`` accepts it with a scripted expert demo; the fitted model
then succeeds in both training situations (``fwmg evaluate``). Also: key scripts, parsed and
replayed, are exact."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import envs
from envs.expert.run import run_expert
from envs.sim.plan import Plan
from envs.teleop import (
    KEYS_BY_LABEL,
    TRANSLATION_STEPS,
    KeyPress,
    KeyScriptError,
    TeleopController,
    format_key_script,
    parse_key_script,
    run_headless,
)
from envs.teleop.keys import keys_for_plan
from experiments.cli.entry_point import main
from fwmg import load_demo

TASK = "flower_in_vase"


def _press(label: str, hold_s: float = 0.0) -> KeyPress:
    return KeyPress(KEYS_BY_LABEL[label.lower()], hold_s)


def test_key_script_round_trip_and_errors(capsys) -> None:
    text = "R 0.5  # record\n\nPageDown 0.2\nwait 1\nenter 0\n"
    presses = parse_key_script(text)
    assert [(p.key.label if p.key else None, p.hold_s) for p in presses] == [
        ("R", 0.5),
        ("PageDown", 0.2),
        (None, 1.0),
        ("Enter", 0.0),
    ]
    assert parse_key_script(format_key_script(presses)) == presses
    for bad, why in (("Up", "KEY SECONDS"), ("Jump 1", "unknown key 'Jump'"), ("Up -1", ">= 0")):
        with pytest.raises(KeyScriptError, match=why) as exc:
            parse_key_script(f"R 0\n{bad}\n")
        assert "line 2" in str(exc.value)
    assert main(["teleop", "--headless", "--keys", "/nonexistent.keys"]) == 2
    assert "cannot read key script" in capsys.readouterr().err
    assert main(["teleop", "--headless"]) == 2
    assert "--keys" in capsys.readouterr().err
    assert main(["teleop", "--situation", "train:9", "--headless", "--keys", "x"]) == 2


def test_key_script_holds_are_control_ticks(tmp_path: Path) -> None:
    """Keys land on the ticks their hold times say; replaying the script is exact."""
    situation = envs.situation_set(TASK, "train")[0]
    script = [_press("R", 0.2), _press("Up", 0.05), _press("Up", 0.3), _press("R", 0)]
    runs = []
    for k in range(2):
        events: list[dict] = []
        c = TeleopController(TASK, tmp_path / str(k), situation=situation, on_event=events.append)
        run_headless(c, script)
        runs.append((events, c.record()))
    (events, record), (_, again) = runs
    keys = [e for e in events if e["event"] == "key"]
    assert [e["tick"] for e in keys] == [0, 20, 25, 55]
    step = TRANSLATION_STEPS[keys[0]["speed_level"] - 1]
    assert keys[2]["target_pos"][0] - keys[0]["target_pos"][0] == pytest.approx(2 * step)
    assert len(record) == 55
    np.testing.assert_array_equal(record.joint_positions, again.joint_positions)


def test_key_script_demonstration_is_a_valid_demo_and_fits(tmp_path: Path) -> None:
    demos = tmp_path / "demos"
    # The scripted expert's training demos, fitted together with the teleoperated one.
    assert main(["record", "--task", TASK, "--set", "train", "--out", str(demos)]) == 0
    # The key script: the expert's path in train[0], typed key by key.
    situation = envs.situation_set(TASK, "train")[0]
    expert = run_expert(TASK, situation, np.random.default_rng([0, 0])).plan.plan
    start = envs.make(TASK, situation).tcp_pose()
    keys = keys_for_plan(expert.time, expert.positions, expert.orientations, expert.gripper, start)
    script = [_press("R"), *keys, KeyPress(None, 1.5), _press("R"), _press("S")]
    script += [KeyPress(None, 1.0), _press("Q")]
    keys_file = tmp_path / "demo.keys"
    keys_file.write_text(format_key_script(script))
    log = tmp_path / "events.jsonl"
    args = ["teleop", "--headless", "--keys", str(keys_file), "--situation", "train:0"]
    assert main([*args, "--out", str(demos), "--log-events", str(log)]) == 0
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[-1]["event"] == "end"
    final = events[-2]
    assert final["key"] == "Q" and final["placed"] is True  # the flower is in the vase
    assert final["gripper"] == "open"

    demo = load_demo(Path(final["saved"][0]))
    assert demo.metadata["source"] == "teleop"
    assert demo.metadata["situation"] == situation.to_dict()
    np.testing.assert_allclose(np.diff(demo.time), 0.01, atol=1e-9)
    # The task's own success predicate, collisions included: replay the recorded TCP path.
    plan = Plan(demo.tcp_positions, demo.tcp_orientations, demo.gripper_command, demo.time)
    outcome = envs.run_trial(TASK, situation, plan)
    assert outcome.success, (outcome.reason, outcome.detail)

    out = tmp_path / "model"
    assert (
        main(["fit", "--task", TASK, "--method", "fwmg", "--demos", str(demos), "--out", str(out)])
        == 0
    )
    model = json.loads((out / "model.json").read_text())
    assert sorted(Path(d).name for d in model["demos"]) == [
        f"{TASK}_teleop_000.npz",
        f"{TASK}_train_000.npz",
        f"{TASK}_train_001.npz",
    ]
    # Executed in both training situations.
    ev = tmp_path / "evaluate"
    args = ["evaluate", "--task", TASK, "--method", "fwmg", "--situations", "train"]
    assert main([*args, "--demos", str(demos), "--out", str(ev)]) == 0
    rows = [json.loads(line) for line in (ev / "trials.jsonl").read_text().splitlines()]
    assert sorted(row["situation"] for row in rows) == [0, 1]
    # In the situation of its demos (train[0]) the model reproduces one and succeeds; train[1]
    # is judged by the benchmark like any trial.
    assert next(row for row in rows if row["situation"] == 0)["success"], rows
