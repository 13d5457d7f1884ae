"""``fwmg teleop`` in a real X window (Xvfb), driven by real key events (xdotool): every key of
the key map moves the target by its documented step, the gripper toggles, the recording is
saved at the control rate and loads as a teleop demo, a new situation opens a new window, Q
quits. The program's ``--log-events`` trace says what each key did."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from xwindow import Command, EventTrace, xvfb

import envs
from envs.teleop import KEY_BINDINGS, ROTATION_STEPS_DEG, TRANSLATION_STEPS
from fwmg import load_demo

pytestmark = pytest.mark.serial  # a real X window (Xvfb, xdotool): run alone

TASK = "flower_in_vase"
AXES = {"x": 0, "y": 1, "z": 2}
ROTATION_AXES = {"pitch": 0, "yaw": 1, "roll": 2}


def _relative_rotvec(q0: list[float], q1: list[float]) -> np.ndarray:
    """Rotation vector of q0^-1 q1 (``wxyz``), in q0's own axes."""
    r0 = Rotation.from_quat(np.asarray(q0)[[1, 2, 3, 0]])
    r1 = Rotation.from_quat(np.asarray(q1)[[1, 2, 3, 0]])
    return (r0.inv() * r1).as_rotvec()


def test_teleop_session_in_a_real_window(tmp_path: Path) -> None:
    trace = EventTrace(tmp_path / "events.jsonl")
    with xvfb() as display:
        cmd = Command(
            display,
            [
                "teleop",
                "--task",
                TASK,
                "--situation",
                "train:0",
                "--out",
                str(tmp_path / "demos"),
                "--log-events",
                str(trace.path),
            ],
            tmp_path / "teleop.log",
        )
        try:
            window = cmd.window()
            events = trace.wait_for(1)
            assert events[0]["event"] == "situation"
            assert events[0]["situation"] == envs.situation_set(TASK, "train")[0].to_dict()

            def press(label: str) -> tuple[dict, dict]:
                """Type a key; (the event before, the key's event). N logs its new
                situation first, then the key."""
                n = len(trace.events())
                cmd.key(label)
                after = trace.wait_for(n + (2 if label == "N" else 1))
                assert after[-1]["event"] == "key" and after[-1]["key"] == label, after[n:]
                return after[n - 1], after[-1]

            _, rec = press("R")
            assert rec["recording"] is True
            for binding in KEY_BINDINGS:
                before, after = press(binding.label)
                level = before["speed_level"] - 1
                if binding.action[:1] in AXES and binding.action[1:] in ("+", "-"):
                    delta = np.subtract(after["target_pos"], before["target_pos"])
                    expected = np.zeros(3)
                    expected[AXES[binding.action[0]]] = (
                        1 if binding.action[1] == "+" else -1
                    ) * TRANSLATION_STEPS[level]
                    np.testing.assert_allclose(delta, expected, atol=1e-12, err_msg=binding.label)
                    assert after["target_quat"] == before["target_quat"]
                elif binding.action[:-1] in ROTATION_AXES:
                    rotvec = _relative_rotvec(before["target_quat"], after["target_quat"])
                    expected = np.zeros(3)
                    expected[ROTATION_AXES[binding.action[:-1]]] = (
                        1 if binding.action[-1] == "+" else -1
                    ) * np.radians(ROTATION_STEPS_DEG[level])
                    np.testing.assert_allclose(rotvec, expected, atol=1e-9, err_msg=binding.label)
                    assert after["target_pos"] == before["target_pos"]
                elif binding.action == "faster":
                    assert after["speed_level"] == before["speed_level"] + 1
                    assert after["step_m"] == TRANSLATION_STEPS[level + 1]
                elif binding.action == "slower":
                    assert after["speed_level"] == before["speed_level"] - 1
                elif binding.action == "gripper":
                    assert (before["gripper"], after["gripper"]) == ("open", "closed")
                    _, again = press("Enter")
                    assert again["gripper"] == "open"
                    _, again = press("Enter")
                    assert again["gripper"] == "closed"
                elif binding.action == "record":
                    assert (before["recording"], after["recording"]) == (True, False)
                    n_samples, wall = after["n_samples"], after["wall_s"] - rec["wall_s"]
                    # The control rate (100 Hz) whatever the render rate: the hand moved.
                    assert n_samples / wall > 50, (n_samples, wall)
                    assert n_samples == after["tick"] - rec["tick"]
                elif binding.action == "save":
                    assert len(after["saved"]) == 1
                    demo = load_demo(after["saved"][0])
                    assert demo.metadata["source"] == "teleop"
                    assert demo.metadata["task"] == TASK
                    assert len(demo) == n_samples
                    assert demo.gripper_command[-1] == 1
                    # The hand followed the keys (each move was undone by its opposite key).
                    reach = np.linalg.norm(demo.tcp_positions - demo.tcp_positions[0], axis=1)
                    assert reach.max() > 0.005
                elif binding.action == "reset":
                    situation = trace.events()[-2]
                    assert situation["event"] == "situation"
                    assert situation["situation"] != events[0]["situation"]
                    assert after["recording"] is False
                    window = cmd.window(exclude=(window,))
                elif binding.action == "quit":
                    assert cmd.wait(15) == 0, cmd.output()
                    assert trace.events()[-1]["event"] == "end"
                    assert "saved " in cmd.output()
                    break
                else:
                    pytest.fail(f"key {binding.label} ({binding.action}) is not covered here")
        finally:
            cmd.kill()


def test_window_tests_skip_without_x_tools(monkeypatch) -> None:
    monkeypatch.setattr("xwindow.shutil.which", lambda tool: None)
    with pytest.raises(pytest.skip.Exception, match="Xvfb and xdotool not installed"):
        with xvfb():
            pass


def test_watchdog_fails_a_hung_command_and_kills_it(tmp_path: Path) -> None:
    """A viewer that does not exit (no Q pressed) fails the test within the timeout."""
    with xvfb() as display:
        cmd = Command(
            display, ["teleop", "--situation", "train:0", "--out", str(tmp_path)], tmp_path / "log"
        )
        try:
            cmd.window()
            with pytest.raises(pytest.fail.Exception, match="did not exit within 1"):
                cmd.wait(1)
            assert cmd.proc.returncode is not None  # killed
        finally:
            cmd.kill()
