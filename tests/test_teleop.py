"""Teleoperation, headless: synthetic key events drive the controller, the recording is a valid
demo file; the command fails clearly without a display."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import envs
from envs.teleop import (
    KEY_BINDINGS,
    KEYS,
    MOCAP_BODY,
    ROTATION_STEPS_DEG,
    TRANSLATION_STEPS,
    TeleopController,
    key_map_text,
)
from experiments.cli.entry_point import main
from fwmg.demo_file import load_demo, load_demos, read_index
from fwmg.frames import Frame

CODE = {b.action: b.code for b in KEY_BINDINGS}
TASK = "flower_in_vase"


@pytest.fixture
def controller(tmp_path: Path) -> TeleopController:
    return TeleopController(TASK, tmp_path, seed=0, situation=envs.situation_set(TASK, "train")[0])


def _press(c: TeleopController, action: str, times: int = 1) -> None:
    for _ in range(times):
        c.key(CODE[action])


def test_key_map_is_complete_and_unambiguous() -> None:
    actions = {b.action for b in KEY_BINDINGS}
    assert {"x+", "x-", "y+", "y-", "z+", "z-", "roll+", "roll-"} <= actions
    assert {"faster", "slower", "gripper", "record", "save", "reset"} <= actions
    assert len(KEYS) == len(KEY_BINDINGS)  # no key bound twice
    text = key_map_text()
    for b in KEY_BINDINGS:
        assert b.label in text and b.description in text


def test_scene_has_a_mocap_target_at_the_tcp(controller: TeleopController) -> None:
    assert controller.model.body(MOCAP_BODY).mocapid[0] >= 0
    pos, _ = controller.env.tcp_pose()
    np.testing.assert_allclose(controller.data.mocap_pos[controller.mocap], pos)


def test_keys_move_the_target_and_the_hand_follows(controller: TeleopController) -> None:
    c = controller
    p0 = c.data.mocap_pos[c.mocap].copy()
    _press(c, "z-", 3)
    _press(c, "x+", 2)
    c.step()
    step = TRANSLATION_STEPS[c.speed_level]
    np.testing.assert_allclose(c.data.mocap_pos[c.mocap] - p0, [2 * step, 0, -3 * step], atol=1e-12)
    c.step(150)
    np.testing.assert_allclose(c.env.tcp_pose()[0], c.data.mocap_pos[c.mocap], atol=2e-3)

    q_before = c.data.mocap_quat[c.mocap].copy()
    _press(c, "faster")
    _press(c, "roll+")
    c.step()
    assert c.speed_level == 3
    # A rotation about the target's own z axis (the tool axis) by one step.
    R0 = Frame.from_pose(np.zeros(3), q_before).A
    R1 = Frame.from_pose(np.zeros(3), c.data.mocap_quat[c.mocap]).A
    a = np.radians(ROTATION_STEPS_DEG[3])
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    np.testing.assert_allclose(R0.T @ R1, Rz, atol=1e-9)


def test_record_and_save_a_demo(controller: TeleopController, tmp_path: Path) -> None:
    c = controller
    start = c.env.tcp_pose()[0]
    _press(c, "record")
    c.step(10)
    _press(c, "z-", 4)
    c.step(100)
    _press(c, "gripper")
    c.step(50)
    _press(c, "record")  # stop
    c.step(20)  # not recorded
    _press(c, "save")
    c.step()
    assert len(c.saved) == 1
    record = load_demo(c.saved[0])
    assert len(record) == 160
    assert record.metadata["source"] == "teleop" and record.metadata["task"] == TASK
    assert record.metadata["situation"] == c.situation.to_dict()
    np.testing.assert_allclose(np.diff(record.time), c.control_dt, atol=1e-9)
    assert record.gripper_command[0] == 0 and record.gripper_command[-1] == 1
    assert np.all(np.diff(record.gripper_command) >= 0)
    assert record.gripper_width[-1] < record.gripper_width[0] - 0.02  # the fingers closed
    drop = start[2] - record.tcp_positions[-1, 2]
    assert drop == pytest.approx(4 * TRANSLATION_STEPS[c.speed_level], abs=3e-3)
    np.testing.assert_allclose(record.start_frame.b, record.tcp_positions[0], atol=1e-9)
    assert record.source_frame.allclose(c.env.frames[0])
    np.testing.assert_allclose(record.joint_positions[0], envs.sim.scene.HOME_Q, atol=0.05)
    # Same schema as the expert's: it converts and is listed in the index.
    assert record.to_demonstration().n_frames == 3
    assert [e["file"] for e in read_index(tmp_path)["demos"]] == [c.saved[0].name]
    assert len(load_demos(tmp_path)) == 1


def test_second_save_appends_and_reset_discards(
    controller: TeleopController, tmp_path: Path
) -> None:
    c = controller
    for _ in range(2):
        _press(c, "record")
        _press(c, "y+", 2)
        c.step(30)
        _press(c, "save")
        c.step()
    assert [p.name for p in c.saved] == [f"{TASK}_teleop_000.npz", f"{TASK}_teleop_001.npz"]
    assert len(load_demos(tmp_path)) == 2
    _press(c, "save")  # nothing recorded: no file, a message
    c.step()
    assert len(c.saved) == 2 and "nothing recorded" in c.message
    old = c.situation
    _press(c, "record")
    c.step(5)
    _press(c, "reset")
    c.step()
    assert c.situation != old and not c.recording and len(c.samples) == 0
    assert c.model_changed


def test_teleop_command_without_display_exits_2(monkeypatch, capsys) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["teleop", "--task", TASK]) == 2
    assert "no display" in capsys.readouterr().err


def test_teleop_help_shows_the_key_map(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["teleop", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "PageUp" in out and "start / stop recording" in out
    assert "KEY SECONDS" in out and "Home" in out  # the key-script format, the tilt keys
