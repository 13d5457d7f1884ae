"""Example videos of ``fwmg paper``: one successful and one failed trial per method (MP4).

The trials are re-run from their specs (deterministic) with rendering on, at a low resolution
so that this stays a small part of the run.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path

from experiments.protocol import SimPipeline, choose_spec_plan, situation_from_dict
from experiments.results import Row, trial_key
from experiments.runner import TrialSpec, fit_model

VIDEO_WIDTH = 320
VIDEO_HEIGHT = 240
VIDEO_FPS = 10


def render_spec(spec: TrialSpec, path: str) -> str:
    """Re-run trial ``spec`` with rendering; write the MP4 to ``path``. Runs in a worker."""
    from envs.plan import Plan
    from envs.render import DEFAULT_CAMERAS, render_trial

    pipeline = SimPipeline()
    motion, error, _ = fit_model(pipeline, spec.fit)
    if error is not None:
        raise RuntimeError(f"fitting {spec.fit.method} failed: {error}")
    situation = situation_from_dict(spec.situation_params)
    plan = Plan.from_trajectory(choose_spec_plan(motion, spec).trajectory)
    target = Path(path)
    result = render_trial(
        spec.task,
        situation,
        plan,
        target.parent,
        name=target.stem,
        width=VIDEO_WIDTH,
        height=VIDEO_HEIGHT,
        fps=VIDEO_FPS,
        cameras=tuple(DEFAULT_CAMERAS)[:1],
        n_key_frames=2,
    )
    video = Path(getattr(result, "video", target))
    return str(video)


def pick_examples(rows: Sequence[Row], task_order: Sequence[str] = ()) -> list[tuple[Row, str]]:
    """Per method, its first successful and first failed trial (rows sorted by key, tasks in
    ``task_order``), as (row, "success" | "failure")."""
    rank = {t: i for i, t in enumerate(task_order)}
    ordered = sorted(
        rows, key=lambda r: (rank.get(r["task"], len(rank)), r["method"], r["situation"])
    )
    picked: dict[tuple[str, str], Row] = {}
    for r in ordered:
        kind = "success" if r.get("success") else "failure"
        if r.get("reason") in ("exception", "fit_failed", "worker_error", "nan"):
            continue  # nothing to watch
        picked.setdefault((r["method"], kind), r)
    return [(picked[k], k[1]) for k in sorted(picked)]


def render_examples(
    out: Path,
    rows: Sequence[Row],
    specs: Sequence[TrialSpec],
    executor: Executor | None = None,
    task_order: Sequence[str] = (),
) -> list[Path]:
    """Render the examples into ``out/videos``; failures to render are reported, not raised."""
    by_key = {s.key: s for s in specs}
    jobs = []
    for row, kind in pick_examples(rows, task_order):
        spec = by_key.get(trial_key(row))
        if spec is None:
            continue
        name = f"{spec.task}_{spec.method}_{kind}_{spec.situation_set}{spec.situation:03d}.mp4"
        path = out / "videos" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        jobs.append((spec, path))
    if executor is None:
        futures = [(None, spec, path) for spec, path in jobs]
    else:
        futures = [
            (executor.submit(render_spec, spec, str(path)), spec, path) for spec, path in jobs
        ]
    done: list[Path] = []
    for fut, spec, path in futures:
        try:
            done.append(Path(fut.result() if fut is not None else render_spec(spec, str(path))))
        except Exception as exc:
            print(f"video {path.name} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
    return done
