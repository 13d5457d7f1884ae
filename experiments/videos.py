"""Example videos of ``fwmg paper``: per task, one successful and one failed trial per method
(MP4) into ``videos/``, and a contact sheet per task (PNG next to the figures: a few frames of
each example, one row each).

The trials are re-run from their specs (deterministic) with rendering on, at a low resolution
so that this stays a small part of the run. A rerun keeps every video rendered from the same
inputs (the record beside it, :mod:`experiments.video_record`) and renders only the others.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any

from experiments.protocol import SimPipeline, choose_spec_plan
from experiments.results import Row, trial_key
from experiments.runner import TrialSpec, fit_model
from experiments.situations import situation_from_dict
from experiments.trial_pipeline import spec_replanner, spec_trial_config
from experiments.video_record import RenderedTrial, kept, video_identity, write_record

VIDEO_WIDTH = 320
VIDEO_HEIGHT = 240
VIDEO_FPS = 10


N_SHEET_FRAMES = 4
"""Frames of each example on a contact sheet: the start, two during the plan, the end."""


def render_spec(
    spec: TrialSpec,
    path: str,
    width: int = VIDEO_WIDTH,
    height: int = VIDEO_HEIGHT,
    fps: float = VIDEO_FPS,
    camera: str | None = None,
    n_key_frames: int = N_SHEET_FRAMES,
    progress: Callable[[float, float], None] | None = None,
    row: Row | None = None,
) -> RenderedTrial:
    """Re-run trial ``spec`` with rendering; write the MP4 to ``path`` and ``n_key_frames``
    PNG frames next to it. Runs in a worker.

    Args:
        camera: the filming camera (``envs.render.camera_names``; default the first of
            ``envs.render.DEFAULT_CAMERAS``).
        progress: ``envs.render.render_trial``'s (simulated time, expected end), in this
            process only.
        row: the trial's row, when it ran already: its plan choice is taken from it instead
            of checking the candidates again (``choose_spec_plan``; the same plan).
    """
    from envs.render import DEFAULT_CAMERAS, render_trial
    from envs.sim.plan import Plan

    pipeline = SimPipeline()
    motion, error, _ = fit_model(pipeline, spec.fit)
    if error is not None:
        raise RuntimeError(f"fitting {spec.fit.method} failed: {error}")
    situation = situation_from_dict(spec.situation_params)
    chosen = choose_spec_plan(motion, spec, row=row)
    plan = Plan.from_trajectory(chosen.trajectory)
    target = Path(path)
    result = render_trial(
        spec.task,
        situation,
        plan,
        target.parent,
        name=target.stem,
        width=width,
        height=height,
        fps=fps,
        cameras=(camera or DEFAULT_CAMERAS[0],),
        n_key_frames=n_key_frames,
        replanner=spec_replanner(motion, spec, chosen),
        config=spec_trial_config(spec),
        progress=progress,
    )
    return RenderedTrial(
        str(result.video),
        [str(f) for f in result.key_frames],
        bool(result.outcome.success),
        result.outcome.reason,
    )


MOVING_LABEL = "online-moving"
"""Kind in the file names of the moving-target examples (``fwmg paper``)."""

SKIPPED_REASONS = ("exception", "fit_failed", "worker_error", "nan")
"""Failure reasons with nothing to watch (the trial never moved the robot)."""


def pick_examples(rows: Sequence[Row], task_order: Sequence[str] = ()) -> list[tuple[Row, str]]:
    """Per task and method, its first successful and first failed trial (by situation), as
    (row, "success" | "failure"); tasks in ``task_order`` (others after), then methods sorted,
    success first."""
    rank = {t: i for i, t in enumerate(task_order)}
    ordered = sorted(
        rows, key=lambda r: (rank.get(r["task"], len(rank)), r["task"], r["method"], r["situation"])
    )
    picked: dict[tuple[str, str, str], Row] = {}
    for r in ordered:
        if r.get("reason") in SKIPPED_REASONS:
            continue
        kind = "success" if r.get("success") else "failure"
        picked.setdefault((r["task"], r["method"], kind), r)
    kinds = ("success", "failure")
    return [
        (picked[k], k[2])
        for k in sorted(
            picked, key=lambda k: (rank.get(k[0], len(rank)), k[0], k[1], kinds.index(k[2]))
        )
    ]


def video_name(spec: TrialSpec, kind: str) -> str:
    """File name of an example video: task, method (``:`` as ``.``), kind, trial."""
    return trial_video_name(spec.task, spec.method, kind, spec.situation_set, spec.situation)


def trial_video_name(task: str, method: str, kind: str, situation_set: str, index: int) -> str:
    """:func:`video_name` of a trial given by its fields (a row's ``task``, ``method``,
    ``situation_set`` and ``situation``)."""
    return f"{task}_{method.replace(':', '.')}_{kind}_{situation_set}{index:03d}.mp4"


def contact_sheet_name(task: str) -> str:
    """File name of a task's contact sheet, next to the paper's figures (not in ``videos/``)."""
    return f"contact_sheet_{task}.png"


def render_examples(
    out: Path,
    rows: Sequence[Row],
    specs: Sequence[TrialSpec],
    executor: Executor | None = None,
    task_order: Sequence[str] = (),
    extra: Sequence[tuple[TrialSpec, str]] = (),
) -> list[Path]:
    """Render the examples into ``out/videos`` and a contact sheet per task; failures to
    render are reported, not raised. Returns the written videos and sheets.

    ``extra``: more trials to film, with their label (e.g. a moving-target trial), after the
    examples picked from ``rows``.
    """
    from experiments.plots import plot_contact_sheet

    by_key = {s.key: s for s in specs}
    jobs: list[tuple[TrialSpec, str, Path, Row | None]] = []
    for row, kind in pick_examples(rows, task_order):
        spec = by_key.get(trial_key(row))
        if spec is None:
            continue
        path = out / "videos" / video_name(spec, kind)
        path.parent.mkdir(parents=True, exist_ok=True)
        jobs.append((spec, kind, path, row))
    for spec, label in extra:
        path = out / "videos" / video_name(spec, label)
        path.parent.mkdir(parents=True, exist_ok=True)
        jobs.append((spec, label, path, None))
    # A video rendered before from the same inputs is kept (experiments.video_record); the
    # others are rendered, in the pool when there is one.
    Job = RenderedTrial | Future[RenderedTrial] | None
    pending: list[tuple[TrialSpec, str, Path, Row | None, dict[str, Any], Job]] = []
    for spec, kind, path, shown in jobs:
        identity = video_identity(spec, kind, shown)
        job: Job = kept(path, identity)
        if job is None and executor is not None:
            job = executor.submit(render_spec, spec, str(path), row=shown)
        pending.append((spec, kind, path, shown, identity, job))
    done: list[Path] = []
    sheets: dict[str, list[tuple[str, list[str]]]] = {}
    for spec, kind, path, shown, identity, job in pending:
        try:
            if isinstance(job, RenderedTrial):
                rendered = job
            else:
                rendered = (
                    job.result() if job is not None else render_spec(spec, str(path), row=shown)
                )
                write_record(path, identity, rendered)
        except Exception as exc:
            print(f"video {path.name} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            continue
        done.append(Path(rendered.video))
        label = (
            f"{spec.method} online, moving target"
            if kind == MOVING_LABEL
            else f"{spec.method} {kind}"
        )
        sheets.setdefault(spec.task, []).append((label, rendered.key_frames))
    for task, examples in sheets.items():
        done.append(plot_contact_sheet(examples, out / contact_sheet_name(task), task))
    return done
