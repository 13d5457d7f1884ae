"""TP-GMM speed: fit (6 components, 9 demos x 200 points x 2 frames) and generate.

Targets (issue 3): fit <= 0.5 s, generate <= 10 ms. Run: ``.venv/bin/python benchmarks/bench_tpgmm.py``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from fwmg import TPGMM
from fwmg.synthetic import make_synthetic_demos, sample_situation

FIT_TARGET_S = 0.5
GENERATE_TARGET_S = 0.010


def _best_of(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    demos = make_synthetic_demos(9, rng, n_points=200)
    frames = sample_situation(rng)
    rows = []
    for reproduction in ("joint", "per-frame"):
        model = TPGMM(n_components=6, reproduction=reproduction).fit(demos)
        fit_s = _best_of(lambda r=reproduction: TPGMM(n_components=6, reproduction=r).fit(demos), 3)
        gen_s = _best_of(lambda m=model: m.generate(frames), 20)
        rows.append((reproduction, fit_s, model.diagnostics.n_iter, gen_s))
    print("TP-GMM, 6 components, 9 demos x 200 points x 2 frames (best of 3 fits / 20 generates)")
    print(
        f"| reproduction | fit [s] (target {FIT_TARGET_S}) | EM iterations | generate [ms] (target {GENERATE_TARGET_S * 1e3:g}) |"
    )
    print("|---|---|---|---|")
    for reproduction, fit_s, n_iter, gen_s in rows:
        print(f"| {reproduction} | {fit_s:.3f} | {n_iter} | {gen_s * 1e3:.2f} |")
    worst_fit = max(r[1] for r in rows)
    worst_gen = max(r[3] for r in rows)
    ok = worst_fit <= FIT_TARGET_S and worst_gen <= GENERATE_TARGET_S
    print("within targets" if ok else "OVER TARGET")


if __name__ == "__main__":
    main()
