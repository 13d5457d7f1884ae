"""fwmg/ stays importable and usable without MuJoCo, dm_control or mink."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

FORBIDDEN = ("mujoco", "dm_control", "mink")
PACKAGE = Path(__file__).resolve().parents[1] / "fwmg"


def test_importing_fwmg_does_not_import_mujoco() -> None:
    code = (
        "import sys, numpy as np, fwmg\n"
        "demos = fwmg.make_synthetic_demos(2, np.random.default_rng(0), n_points=30)\n"
        "fwmg.FrameWeightedGenerator(max_iter=3).fit(demos).generate(demos[0].frames)\n"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_no_file_in_fwmg_imports_them() -> None:
    pattern = re.compile(rf"^\s*(import|from)\s+({'|'.join(FORBIDDEN)})\b", re.MULTILINE)
    offenders = [p.name for p in PACKAGE.rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []
