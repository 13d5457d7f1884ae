"""Real-window test support: an Xvfb server, a command in a subprocess with a watchdog, its
window found with ``xdotool`` and real key events typed through the X server (XTEST).

Tests skip with the reason when ``Xvfb`` or ``xdotool`` is missing (``.ci/run`` installs the
Debian packages ``xvfb`` and ``xdotool`` where it can) or when no server starts.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

XDOTOOL_KEYS = {
    "Up": "Up",
    "Down": "Down",
    "Left": "Left",
    "Right": "Right",
    "PageUp": "Prior",
    "PageDown": "Next",
    ",": "comma",
    ".": "period",
    "Home": "Home",
    "End": "End",
    "Insert": "Insert",
    "Delete": "Delete",
    "=": "equal",
    "-": "minus",
    "Enter": "Return",
    "R": "r",
    "S": "s",
    "N": "n",
    "Q": "q",
}
"""xdotool key names of the teleop key map's labels."""


def require_x_tools() -> None:
    """Skip the test, saying why, when Xvfb or xdotool is not installed."""
    missing = [tool for tool in ("Xvfb", "xdotool") if shutil.which(tool) is None]
    if missing:
        pytest.skip(
            f"{' and '.join(missing)} not installed (Debian packages xvfb, xdotool; "
            "`.ci/run` installs them when run as root): no X server for the window tests"
        )


def _free_display() -> int:
    for n in range(90, 190):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    pytest.skip("no free X display number in :90..:189")


@contextmanager
def xvfb(size: str = "960x600") -> Iterator[str]:
    """Start Xvfb on a free display; yield its name (``:N``); stop it afterwards."""
    require_x_tools()
    for _ in range(5):
        display = f":{_free_display()}"
        server = subprocess.Popen(
            ["Xvfb", display, "-screen", "0", f"{size}x24", "-nolisten", "tcp"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 10
        while server.poll() is None and time.monotonic() < deadline:
            if xdo(display, "getmouselocation", check=False).returncode == 0:
                break
            time.sleep(0.1)
        if server.poll() is None:
            break
    else:
        pytest.skip("Xvfb did not start an X server")
    try:
        yield display
    finally:
        server.terminate()
        server.wait(timeout=10)


def xdo(display: str, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Run ``xdotool ARGS`` on ``display`` (5 s watchdog)."""
    return subprocess.run(
        ["xdotool", *args],
        env={**os.environ, "DISPLAY": display},
        capture_output=True,
        text=True,
        timeout=5,
        check=check,
    )


class Command:
    """``python -m experiments.cli ARGS`` in a subprocess on ``display``, with a watchdog."""

    def __init__(self, display: str, args: list[str], log: Path) -> None:
        env = {**os.environ, "DISPLAY": display, "MUJOCO_GL": "glfw", "PYTHONPATH": str(ROOT)}
        self.out = log.open("w")
        self.log = log
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "experiments.cli", *args],
            cwd=ROOT,
            env=env,
            stdout=self.out,
            stderr=subprocess.STDOUT,
        )
        self.display = display

    def output(self) -> str:
        if not self.out.closed:
            self.out.flush()
        return self.log.read_text()

    def window(self, timeout: float = 20.0, exclude: tuple[str, ...] = ()) -> str:
        """The id of the process's MuJoCo viewer window (not one of ``exclude``), focused."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                pytest.fail(f"the command exited ({self.proc.returncode}):\n{self.output()}")
            found = xdo(self.display, "search", "--onlyvisible", "--name", "MuJoCo", check=False)
            ids = [w for w in found.stdout.split() if w not in exclude]
            if ids:
                xdo(self.display, "windowfocus", "--sync", ids[-1])
                return ids[-1]
            time.sleep(0.2)
        pytest.fail(f"no MuJoCo window within {timeout} s:\n{self.output()}")

    def key(self, label: str) -> None:
        """Type the teleop key ``label`` (a real key press and release through XTEST)."""
        xdo(self.display, "key", XDOTOOL_KEYS[label])

    def wait(self, timeout: float) -> int:
        """Wait for the exit (the watchdog: fail, killing it, after ``timeout`` s)."""
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            pytest.fail(f"the command did not exit within {timeout} s (hung?):\n{self.output()}")

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)
        if not self.out.closed:
            self.out.close()


def screenshot(display: str) -> np.ndarray:
    """The whole screen of ``display`` as an (H, W, 3) uint8 array."""
    from PIL import ImageGrab

    return np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"))


class EventTrace:
    """Follows the JSON-lines trace that ``fwmg teleop --log-events`` writes."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def events(self) -> list[dict[str, Any]]:
        if not self.path.is_file():
            return []
        lines = self.path.read_text().splitlines()
        return [json.loads(line) for line in lines if line.endswith("}")]

    def wait_for(self, count: int, timeout: float = 10.0) -> list[dict[str, Any]]:
        """Wait until the trace holds ``count`` events; return them."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            events = self.events()
            if len(events) >= count:
                return events
            time.sleep(0.05)
        pytest.fail(f"{self.path}: {len(self.events())} events after {timeout} s, wanted {count}")
