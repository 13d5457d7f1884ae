"""Rebuild every table and figure of ``fwmg paper`` from the files in its output folder.

Reads only files: ``paper_config.json``, ``trials.jsonl`` and ``analysis/*`` (JSONL rows and
``.npz`` arrays) and the example videos in ``videos/``. Writes the tables (CSV + Markdown) and
figures (PNG) next to them, and ``summary.md`` that gathers them, with the videos by task.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments import plots
from experiments.results import ResultsStore, Row
from experiments.tables import read_rows, write_success_tables, write_table1
from fwmg.atomic_file import write_text_atomic

CONFIG_FILE = "paper_config.json"
TIMING_FILE = "paper_timing.json"

TABLE_FILES = ("table1.csv", "table1.md", "success.csv", "success.md")
FIGURE_FILES = (
    "fig5_relevance.png",
    "fig7a_error_vs_demos.png",
    "fig7b_error_vs_augmented.png",
    "fig8_success.png",
)


def figure6_file(task: str) -> str:
    return f"fig6_trajectories_{task}.png"


def expected_files(tasks: list[str]) -> list[str]:
    """Every table and figure file ``build_report`` writes for ``tasks``."""
    return [*TABLE_FILES, *FIGURE_FILES, *(figure6_file(t) for t in tasks), "summary.md"]


def _analysis_rows(out: Path, study: str) -> list[dict[str, Any]]:
    rows = []
    for p in sorted((out / "analysis").glob(f"*_{study}*.jsonl")):
        rows += read_rows(p)
    return rows


def videos_section(
    out: Path, tasks: list[str], methods: list[str], label: str, trials: Sequence[Row]
) -> list[str]:
    """Markdown lines listing, per task, each method's example videos and the contact sheet
    (files of ``out/videos`` written by :func:`experiments.videos.render_examples`): the
    examples that ``trials`` pick (:func:`experiments.videos.pick_examples`), not videos of
    earlier runs left in the folder."""
    from experiments.videos import MOVING_LABEL, contact_sheet_name, pick_examples, trial_video_name

    folder = out / "videos"
    picked = {
        trial_video_name(r["task"], r["method"], kind, r["situation_set"], r["situation"])
        for r, kind in pick_examples(trials, tasks)
    }
    lines = ["## Example videos (one success and one failure per method, by task)", ""]
    for task in tasks:
        lines += [f"### {task}", ""]
        sheet = out / contact_sheet_name(task)
        if sheet.exists():
            lines += [f"![{task} contact sheet]({sheet.name})", ""]
        found = False
        for m in methods:
            stem = f"{task}_{m.replace(':', '.')}"
            for kind in ("success", "failure"):
                for v in sorted(folder.glob(f"{stem}_{kind}_{label}*.mp4")):
                    if v.name not in picked:
                        continue
                    lines.append(f"- {m}, {kind}: [videos/{v.name}](videos/{v.name})")
                    found = True
        for v in sorted(folder.glob(f"{task}_*_{MOVING_LABEL}_*.mp4")):
            lines.append(
                f"- moving target, re-generated online: [videos/{v.name}](videos/{v.name})"
            )
            found = True
        if not found:
            lines.append("- (no videos: run `fwmg paper` without `--no-video`)")
        lines.append("")
    return lines


def build_report(out: str | Path) -> list[Path]:
    """Write the tables, figures and ``summary.md`` of a paper run; return the written paths."""
    out = Path(out)
    config = json.loads((out / CONFIG_FILE).read_text())
    tasks: list[str] = config["tasks"]
    methods: list[str] = config["methods"]
    label = config["situation_set"]
    written: list[Path] = []

    trials = [
        r
        for r in ResultsStore(out / "trials.jsonl").read()
        if r["situation_set"] == label
        and r["task"] in tasks
        and r["method"] in methods
        and r["seed"] == config["seed"]
        and r.get("variant", "") == config.get("variant", "")
        and r.get("code_revision", "") == config.get("code_revision", "")
    ]
    summaries = write_success_tables(trials, out, "success", tasks, methods)
    written += [out / "success.csv", out / "success.md"]
    written.append(plots.plot_success_bars(summaries, out / "fig8_success.png"))

    t1 = write_table1(_analysis_rows(out, "table1"), out, tasks)
    written += [out / "table1.csv", out / "table1.md"]

    relevance = [out / "analysis" / f"{t}_relevance.npz" for t in tasks]
    written.append(
        plots.plot_relevance([p for p in relevance if p.exists()], out / "fig5_relevance.png")
    )
    for t in tasks:
        npz = out / "analysis" / f"{t}_trajectories.npz"
        written.append(plots.plot_trajectories_3d(npz, out / figure6_file(t)))
    written.append(
        plots.plot_error_vs_demos(_analysis_rows(out, "n_demos"), out / "fig7a_error_vs_demos.png")
    )
    written.append(
        plots.plot_error_vs_augmented(
            _analysis_rows(out, "augmented"), out / "fig7b_error_vs_augmented.png"
        )
    )

    timing = json.loads((out / TIMING_FILE).read_text()) if (out / TIMING_FILE).exists() else {}
    lines = [
        "# fwmg paper: regenerated results",
        "",
        f"Tasks: {', '.join(tasks)}; methods: {', '.join(methods)}; situations: {label}; "
        f"seed {config['seed']}.",
    ]
    if timing:
        parts = ", ".join(
            f"{k.removesuffix('_s')} {v:.0f} s" for k, v in timing.items() if k.endswith("_s")
        )
        lines.append(f"Wall time of the last `fwmg paper` run: {parts}.")
    lines += [
        "",
        "## Table 1: J_DTW on the transport-and-place segment (percentage of TP-GMM)",
        "",
        (out / "table1.md").read_text(),
        "## Success rate (Wilson 95% interval)",
        "",
        (out / "success.md").read_text(),
        "## Figures",
        "",
        *(f"![{f}]({f})" for f in (*FIGURE_FILES, *(figure6_file(t) for t in tasks))),
        "",
    ]
    lines += videos_section(out, tasks, methods, label, trials)
    if not t1:
        lines.append("(Table 1 is empty: no analysis rows were found.)")
    written.append(write_text_atomic(out / "summary.md", "\n".join(lines) + "\n"))
    return written
