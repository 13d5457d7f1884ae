"""Figures built from result files only (Matplotlib, Agg backend, PNG).

Each function reads the files a runner wrote (JSONL rows, ``.npz`` arrays) and writes one PNG
atomically. Nothing here fits a model or runs a trial.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from experiments.results import Row
from experiments.success_tables import PAPER_SUCCESS, SuccessSummary
from experiments.table_format import ordered
from fwmg.atomic_file import write_atomic


def reference_f2(task: str) -> tuple[tuple[float, float], ...] | None:
    """The task's published f2 curve to draw beside ours (its module's ``REFERENCE_F2``), or
    None (no such curve, or not a registered task)."""
    import envs

    return envs.get_task(task).reference_f2 if task in envs.task_names() else None


METHOD_LABELS = {
    "fwmg": "frame-weighted",
    "tpgmm-augmented": "augmented TP-GMM",
    "tpgmm": "TP-GMM",
    "fixed-f2-0": "f2 = 0",
    "fixed-f2-1": "f2 = 1",
    "linear-f2": "linear f2",
    "switch-f2": "switch f2",
    "dmp": "DMP",
}

METHOD_ORDER = tuple(METHOD_LABELS)

DPI = 100


def label(method: str) -> str:
    return METHOD_LABELS.get(method, method)


def save_figure(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Save ``fig`` as PNG atomically and close it."""
    try:
        return write_atomic(path, lambda f: fig.savefig(f, dpi=DPI, format="png"))
    finally:
        plt.close(fig)


def plot_success_bars(
    summaries: Sequence[SuccessSummary], path: str | os.PathLike[str], title: str = ""
) -> Path:
    """Success rate per method, grouped by task, with Wilson 95% error bars (paper Fig. 8)."""
    tasks = ordered({s.task for s in summaries}, ())
    methods = ordered({s.method for s in summaries}, METHOD_ORDER)
    by = {(s.task, s.method): s for s in summaries}
    fig, ax = plt.subplots(figsize=(min(12.0, max(6.0, 0.7 * len(methods) * len(tasks))), 4.0))
    width = 0.8 / max(1, len(methods))
    cmap = plt.get_cmap("tab10")
    x = np.arange(len(tasks))
    for j, m in enumerate(methods):
        rates, lo, hi = [], [], []
        for t in tasks:
            s = by.get((t, m))
            rates.append(100 * s.rate if s else 0.0)
            lo.append(100 * (s.rate - s.low) if s else 0.0)
            hi.append(100 * (s.high - s.rate) if s else 0.0)
        pos = x - 0.4 + width * (j + 0.5)
        ax.bar(pos, rates, width, yerr=[lo, hi], capsize=3, label=label(m), color=cmap(j % 10))
        for i, t in enumerate(tasks):
            s = by.get((t, m))
            paper = s.paper_rate if s is not None else PAPER_SUCCESS.get((t, m))
            if paper is not None:
                ax.plot([pos[i] - width / 2, pos[i] + width / 2], [100 * paper] * 2, "k--", lw=1.5)
    ax.set_xticks(x, [t.replace("_", " ") for t in tasks])
    ax.set_ylabel("success rate [%] (Wilson 95% CI)")
    ax.set_ylim(0, 105)
    ax.set_title(title or "Success rate over random situations (dashed: paper)")
    ax.legend(fontsize=8, ncol=2, loc="upper right")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_relevance(
    npz_paths: Sequence[str | os.PathLike[str]], path: str | os.PathLike[str]
) -> Path:
    """Fitted relevance weight f2(d) with the RBFs it is built from, one panel per task
    (paper Fig. 5).

    Each ``.npz`` holds ``task`` (str), ``d`` (K,), ``f2`` (K,), ``phi`` (K, Q), ``w`` (Q,).
    """
    fig, axes = plt.subplots(1, len(npz_paths), figsize=(5.0 * len(npz_paths), 3.6), squeeze=False)
    for ax, p in zip(axes[0], npz_paths):
        data = np.load(p, allow_pickle=False)
        d, f2, phi, w = data["d"], data["f2"], data["phi"], data["w"]
        for q in range(phi.shape[1]):
            ax.plot(d, phi[:, q], color="0.7", lw=0.8, label="RBFs Φ_q(d)" if q == 0 else None)
        ax.plot(d, f2, "C0", lw=2.2, label="f2(d) = Φ(d)ᵀw (frame 2)")
        ax.plot(d, 1 - f2, "C1", lw=1.2, ls="--", label="1 - f2(d) (frame 1)")
        reference = reference_f2(str(data["task"]))
        if reference is not None:
            ref = np.array(reference)
            ax.plot(ref[:, 0], ref[:, 1], "kx", ms=8, label="authors' code, real data")
        ax.text(0.02, 1.05, f"max |w_q| = {np.max(np.abs(w)):.3g}", fontsize=7)
        ax.set_ylim(-0.1, 1.12)
        ax.set_xlabel("progress index d")
        ax.set_ylabel("relevance weight")
        ax.set_title(f"{data['task']!s}: {phi.shape[1]} RBFs")
        ax.set_xlim(0, 1)
        ax.legend(fontsize=7, loc="center right")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_trajectories_3d(npz_path: str | os.PathLike[str], path: str | os.PathLike[str]) -> Path:
    """Generated transport trajectories against ground truth, 3-D, one panel per situation
    (paper Fig. 6).

    The ``.npz`` holds ``situations`` (S,) int, ``methods`` (M,) str, and for each situation
    index ``i``: ``gt_<i>`` (T, 3), ``<method>_<i>`` (T', 3), ``frames_<i>`` (F, 4, 4).
    """
    data = np.load(npz_path, allow_pickle=False)
    situations = [int(i) for i in data["situations"]]
    methods = [str(m) for m in data["methods"]]
    fig = plt.figure(figsize=(5.5 * len(situations), 4.8))
    for k, i in enumerate(situations):
        ax = fig.add_subplot(1, len(situations), k + 1, projection="3d")
        gt = data[f"gt_{i}"]
        ax.plot(gt[:, 0], gt[:, 1], gt[:, 2], "k-", lw=2.5, label="ground truth")
        for j, m in enumerate(methods):
            X = data[f"{m}_{i}"]
            ax.plot(X[:, 0], X[:, 1], X[:, 2], color=f"C{j}", lw=1.5, label=label(m))
        frames = data[f"frames_{i}"]
        for f, T in enumerate(frames):
            ax.scatter(*T[:3, 3], marker="s", s=40, color="k" if f == 0 else "r")
            for a, c in enumerate(("r", "g", "b")):
                tip = T[:3, 3] + 0.05 * T[:3, a]
                ax.plot(*np.stack([T[:3, 3], tip]).T, color=c, lw=1)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.set_title(f"{data['task']!s}, validation situation {i}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def _mean_by(rows: Iterable[Row], x_field: str) -> dict[tuple[str, str], dict[int, list[float]]]:
    """(task, method) -> x -> J_DTW values."""
    acc: dict[tuple[str, str], dict[int, list[float]]] = {}
    for r in rows:
        if r.get("dtw") is None:
            continue
        acc.setdefault((r["task"], r["method"]), {}).setdefault(int(r[x_field]), []).append(
            float(r["dtw"])
        )
    return acc


def _plot_curves(
    rows: Iterable[Row], x_field: str, xlabel: str, title: str, path: str | os.PathLike[str]
) -> Path:
    acc = _mean_by(rows, x_field)
    tasks = ordered({t for t, _ in acc}, ())
    fig, axes = plt.subplots(
        1, max(1, len(tasks)), figsize=(5.0 * max(1, len(tasks)), 3.6), squeeze=False
    )
    for ax, t in zip(axes[0], tasks):
        methods = ordered({m for tt, m in acc if tt == t}, METHOD_ORDER)
        for j, m in enumerate(methods):
            xs = sorted(acc[(t, m)])
            mean = np.array([np.mean(acc[(t, m)][x]) for x in xs])
            std = np.array([np.std(acc[(t, m)][x]) for x in xs])
            ax.plot(xs, mean, "o-", color=f"C{j}", label=label(m))
            ax.fill_between(xs, np.maximum(mean - std, 0), mean + std, color=f"C{j}", alpha=0.15)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("validation J_DTW [m]")
        ax.set_title(f"{t}: {title}")
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_error_vs_demos(rows: Iterable[Row], path: str | os.PathLike[str]) -> Path:
    """Validation J_DTW against the number of training demos, mean ± std over combinations
    (paper Fig. 7a). Rows: ``task``, ``method``, ``n_demos``, ``dtw``."""
    return _plot_curves(rows, "n_demos", "number of training demos", "error vs demos", path)


def plot_error_vs_augmented(rows: Iterable[Row], path: str | os.PathLike[str]) -> Path:
    """Augmented TP-GMM validation J_DTW against the number of augmented demos (paper Fig. 7b).
    Rows: ``task``, ``method``, ``n_augmented``, ``dtw``."""
    return _plot_curves(rows, "n_augmented", "number of augmented demos", "augmented TP-GMM", path)


def plot_contact_sheet(
    examples: Sequence[tuple[str, Sequence[str | Path]]],
    path: str | os.PathLike[str],
    title: str = "",
) -> Path:
    """One row per example (its label, then its frames as PNG files, left to right in time),
    as one PNG: the example videos of a task at a glance."""
    import imageio.v2 as imageio

    n_cols = max((len(frames) for _, frames in examples), default=1)
    n_rows = max(1, len(examples))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(2.4 * n_cols, 1.9 * n_rows), squeeze=False)
    for i, (name, frames) in enumerate(examples):
        for j in range(n_cols):
            ax = axes[i][j]
            ax.set_xticks([])
            ax.set_yticks([])
            if j < len(frames):
                ax.imshow(imageio.imread(frames[j]))
            else:
                ax.axis("off")
        method, _, kind = name.partition(" ")  # e.g. "fwmg success", "fwmg online, moving target"
        axes[i][0].set_ylabel(label(method) + "\n" + kind.replace(", ", "\n"), fontsize=8)
    if title:
        fig.suptitle(title.replace("_", " "))
    fig.tight_layout()
    return save_figure(fig, path)
