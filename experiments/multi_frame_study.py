"""Whole-demo and orientation tables for K-frame generation (issue 16), from demo files only.

No simulation: every number is computed between generated motions and recorded demos.

- **Whole demos** (:func:`whole_demo_table`): J_DTW over the whole demonstration (reach and
  transport) for the segmented ``fwmg`` (two-frame segments, joined), ``fwmg-direct`` (one model,
  frames start, source, target) and TP-GMM with the same three frames on the whole demos.
  Training error is leave-one-out: each training demo's situation generated from the other
  demo (the fit's objective for the frame-weighted models); TP-GMM, which has no reference,
  generates in the training situation from the model fitted on both.
- **Orientation** (:func:`orientation_table`): for every orientation rule of
  ``experiments.plan_options``, the validation orientation error (degrees, mean geodesic angle
  under the DTW alignment of the positions, ``fwmg.aligned_orientation_error``) of the segmented
  ``fwmg`` plan, beside its J_DTW.
- **Base as a frame** (:func:`base_frame_table`): on ``base-avoiding`` demos, the model with the
  robot base (world frame at the right arm's base) as an extra frame against the one without,
  on the transport segment and on whole demos.

Run: ``python -m experiments.multi_frame_study --demos D --task T [--base-demos D2]``, where
``D/T/{train,validation}`` hold the demo files of ``fwmg record``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import fwmg
from experiments.demos import dataset_files, load_demonstrations
from experiments.motion import WHOLE_DEMO_METHODS, FittedMotion, jdtw, segment_factories
from experiments.orientations import with_orientations
from experiments.plan_choice import plan_candidates
from experiments.plan_options import ORIENTATION_RULES
from experiments.segments import SEGMENT_FRAMES, transport_segment
from experiments.trial_spec import FitSpec
from fwmg import Demonstration, Frame, Trajectory


def _fit(method: str, demos: list[Demonstration], task: str) -> FittedMotion:
    spec = FitSpec(task=task, method=method, demos=(), seed=0)
    if method in WHOLE_DEMO_METHODS:
        return FittedMotion(spec, fwmg.make_method(method).fit(demos), demos)
    factories = segment_factories(method, task, 0, {})
    model = fwmg.Segmented(factories, segment_frames=SEGMENT_FRAMES).fit(demos)
    return FittedMotion(spec, model, demos)


def _plan(motion: FittedMotion, frames: Sequence[Frame], reference: int | None) -> Trajectory:
    """Positions (and gripper) of the plan, without orientations or the release hold."""
    rng = np.random.default_rng(0)
    candidates = plan_candidates(motion, frames)
    if candidates[0].segments is None:
        return motion.model.generate(list(frames), rng=rng)
    refs = (
        candidates[0].segments if reference is None else (reference,) * len(candidates[0].segments)
    )
    return motion.model.generate(list(frames), rng=rng, references=list(refs))


def whole_demo_table(
    task: str, train: list[Demonstration], validation: list[Demonstration]
) -> list[dict]:
    rows = []
    for method in ("fwmg", "fwmg-direct"):
        start = time.perf_counter()
        motion = _fit(method, train, task)
        fit_s = time.perf_counter() - start
        training = [
            jdtw(demo.positions, _plan(motion, demo.frames, 1 - i).positions)
            for i, demo in enumerate(train)
        ]
        val = [jdtw(d.positions, _plan(motion, d.frames, None).positions) for d in validation]
        rows.append(_row(task, method, training, val, fit_s))
    start = time.perf_counter()
    tpgmm = fwmg.TPGMM(n_frames=3).fit(train)
    fit_s = time.perf_counter() - start
    training = [jdtw(d.positions, tpgmm.generate(d.frames).positions) for d in train]
    val = [jdtw(d.positions, tpgmm.generate(d.frames).positions) for d in validation]
    rows.append(_row(task, "tpgmm (3 frames, whole)", training, val, fit_s))
    return rows


def _row(task: str, method: str, training: list[float], val: list[float], fit_s: float) -> dict:
    return {
        "task": task,
        "method": method,
        "training": float(np.mean(training)),
        "validation": float(np.mean(val)),
        "validation_max": float(np.max(val)),
        "fit_s": fit_s,
    }


def orientation_table(
    task: str, train: list[Demonstration], validation: list[Demonstration], method: str = "fwmg"
) -> list[dict]:
    motion = _fit(method, train, task)
    rows = []
    for rule in ORIENTATION_RULES:
        errors, jd = [], []
        for demo in validation:
            assert demo.orientations is not None
            frames = list(demo.frames)
            candidate = plan_candidates(motion, frames)[0]
            traj = _plan(motion, frames, None)
            learned = motion.learned_orientations() if rule == "learned" else None
            traj = with_orientations(
                traj, frames, motion.demo_segments(), rule, candidate.orientation, learned
            )
            assert traj.orientations is not None
            errors.append(
                fwmg.aligned_orientation_error(
                    demo.positions, demo.orientations, traj.positions, traj.orientations
                )
            )
            jd.append(jdtw(demo.positions, traj.positions))
        rows.append(
            {
                "task": task,
                "method": method,
                "orientation": rule,
                "jdtw_validation": float(np.mean(jd)),
                "orientation_error_deg": float(np.mean(errors)),
                "orientation_error_max_deg": float(np.max(errors)),
            }
        )
    return rows


BASE_FRAME = Frame.identity()
"""The right arm's base: the world frame (docs/design.md section 3)."""


def _with_base(demo: Demonstration) -> Demonstration:
    return Demonstration(
        positions=demo.positions,
        frames=[*demo.frames, BASE_FRAME],
        orientations=demo.orientations,
        gripper=demo.gripper,
        time=demo.time,
        metadata=demo.metadata,
    )


def base_frame_table(
    task: str, train: list[Demonstration], validation: list[Demonstration]
) -> list[dict]:
    rows = []
    for part, pick in (("transport", transport_segment), ("whole", lambda d: d)):
        tr = [pick(d) for d in train]
        va = [pick(d) for d in validation]
        for label, tr_k, va_k in (
            ("without base", tr, va),
            ("with base frame", [_with_base(d) for d in tr], [_with_base(d) for d in va]),
        ):
            model = fwmg.FrameWeightedGenerator(orientation=None).fit(tr_k)
            assert model.diagnostics is not None
            val = [jdtw(d.positions, model.generate(d.frames).positions) for d in va_k]
            rows.append(
                {
                    "task": task,
                    "part": part,
                    "model": f"{label} (K={tr_k[0].n_frames})",
                    "training_loo": model.diagnostics.objective,
                    "validation": float(np.mean(val)),
                    "fit_s": model.diagnostics.time_s,
                }
            )
    return rows


def markdown(rows: list[dict]) -> str:
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        cells = [f"{v:.4f}" if isinstance(v, float) else str(v) for v in r.values()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _load(folder: Path) -> list[Demonstration]:
    return load_demonstrations(dataset_files(folder))


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    p.add_argument("--demos", required=True, help="folder with <task>/{train,validation}/")
    p.add_argument("--task", action="append", required=True, help="task (repeatable)")
    p.add_argument("--base-demos", default=None, help="the same for base-avoiding demos")
    args = p.parse_args(argv)
    whole, orient, base = [], [], []
    for task in args.task:
        train = _load(Path(args.demos) / task / "train")
        validation = _load(Path(args.demos) / task / "validation")
        whole += whole_demo_table(task, train, validation)
        orient += orientation_table(task, train, validation)
        if args.base_demos:
            tr_b = _load(Path(args.base_demos) / task / "train")
            va_b = _load(Path(args.base_demos) / task / "validation")
            base += base_frame_table(task, tr_b, va_b)
    print("## Whole demos: J_DTW [m]\n\n" + markdown(whole) + "\n")
    print("## Orientation rules (segmented fwmg plans, validation)\n\n" + markdown(orient) + "\n")
    if base:
        print("## Base as a frame (base-avoiding demos)\n\n" + markdown(base) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
