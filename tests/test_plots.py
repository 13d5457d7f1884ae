"""Figures from result files: each a valid PNG with non-trivial content."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import envs
from envs.tasks import flower_in_vase
from experiments.plots import (
    plot_error_vs_augmented,
    plot_error_vs_demos,
    plot_relevance,
    plot_success_bars,
    plot_trajectories_3d,
    reference_f2,
)
from experiments.tables import summarise_trials

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def assert_nontrivial_png(path: Path) -> None:
    """A PNG that decodes, of reasonable size, with more than a handful of distinct colours."""
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == PNG_MAGIC, f"{path} is not a PNG"
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] >= 200 and img.shape[1] >= 300
    rgb = (img[..., :3] * 255).astype(np.uint8).reshape(-1, 3)
    assert len(np.unique(rgb, axis=0)) > 20, f"{path} looks blank"
    assert (rgb.min(axis=1) < 200).mean() > 0.005, f"{path} has almost no ink"


def test_success_bars(tmp_path: Path) -> None:
    rows = [
        {
            "task": t,
            "method": m,
            "situation_set": "r",
            "situation": i,
            "seed": 0,
            "success": i < k,
            "reason": "x",
        }
        for t in envs.task_names()
        for m, k in (("fwmg", 7), ("tpgmm", 1), ("fixed-f2-0", 3))
        for i in range(10)
    ]
    assert_nontrivial_png(plot_success_bars(summarise_trials(rows), tmp_path / "s.png"))


def test_relevance(tmp_path: Path) -> None:
    d = np.linspace(0, 1, 101)
    c = np.linspace(0, 1, 10)
    phi = np.exp(-5 * (d[:, None] - c) ** 2)
    w = np.linspace(-0.5, 0.6, 10)
    np.savez(
        tmp_path / "r.npz", task="flower_in_vase", d=d, f2=np.clip(phi @ w, 0, 1), phi=phi, w=w
    )
    assert_nontrivial_png(plot_relevance([tmp_path / "r.npz"], tmp_path / "f5.png"))


def test_relevance_figure_asks_the_task_for_its_published_curve() -> None:
    assert reference_f2("flower_in_vase") == flower_in_vase.REFERENCE_F2
    assert reference_f2("roller_on_holder") is None  # the paper published no roller curve
    assert reference_f2("a_task_of_your_own") is None


def test_trajectories_3d(tmp_path: Path) -> None:
    s = np.linspace(0, 1, 50)[:, None]
    arrays: dict[str, np.ndarray] = {
        "task": np.array("flower_in_vase"),
        "situations": np.array([0, 2]),
        "methods": np.array(["fwmg", "tpgmm"]),
    }
    for i in (0, 2):
        gt = np.hstack([s, np.sin(3 * s), s**2]) * 0.3
        arrays[f"gt_{i}"] = gt
        arrays[f"fwmg_{i}"] = gt + 0.01
        arrays[f"tpgmm_{i}"] = gt[::-1] * 0.9
        arrays[f"frames_{i}"] = np.stack([np.eye(4), np.eye(4)])
    np.savez(tmp_path / "t.npz", **arrays)
    assert_nontrivial_png(plot_trajectories_3d(tmp_path / "t.npz", tmp_path / "f6.png"))


@pytest.mark.parametrize("which", ["demos", "augmented"])
def test_error_curves(tmp_path: Path, which: str) -> None:
    rng = np.random.default_rng(0)
    field = "n_demos" if which == "demos" else "n_augmented"
    methods = ("fwmg", "tpgmm") if which == "demos" else ("tpgmm-augmented",)
    rows = [
        {"task": "flower_in_vase", "method": m, field: n, "dtw": float(rng.random() / n)}
        for m in methods
        for n in range(2, 7)
        for _ in range(4)
    ]
    plot = plot_error_vs_demos if which == "demos" else plot_error_vs_augmented
    assert_nontrivial_png(plot(rows, tmp_path / "f7.png"))
