"""Speed of the fwmg core: DTW, fit and generate. Prints a table; about 2 minutes.

Run: ``.venv/bin/python benchmarks/bench_core.py`` (``--quick`` skips the T = 1000 column).
Targets (issue 2): DTW 500x500 3-D at most 3x dtaidistance's C DTW measured in the same run,
fit on 2 demos of ~110 points at most 0.3 s, generate at T = 500 at most 2 ms.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

import fwmg
from fwmg.dtw import _dtw_distance

GRID_M = (2, 4, 9, 14)
GRID_T = (100, 300, 1000)
GRID_BUDGET_S = 60.0
"""Seconds of measured grid fits; the remaining cells are estimated."""


def median_time(fn: Callable[[], object], repeats: int, inner: int = 1) -> float:
    """Median over ``repeats`` of the mean time of ``inner`` calls, seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - start) / inner)
    return statistics.median(times)


def warm_up() -> None:
    X = np.random.default_rng(0).normal(size=(5, 3))
    fwmg.dtw_distance(X, X)
    fwmg.dtw_distance_and_gradient(X, X)
    fwmg.dtw_path(X, X)
    demos = fwmg.make_synthetic_demos(2, np.random.default_rng(0), n_points=20)
    fwmg.FrameWeightedGenerator(max_iter=2).fit(demos).generate(demos[0].frames)


def bench_dtw() -> list[tuple[str, float, str]]:
    rng = np.random.default_rng(1)
    X = np.ascontiguousarray(np.cumsum(rng.normal(size=(500, 3)), axis=0))
    Y = np.ascontiguousarray(np.cumsum(rng.normal(size=(500, 3)), axis=0))
    rows = []
    ours = median_time(lambda: _dtw_distance(X, Y, -1.0), repeats=15, inner=10)
    api = median_time(lambda: fwmg.dtw_distance(X, Y), repeats=15, inner=10)
    grad = median_time(lambda: fwmg.dtw_distance_and_gradient(X, Y), repeats=7, inner=5)
    banded = median_time(lambda: fwmg.dtw_distance(X, Y, band=50), repeats=15, inner=10)
    reference = None
    try:
        from dtaidistance import dtw_ndim

        reference = median_time(lambda: dtw_ndim.distance_fast(X, Y), repeats=15, inner=10)
    except ImportError:
        pass
    rows.append(("fwmg.dtw_distance (numba kernel)", ours, _ratio(ours, reference)))
    rows.append(("fwmg.dtw_distance (API, with checks)", api, _ratio(api, reference)))
    rows.append(("fwmg.dtw_distance_and_gradient", grad, _ratio(grad, reference)))
    rows.append(("fwmg.dtw_distance band=50", banded, _ratio(banded, reference)))
    if reference is not None:
        rows.append(("dtaidistance dtw_ndim.distance_fast (C)", reference, "1.00x"))
    try:
        import dtw as dtw_python

        def run_dtw_python() -> float:
            return float(
                dtw_python.dtw(
                    X, Y, dist_method="euclidean", step_pattern=dtw_python.symmetric2
                ).normalizedDistance
            )

        slow = median_time(run_dtw_python, repeats=5)
        assert abs(run_dtw_python() - fwmg.dtw_distance(X, Y)) < 1e-9
        rows.append(("dtw-python normalizedDistance", slow, _ratio(slow, reference)))
    except ImportError:
        pass
    return rows


def _ratio(value: float, reference: float | None) -> str:
    return "-" if reference is None else f"{value / reference:.2f}x"


def bench_fit_paper_size() -> tuple[float, fwmg.FitDiagnostics]:
    demos = fwmg.make_synthetic_demos(2, np.random.default_rng(0), n_points=110)
    times = []
    model = fwmg.FrameWeightedGenerator()
    for _ in range(5):
        start = time.perf_counter()
        model = fwmg.FrameWeightedGenerator().fit(demos)
        times.append(time.perf_counter() - start)
    assert model.diagnostics is not None
    return statistics.median(times), model.diagnostics


def bench_fit_grid(grid_t: tuple[int, ...]) -> dict[tuple[int, int], str]:
    """Fit times; once the budget is spent, the rest is estimated (marked ``~``) as the
    median number of objective evaluations of the measured fits times one measured
    objective-and-gradient evaluation."""
    cells: dict[tuple[int, int], str] = {}
    evaluations: list[int] = []
    spent = 0.0
    # Cheapest first (cost ~ pairs x cells), so the budget goes to as many cells as possible.
    order = sorted(
        ((M, T) for T in grid_t for M in GRID_M), key=lambda c: c[0] * (c[0] - 1) * c[1] ** 2
    )
    for M, T in order:
        demos = fwmg.make_synthetic_demos(M, np.random.default_rng(M * 1000 + T), n_points=T)
        if spent > GRID_BUDGET_S:
            objective = fwmg.PairwiseObjective(demos)
            per_evaluation = median_time(
                lambda o=objective: o.value_and_gradient(np.zeros(o.n_basis)), 1
            )
            estimate = per_evaluation * statistics.median(evaluations)
            cells[(M, T)] = f"~{estimate:.0f} s (est.)"
            continue
        start = time.perf_counter()
        model = fwmg.FrameWeightedGenerator().fit(demos)
        elapsed = time.perf_counter() - start
        spent += elapsed
        assert model.diagnostics is not None
        evaluations.append(model.diagnostics.n_evaluations)
        cells[(M, T)] = f"{elapsed:.2f} s ({model.diagnostics.iterations} it)"
    return cells


def bench_generate() -> list[tuple[str, float]]:
    demos = fwmg.make_synthetic_demos(3, np.random.default_rng(2), n_points=500)
    model = fwmg.FrameWeightedGenerator().fit(demos[:2])
    frames = demos[2].frames
    rows = []
    for mode in ("slerp", "frame-weighted", None):
        t = median_time(
            lambda mode=mode: model.generate(frames, orientation=mode), repeats=15, inner=20
        )
        rows.append((f"generate T=500, orientation={mode}", t))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the T = 1000 fits")
    args = parser.parse_args()
    started = time.perf_counter()
    warm_up()

    print("DTW, two 3-D series of 500 points (median)")
    print(f"  {'implementation':<42}{'time':>10}{'vs C':>9}")
    for name, t, ratio in bench_dtw():
        print(f"  {name:<42}{t * 1e3:>8.2f} ms{ratio:>9}")

    t_fit, diag = bench_fit_paper_size()
    print()
    print("Fit, 2 synthetic demos of 110 points (median of 5)")
    print(
        f"  {t_fit:.3f} s, {diag.iterations} SLSQP iterations, {diag.n_evaluations} evaluations, "
        f"objective {diag.objective:.2e} m, success={diag.success}"
    )

    grid_t = GRID_T[:-1] if args.quick else GRID_T
    cells = bench_fit_grid(grid_t)
    print()
    print("Fit time by number of demos M (rows) and points per demo T (columns)")
    print("  " + f"{'M':>4}" + "".join(f"{'T=' + str(T):>18}" for T in grid_t))
    for M in GRID_M:
        print("  " + f"{M:>4}" + "".join(f"{cells[(M, T)]:>18}" for T in grid_t))

    print()
    print("Generate (median)")
    for name, t in bench_generate():
        print(f"  {name:<42}{t * 1e3:>8.3f} ms")
    print()
    print(f"total {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
