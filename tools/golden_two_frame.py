"""The golden numbers of the two-frame method (``tests/data/golden_two_frame.json``), and the
numerics they were made under.

The K = 2 exactness test (``tests/test_multi_frame.py``) compares today's K-frame code with these
numbers, made by the pre-K-frame code (commit f5bfd4c). SLSQP's path through the ill-conditioned
RBF basis depends on the last bits of every BLAS call, so the numbers repeat to 1e-10 only under
the same numpy, scipy, OpenBLAS kernel and SIMD level: :func:`numerics` names those, and the file
records them beside the numbers.

Remake on this machine from the old code (a worktree of f5bfd4c, run with this venv)::

    git worktree add --detach /tmp/f5bfd4c f5bfd4c
    PYTHONPATH=/tmp/f5bfd4c .venv/bin/python tools/golden_two_frame.py tests/data/golden_two_frame.json
"""

from __future__ import annotations

import importlib.util
import json
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

REVISION = Path(__file__).resolve().parents[1] / "experiments" / "revision.py"
CASES = {"seed42_n4": (42, 4), "seed0_n2": (0, 2), "seed7_n3": (7, 3)}
"""Golden key: (seed of the synthetic demos, number fitted); two more demos are generated."""


def numerics() -> dict[str, str]:
    """What decides the last bits of the fit: numpy's and scipy's versions and the machine's
    numerics (``experiments.revision.numerics``, loaded from this tree's file, as the ``fwmg``
    imported may be another tree's)."""
    spec = importlib.util.spec_from_file_location("_revision", REVISION)
    assert spec is not None and spec.loader is not None
    revision = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(revision)
    machine: dict[str, str] = revision.numerics()
    return {n: metadata.version(n) for n in ("numpy", "scipy")} | machine


def golden_numbers() -> dict[str, Any]:
    """The fits, motions and errors of :data:`CASES` and of ``fwmg synthetic`` (seed 0), by
    whatever ``fwmg`` is first on the path."""
    import numpy as np

    import fwmg
    from fwmg import FrameWeightedGenerator

    out: dict[str, Any] = {"numerics": numerics()}
    for key, (seed, n) in CASES.items():
        demos = fwmg.make_synthetic_demos(n + 2, np.random.default_rng(seed))
        model = FrameWeightedGenerator().fit(demos[:n])
        out[key] = {
            "w": model.w.tolist(),
            "objective": model.diagnostics.objective,
            "iterations": model.diagnostics.iterations,
            "generated": [model.generate(d.frames).positions.tolist() for d in demos[n:]],
            "frame_weighted": [
                model.generate(d.frames, orientation="frame-weighted").orientations.tolist()
                for d in demos[n:]
            ],
        }
    demos = fwmg.make_synthetic_demos(6, np.random.default_rng(0), n_points=110)
    model = FrameWeightedGenerator().fit(demos[:2])
    out["synthetic_cli"] = {
        "w": model.w.tolist(),
        "objective": model.diagnostics.objective,
        "validation": [
            fwmg.dtw_distance(d.positions, model.generate(d.frames).positions) for d in demos[2:]
        ],
    }
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python tools/golden_two_frame.py OUT.json", file=sys.stderr)
        return 2
    Path(argv[0]).write_text(json.dumps(golden_numbers()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
