"""The authors' protocol on their real flower-in-vase demonstrations (``fwmg realdata``).

``--framogen DIR`` is a local clone of github.com/Reichenbar/FraMoGen (the data is the
authors' and is not shipped; :mod:`fwmg.framogen` loads it). Fitted on static_5 and static_8,
evaluated on static_11 ... static_14, J_DTW (normalised DTW, metres) on the right TCP path:

* training, the paper's definition (leave-one-out): each training demo generated from the
  other one in its own situation; TP-GMM, which has no reference, reproduces each training
  situation (as Table 1 does);
* training under the reference rule: each training situation generated with the row's
  reference (the authors' definition is the rule ``first``: demo 0 serves both trials);
* validation: each validation situation generated with the row's reference.

Reference rules of the frame-weighted method: ``nearest`` (the training demo whose frame 2,
seen from frame 1, is nearest: ``FrameWeightedGenerator.select_reference``), ``first`` (the
authors'), each index, and the mean over the indices. The augmented TP-GMM draws its 7
extra situations from ``fwmg.perturbation_sampler`` around the training situations, seeded by
``--seed``. The authors' figures on this protocol are printed next to ours.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np

import fwmg

if TYPE_CHECKING:
    from fwmg import Demonstration, Frame, Trajectory

ANCHORS = {
    "fwmg first training": 0.0107,
    "fwmg first validation": 0.0196,
    "fixed-f2-0 first validation": 0.0552,
    "fixed-f2-1 first validation": 0.168,
}
"""The authors' code on this protocol (its training error is the ``first`` rule's)."""

AUTHORS_F2 = {0.2: 0.00, 0.4: 0.19, 0.6: 0.62, 0.8: 0.95, 1.0: 0.97}
"""The authors' fitted f2 at these progress values."""

F2_PROGRESS = tuple(round(0.1 * i, 1) for i in range(11))

Generate = Callable[[Sequence["Frame"], int], "Trajectory"]
"""``generate(frames, index)``: a method's motion for a situation, the ``index``-th trial."""


def _errors(generate: Generate, demos: Sequence[Demonstration], offset: int = 0) -> list[float]:
    return [
        fwmg.dtw_distance(demo.positions, generate(demo.frames, offset + i).positions)
        for i, demo in enumerate(demos)
    ]


def _row(
    method: str,
    reference: str,
    training: list[float],
    training_rule: list[float] | None,
    validation: list[float],
) -> dict[str, Any]:
    def mean(values: list[float] | None) -> float | None:
        return None if values is None else float(np.mean(values))

    anchor = ANCHORS.get(f"{method} {reference} validation")
    return {
        "method": method,
        "reference": reference,
        "training": mean(training),
        "training_reference_rule": mean(training_rule),
        "validation": mean(validation),
        "validation_per_demo": validation,
        "authors_training": ANCHORS.get(f"{method} {reference} training"),
        "authors_validation": anchor,
    }


def _reference_rows(
    name: str, model: Any, train: list[Demonstration], val: list[Demonstration], full: bool
) -> list[dict[str, Any]]:
    """Rows of a frame-weighted ``model`` under the rules ``nearest`` and ``first`` (``full``:
    also each index and the mean over the indices)."""

    def with_reference(rule: Callable[[Sequence[Frame]], int]) -> Generate:
        return lambda frames, _i: model.generate(frames, reference=rule(frames))

    leave_one_out = [
        fwmg.dtw_distance(d.positions, model.generate(d.frames, reference=1 - i).positions)
        for i, d in enumerate(train)
    ]
    rules: list[tuple[str, Callable[[Sequence[Frame]], int]]] = [
        ("nearest", model.select_reference),
        ("first", lambda frames: 0),
    ]
    if full:
        rules += [(str(k), _fixed_reference(k)) for k in range(len(train))]
    rows = [
        _row(
            name,
            label,
            leave_one_out,
            _errors(with_reference(rule), train),
            _errors(with_reference(rule), val),
        )
        for label, rule in rules
    ]
    if full:
        per_index = [r for r in rows if r["reference"].isdigit()]
        validation = np.mean([r["validation_per_demo"] for r in per_index], axis=0)
        rows.append(
            {
                **_row(name, "mean", leave_one_out, None, validation.tolist()),
                "training_reference_rule": float(
                    np.mean([r["training_reference_rule"] for r in per_index])
                ),
            }
        )
    return rows


def _fixed_reference(k: int) -> Callable[[Sequence[Frame]], int]:
    """The reference rule that always picks training demo ``k``."""

    def rule(frames: Sequence[Frame]) -> int:
        return k

    return rule


def _tpgmm_row(
    name: str, model: Any, train: list[Demonstration], val: list[Demonstration], seed: int
) -> dict[str, Any]:
    def generate(frames: Sequence[Frame], i: int) -> Trajectory:
        return model.generate(list(frames), rng=np.random.default_rng([seed, i]))

    reproduction = _errors(generate, train)
    return _row(name, "-", reproduction, reproduction, _errors(generate, val, len(train)))


def evaluate(train: list[Demonstration], val: list[Demonstration], seed: int) -> dict[str, Any]:
    """Every figure ``fwmg realdata`` prints, as a JSON-serialisable dict."""
    from fwmg.framogen import TRAINING_DEMOS, VALIDATION_DEMOS

    start = time.perf_counter()
    # make_method returns the Method protocol; "fwmg" is the frame-weighted generator, whose
    # diagnostics fit sets.
    model = cast(fwmg.FrameWeightedGenerator, fwmg.make_method("fwmg").fit(train))
    fit_s = time.perf_counter() - start
    diagnostics = cast(fwmg.FitDiagnostics, model.diagnostics)
    rows = _reference_rows("fwmg", model, train, val, full=True)
    tpgmm = fwmg.make_method("tpgmm").fit(train)
    rows.append(_tpgmm_row("tpgmm", tpgmm, train, val, seed))
    augmented = fwmg.make_method(
        "tpgmm-augmented", situation_sampler=fwmg.perturbation_sampler(train), seed=seed
    ).fit(train)
    rows.append(_tpgmm_row("tpgmm-augmented", augmented, train, val, seed))
    for ablation in ("fixed-f2-0", "fixed-f2-1"):
        fixed = fwmg.make_method(ablation).fit(train)
        rows += _reference_rows(ablation, fixed, train, val, full=False)
    d = np.asarray(F2_PROGRESS)
    return {
        "protocol": {
            "training": [f"static_{k}" for k in TRAINING_DEMOS],
            "validation": [f"static_{k}" for k in VALIDATION_DEMOS],
            "points": {
                "training": [len(x.positions) for x in train],
                "validation": [len(x.positions) for x in val],
            },
            "seed": seed,
        },
        "rows": rows,
        "f2": {
            "d": d.tolist(),
            "fitted": np.asarray(model.f2_relevance(d)).tolist(),
            "authors": {str(k): v for k, v in AUTHORS_F2.items()},
        },
        "fit": {
            "time_s": fit_s,
            "objective": diagnostics.objective,
            "iterations": diagnostics.iterations,
            "success": diagnostics.success,
        },
    }


def _cell(value: float | None, width: int = 11) -> str:
    return f"{'-' if value is None else f'{value:.4f}':>{width}}"


def format_table(result: dict[str, Any]) -> str:
    protocol = result["protocol"]
    lines = [
        "fwmg realdata: the authors' flower-in-vase demos (FraMoGen), J_DTW [m] on the right TCP",
        f"training {', '.join(protocol['training'])} ({protocol['points']['training']} points), "
        f"validation {', '.join(protocol['validation'])} ({protocol['points']['validation']})",
        "",
        f"{'method':<17}{'reference':<11}{'train LOO':>11}{'train ref':>11}{'validation':>11}"
        f"{'authors tr':>11}{'authors val':>12}",
    ]
    for r in result["rows"]:
        lines.append(
            f"{r['method']:<17}{r['reference']:<11}{_cell(r['training'])}"
            f"{_cell(r['training_reference_rule'])}{_cell(r['validation'])}"
            f"{_cell(r['authors_training'])}{_cell(r['authors_validation'], 12)}"
        )
    fit = result["fit"]
    lines += [
        "",
        "train LOO: each training demo from the other (the paper's); train ref: from the row's",
        "reference (the authors' training error is fwmg's 'first' row); TP-GMM: reproduction.",
        "",
        f"fit: {fit['time_s']:.3f} s, {fit['iterations']} SLSQP iterations, objective "
        f"{fit['objective']:.4f}, success={fit['success']}",
        "",
        f"{'d':>5}{'f2 fitted':>11}{'authors':>9}",
    ]
    f2 = result["f2"]
    for d, value in zip(f2["d"], f2["fitted"]):
        authors = f2["authors"].get(str(d))
        lines.append(f"{d:>5.1f}{value:>11.3f}{'' if authors is None else f'{authors:.2f}':>9}")
    return "\n".join(lines)
