"""``envs.sim.kernel_cache.forget_when_changed``: a cached kernel that calls a kernel of another
module runs that module's new code after an edit of it alone (numba by itself keeps the old)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CALLEE = """
import numba

@numba.njit(cache=True)
def value():
    return {value}
"""

CALLER = """
import numba

from {package} import callee

@numba.njit(cache=True)
def twice():
    return 2.0 * callee.value()
{guard}"""

GUARD = """
from envs.sim.kernel_cache import forget_when_changed

forget_when_changed([twice], [callee.__file__], "caller")
"""


def _package(root: Path, name: str, guarded: bool) -> None:
    folder = root / name
    folder.mkdir()
    (folder / "__init__.py").write_text("")
    (folder / "callee.py").write_text(CALLEE.format(value=1.0))
    guard = GUARD if guarded else ""
    (folder / "caller.py").write_text(CALLER.format(package=name, guard=guard))


def _twice(root: Path, name: str) -> float:
    env = {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{ROOT}"}
    env.pop("NUMBA_CACHE_DIR", None)  # the caches next to the modules, as in the repository
    out = subprocess.run(
        [sys.executable, "-c", f"from {name} import caller; print(caller.twice())"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return float(out.stdout.strip())


def _edit_callee(root: Path, name: str) -> None:
    callee = root / name / "callee.py"
    before = callee.stat().st_mtime_ns
    callee.write_text(CALLEE.format(value=5.0))
    os.utime(callee, ns=(before + 10**9, before + 10**9))  # a new stamp, however coarse


def test_a_guarded_kernel_runs_the_edited_callee(tmp_path: Path) -> None:
    _package(tmp_path, "guarded", guarded=True)
    assert _twice(tmp_path, "guarded") == 2.0
    assert _twice(tmp_path, "guarded") == 2.0  # from the cache
    _edit_callee(tmp_path, "guarded")
    assert _twice(tmp_path, "guarded") == 10.0


def test_without_the_guard_numba_keeps_the_old_callee(tmp_path: Path) -> None:
    """The failure the guard is for: if numba one day checks the callees too, this fails and
    the guard can go."""
    _package(tmp_path, "plain", guarded=False)
    assert _twice(tmp_path, "plain") == 2.0
    _edit_callee(tmp_path, "plain")
    assert _twice(tmp_path, "plain") == 2.0
