"""``fwmg view`` in a real X window (Xvfb): a demo replay and a trial replay show a moving scene
(two screenshots a second apart differ) and the command exits when the replay ends."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from xwindow import Command, screenshot, xvfb

from experiments.cli.entry_point import main

pytestmark = pytest.mark.serial  # a real X window (Xvfb, xdotool): run alone

TASK = "flower_in_vase"


@pytest.fixture(scope="module")
def train_demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("view_demos")
    assert main(["record", "--task", TASK, "--set", "train", "--out", str(out)]) == 0
    return out


def _replay_in_a_window(args: list[str], log: Path) -> float:
    """Replay in a real window; the fraction of pixels that changed in a second of it."""
    with xvfb() as display:
        cmd = Command(display, ["view", *args, "--exit-at-end"], log)
        try:
            cmd.window(timeout=60)
            # Screenshots a second apart until two differ (a loaded machine may stall the
            # first frames); at most 4 pairs, all while the replay runs.
            changes = []
            second = screenshot(display)
            for _ in range(4):
                first = second
                time.sleep(1.0)
                second = screenshot(display)
                changes.append(np.any(first != second, axis=2).mean())
                if changes[-1] > 0.002:
                    break
            assert second.std() > 10  # a scene was drawn, not a blank screen
            assert changes[-1] > 0.002, f"fractions of pixels changed in a second: {changes}"
            assert cmd.wait(60) == 0, cmd.output()
            return float(changes[-1])
        finally:
            cmd.kill()


def test_view_replays_a_demo_in_a_window(train_demos: Path, tmp_path: Path) -> None:
    demo = sorted(train_demos.glob("*/train/*.npz"))[0]  # DEMOS/<task>/train/
    changed = _replay_in_a_window(["--demo", str(demo), "--speed", "4"], tmp_path / "view.log")
    assert changed > 0.002  # the window is alive: the replay moves the arm


def test_view_replays_a_trial_in_a_window(train_demos: Path, tmp_path: Path) -> None:
    args = ["--task", TASK, "--method", "fwmg", "--demos", str(train_demos)]
    args += ["--situations", "train", "--index", "1", "--speed", "4"]
    assert _replay_in_a_window(args, tmp_path / "view.log") > 0.002
    # The replay prints the trial's outcome (which the benchmark, not this test, judges).
    log = (tmp_path / "view.log").read_text()
    assert "trial: success=True" in log or "trial: success=False reason=" in log
