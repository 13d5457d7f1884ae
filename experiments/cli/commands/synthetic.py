"""``fwmg synthetic``: fit and generate on synthetic two-frame demos, print the errors.

Two demos are fitted; the rest are validation situations. Training error is the fit's
objective (the paper's: mean normalised DTW of every demo reproduced from the other ones),
validation error the DTW between each validation demo and the motion generated for its
situation. The true relevance is known (:func:`fwmg.synthetic_f2`), so the fitted one is
printed next to it.
"""

from __future__ import annotations

import argparse

from experiments.errors import UsageError

N_TRAIN = 2


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "synthetic",
        help="fit and generate on synthetic two-frame demos (no simulation; a quick check)",
        description="Make 2 + --n-validation synthetic two-frame demos whose true relevance is "
        "known (fwmg.synthetic_f2), fit the frame-weighted method on the first two, and print "
        "the fit's iterations and time, the training error (the fit's objective: the mean "
        "normalised DTW of each demo reproduced from the others), the validation error (DTW "
        "between each validation demo and the motion generated for its situation) and the "
        "fitted relevance f2(d) next to the true one. Needs neither MuJoCo nor demo files.",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the situations (default 0)")
    p.add_argument("--n-validation", type=int, default=4, help="validation situations (default 4)")
    p.add_argument("--n-points", type=int, default=110, help="points per demo (default 110)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    import fwmg

    if args.n_validation < 1:
        raise UsageError(f"--n-validation must be >= 1, got {args.n_validation}.")
    if args.n_points < 10:
        raise UsageError(f"--n-points must be >= 10, got {args.n_points}.")
    rng = np.random.default_rng(args.seed)
    demos = fwmg.make_synthetic_demos(N_TRAIN + args.n_validation, rng, n_points=args.n_points)
    train, validation = demos[:N_TRAIN], demos[N_TRAIN:]
    model = fwmg.FrameWeightedGenerator().fit(train)
    diag = model.diagnostics
    assert diag is not None
    errors = [
        fwmg.dtw_distance(demo.positions, model.generate(demo.frames).positions)
        for demo in validation
    ]
    print(
        f"fwmg synthetic: seed {args.seed}, {N_TRAIN} training + {len(validation)} validation "
        f"demos of {args.n_points} points"
    )
    print(
        f"fit: {diag.iterations} SLSQP iterations, {diag.time_s:.3f} s, "
        f"success={diag.success} ({diag.message})"
    )
    print()
    print(f"{'set':<12}{'J_DTW mean [m]':>16}{'max [m]':>12}")
    print(f"{'training':<12}{diag.objective:>16.2e}{'':>12}")
    print(f"{'validation':<12}{np.mean(errors):>16.2e}{np.max(errors):>12.2e}")
    print()
    d = np.linspace(0.0, 1.0, 6)
    fitted = model.f2_relevance(d)
    true = fwmg.synthetic_f2(d)
    print(f"{'d':>6}{'f2 fitted':>12}{'f2 true':>12}{'error':>10}")
    for row in zip(d, fitted, true):
        print(f"{row[0]:>6.1f}{row[1]:>12.4f}{row[2]:>12.4f}{row[1] - row[2]:>+10.4f}")
    return 0
