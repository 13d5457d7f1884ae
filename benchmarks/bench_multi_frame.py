"""Speed of K-frame generation: fit for K = 2, 3, 4 frames, generate with orientations.

Run: ``.venv/bin/python benchmarks/bench_multi_frame.py`` (about 30 s). Fit on 2 and 4 synthetic
demos of 200 points (``fwmg.make_synthetic_frame_demos``), position relevances, and the learned
orientation's fit; ``generate`` at T = 500 with each orientation rule. Targets (issue 16): K = 3
fit on 2 demos under 1 s; generate under 2 ms.
"""

from __future__ import annotations

import functools
import statistics
import time
from collections.abc import Callable

import numpy as np

import fwmg


def median_time(fn: Callable[[], object], repeats: int, inner: int = 1) -> float:
    """Median over ``repeats`` of the mean time of ``inner`` calls, seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - start) / inner)
    return statistics.median(times)


def fit_row(K: int, M: int) -> str:
    demos = fwmg.make_synthetic_frame_demos(M, np.random.default_rng(K), K, 200)
    models: list[fwmg.FrameWeightedGenerator] = []
    fit = median_time(lambda: models.append(fwmg.FrameWeightedGenerator().fit(demos)), 3)
    model = models[-1]
    assert model.diagnostics is not None
    learned = fwmg.LearnedOrientation()
    fit_o = median_time(lambda: learned.fit(demos, model.relevance), 3)
    return f"| {K} | {M} | {fit:.3f} | {model.diagnostics.iterations} | {fit_o:.3f} |"


def generate_row(K: int) -> str:
    demos = fwmg.make_synthetic_frame_demos(3, np.random.default_rng(K), K, 500)
    model = fwmg.FrameWeightedGenerator(orientation="learned").fit(demos[:2])
    frames = demos[2].frames
    cells = []
    for mode in (None, "slerp", "frame-weighted", "learned"):
        t = median_time(functools.partial(model.generate, frames, orientation=mode), 7, inner=20)
        cells.append(f"{1e3 * t:.2f}")
    return f"| {K} | " + " | ".join(cells) + " |"


def main() -> None:
    fwmg.dtw_distance(np.zeros((3, 3)), np.ones((3, 3)))  # compile
    print("| K | demos | fit positions [s] | SLSQP its | fit learned orientation [s] |")
    print("|---|---|---|---|---|")
    for K in (2, 3, 4):
        for M in (2, 4):
            print(fit_row(K, M))
    print()
    print("| K | generate T=500, positions [ms] | slerp | frame-weighted | learned |")
    print("|---|---|---|---|---|")
    for K in (2, 3, 4):
        print(generate_row(K))


if __name__ == "__main__":
    main()
