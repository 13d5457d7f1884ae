"""TP-GMM speed, and the baselines' errors on the synthetic task.

1. Speed: fit (6 components, 9 demos x 200 points x 2 frames) and generate. Targets (issue 3):
   fit <= 0.5 s, generate <= 10 ms.
2. J_DTW (mean normalised DTW to the ground truth) of every registered method, the paper's
   protocol (2 training demos, 4 validation demos, several data seeds), on two tasks:
   - ``synthetic``: ``fwmg.synthetic`` (built to be exactly consistent with the frame-weighted
     transformation, so ``fwmg`` is exact there by construction);
   - ``blend``: defined here, not built for any method: the motion is a sigmoid blend of a
     lift held in frame 1 and an approach held in frame 2, with frame 2 moved and tilted at
     random (so no ``f2`` reproduces it exactly).
   The augmented TP-GMM draws its situations from each task's own sampler.

Run: ``.venv/bin/python benchmarks/bench_tpgmm.py``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from fwmg import TPGMM, Demonstration, Frame, dtw_distance, make_method, method_names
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
    for task, (make_demos, sampler) in TASKS.items():
        print()
        errors_table(task, make_demos, sampler)


def blend_situation(rng: np.random.Generator) -> list[Frame]:
    """Frame 1 on the table (yaw +-1 rad), frame 2 ~0.6 m away, +-0.2 m, tilted +-0.5 rad."""
    source = Frame(
        Rotation.from_euler("z", rng.uniform(-1, 1)).as_matrix(),
        [*rng.uniform(-0.2, 0.2, 2), 0.0],
    )
    target = Frame(
        Rotation.from_euler("xyz", rng.uniform(-0.5, 0.5, 3)).as_matrix(),
        np.array([0.6, 0.0, 0.2]) + rng.uniform(-0.2, 0.2, 3),
    )
    return [source, target]


def make_blend_demos(n: int, rng: np.random.Generator, n_points: int = 110) -> list[Demonstration]:
    """``n`` demos: a lift held in frame 1 blended (sigmoid in time) into an approach in frame 2."""
    d = np.linspace(0.0, 1.0, n_points)
    w = 1.0 / (1.0 + np.exp(-12.0 * (d - 0.5)))
    demos = []
    for _ in range(n):
        frames = blend_situation(rng)
        lift = frames[0].to_world(np.c_[0.1 * d, 0.02 * d, 0.3 * np.sin(np.pi * d)])
        approach = frames[1].to_world(np.c_[-0.15 * (1 - d), 0.0 * d, 0.1 * (1 - d)])
        demos.append(Demonstration((1 - w)[:, None] * lift + w[:, None] * approach, frames))
    return demos


TASKS: dict[str, tuple[Callable[[int, np.random.Generator], list[Demonstration]], Any]] = {
    "synthetic": (make_synthetic_demos, sample_situation),
    "blend": (make_blend_demos, blend_situation),
}


def errors_table(
    task: str,
    make_demos: Callable[[int, np.random.Generator], list[Demonstration]],
    sampler: Callable[[np.random.Generator], list[Frame]],
    seeds: range = range(10),
    n_train: int = 2,
    n_validation: int = 4,
) -> None:
    """Mean training / validation J_DTW per method over data ``seeds``."""
    variants: list[tuple[str, str, dict[str, Any]]] = [(n, n, {}) for n in method_names()]
    variants += [
        ("tpgmm reproduction=per-frame", "tpgmm", {"reproduction": "per-frame"}),
        ("tpgmm-augmented, perturbation sampler", "tpgmm-augmented", {"situation_sampler": None}),
    ]
    training: dict[str, list[float]] = {label: [] for label, _, _ in variants}
    validation: dict[str, list[float]] = {label: [] for label, _, _ in variants}
    for seed in seeds:
        demos = make_demos(n_train + n_validation, np.random.default_rng(seed))
        train, held_out = demos[:n_train], demos[n_train:]
        for label, name, extra in variants:
            overrides = dict(extra)
            if name == "tpgmm-augmented":
                overrides = {"situation_sampler": sampler, "seed": seed, **overrides}
            method = make_method(name, **overrides).fit(train)
            for errors, subset in ((training[label], train), (validation[label], held_out)):
                errors.append(
                    float(
                        np.mean(
                            [
                                dtw_distance(d.positions, method.generate(d.frames).positions)
                                for d in subset
                            ]
                        )
                    )
                )
    reference = float(np.mean(validation["tpgmm"]))
    print(
        f"J_DTW on the {task} task: {n_train} training / {n_validation} validation demos, "
        f"mean (min-max) over {len(seeds)} data seeds; % of TP-GMM's validation error"
    )
    print("| method | training | validation | validation % of TP-GMM |")
    print("|---|---|---|---|")
    for label, _, _ in variants:
        t, v = np.array(training[label]), np.array(validation[label])
        print(
            f"| {label} | {t.mean():.3g} ({t.min():.3g}-{t.max():.3g}) | "
            f"{v.mean():.3g} ({v.min():.3g}-{v.max():.3g}) | {100 * v.mean() / reference:.0f}% |"
        )


if __name__ == "__main__":
    main()
