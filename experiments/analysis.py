"""J_DTW studies on recorded demos (no trials): Table 1, Figs. 5, 6, 7a and 7b.

Each study is a *block* (task x study) that a worker runs from demo files alone and that
writes its own files under ``<out>/analysis/``: a JSONL of J_DTW rows, plus ``.npz`` arrays for
the figures. A block whose files exist with the same configuration is skipped on a rerun.

All J_DTW values are on the transport-and-place segment (the paper's protocol): methods are
fitted on the training demos' transport segments and generate in a demo's (source, target)
frames; the error is ``fwmg.dtw_distance`` between generated and demonstrated positions.
Training error uses leave-one-out references for frame-weighted methods (generating in a
demo's own situation from itself would be exact by construction).
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from experiments.protocol import (
    fit_transport,
    generate_transport,
    jdtw,
    load_demonstrations,
    transport_segment,
)
from experiments.results import ResultsStore, Row, save_npz_atomic, write_json_atomic
from experiments.revision import code_revision
from experiments.runner import spawn_key
from experiments.tables import TABLE1_METHODS

STUDIES = ("table1", "n_demos", "augmented")
"""Study names: Table 1 (+ Figs. 5 and 6), error vs demos (7a), error vs augmented (7b)."""

N_DEMOS_METHODS = ("fwmg", "tpgmm")
"""Methods of Fig. 7a."""

N_DEMOS_RANGE = (2, 3, 4, 5, 6)
"""Numbers of training demos of Fig. 7a."""

N_AUGMENTED = (0, 1, 2, 3, 5, 7, 10)
"""Numbers of augmented demos of Fig. 7b (7 is the paper's 2 -> 9)."""

FIG6_SITUATIONS = (0, 1)
"""Validation situations drawn in Fig. 6."""


def analysis_key(row: Row) -> tuple[Any, ...]:
    """Identity of an analysis row."""
    return (
        row["experiment"],
        row["task"],
        row["method"],
        row["split"],
        row["index"],
        row.get("n_demos", 2),
        row.get("n_augmented", 0),
        row.get("combination", 0),
    )


@dataclass(frozen=True)
class AnalysisBlock:
    """One study on one task, from demo files.

    Attributes:
        study: one of :data:`STUDIES`.
        task: task name.
        train, validation, pool: demo file paths.
        seed: seed of every random choice (combinations, sampler, generation).
        out_dir: the ``analysis`` folder the block writes into.
        methods: methods of the study (Table 1: the paper's three, plus any extras).
        combinations: combinations per number of demos (Fig. 7a).
        repeats: sampler seeds per number of augmented demos (Fig. 7b).
        n_values: numbers of demos (Fig. 7a) or of augmented demos (Fig. 7b) this block
            covers; one block per value lets the studies run in parallel.
    """

    study: str
    task: str
    train: tuple[str, ...]
    validation: tuple[str, ...]
    seed: int
    out_dir: str
    pool: tuple[str, ...] = ()
    methods: tuple[str, ...] = TABLE1_METHODS
    combinations: int = 10
    repeats: int = 2
    n_values: tuple[int, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def stem(self) -> str:
        part = "".join(f"_{n}" for n in self.n_values)
        return f"{self.task}_{self.study}{part}"

    @property
    def rows_path(self) -> Path:
        return Path(self.out_dir) / f"{self.stem}.jsonl"

    @property
    def config_path(self) -> Path:
        return Path(self.out_dir) / f"{self.stem}.config.json"

    def config(self) -> dict[str, Any]:
        """What the block's results depend on, including the demo files' size and mtime (a
        re-recorded demo makes the block stale) and the code revision (so does a code change)."""
        c = asdict(self)
        c.pop("extra")
        c.pop("out_dir")
        c["files"] = [_stamp(p) for p in (*self.train, *self.validation, *self.pool)]
        c["code_revision"] = code_revision()
        return c

    def is_done(self) -> bool:
        if not (self.config_path.exists() and self.rows_path.exists()):
            return False
        try:
            return bool(
                json.loads(self.config_path.read_text()) == json.loads(json.dumps(self.config()))
            )
        except json.JSONDecodeError:
            return False


def _stamp(path: str) -> list[Any]:
    try:
        st = os.stat(path)
    except OSError:
        return [path, None, None]
    return [path, st.st_size, st.st_mtime_ns]


def run_block(block: AnalysisBlock) -> int:
    """Run ``block`` unless its files are up to date; return the number of rows it holds."""
    if block.is_done():
        return len(ResultsStore(block.rows_path, key=analysis_key).read())
    rows = {"table1": _table1, "n_demos": _n_demos, "augmented": _augmented}[block.study](block)
    block.rows_path.unlink(missing_ok=True)
    ResultsStore(block.rows_path, key=analysis_key).append_many(rows)
    write_json_atomic(block.config_path, block.config())
    return len(rows)


def _rng(block: AnalysisBlock, *names: Any) -> np.random.Generator:
    return np.random.default_rng(spawn_key(block.seed, block.task, block.study, *names))


def _row(
    block: AnalysisBlock, method: str, split: str, index: int, dtw: float, **extra: Any
) -> Row:
    return {
        "experiment": block.study,
        "task": block.task,
        "method": method,
        "split": split,
        "index": index,
        "dtw": dtw if math.isfinite(dtw) else None,
        **extra,
    }


def _table1(block: AnalysisBlock) -> list[Row]:
    """Training/validation J_DTW per method; saves Fig. 5 weights and Fig. 6 trajectories."""
    train = load_demonstrations(block.train)
    val = load_demonstrations(block.validation)
    train_seg = [transport_segment(d) for d in train]
    val_seg = [transport_segment(d) for d in val]
    rows: list[Row] = []
    fig6: dict[str, Any] = {
        "task": np.array(block.task),
        "methods": np.array([m for m in block.methods if m in TABLE1_METHODS]),
        "situations": np.array([i for i in FIG6_SITUATIONS if i < len(val_seg)]),
    }
    for j in fig6["situations"]:
        fig6[f"gt_{j}"] = val_seg[j].positions
        fig6[f"frames_{j}"] = np.stack([f.as_matrix() for f in val_seg[j].frames])
    for m in block.methods:
        model = fit_transport(m, block.task, train, block.seed)
        for i, d in enumerate(train_seg):
            others = [k for k in range(len(train_seg)) if k != i]
            traj = generate_transport(
                model, d.frames, _rng(block, m, "train", i), reference=others[0] if others else None
            )
            rows.append(_row(block, m, "training", i, jdtw(traj.positions, d.positions)))
        for j, d in enumerate(val_seg):
            traj = generate_transport(model, d.frames, _rng(block, m, "validation", j))
            rows.append(_row(block, m, "validation", j, jdtw(traj.positions, d.positions)))
            if j in FIG6_SITUATIONS and m in TABLE1_METHODS:
                fig6[f"{m}_{j}"] = traj.positions
        if m == "fwmg":
            _save_relevance(block, model)
    save_npz_atomic(Path(block.out_dir) / f"{block.task}_trajectories.npz", fig6)
    return rows


def _save_relevance(block: AnalysisBlock, model: Any) -> None:
    import fwmg

    d = np.linspace(0.0, 1.0, 201)
    n_basis = int(getattr(model, "n_basis", 10))
    spread = float(getattr(model, "spread", 5.0))
    phi = fwmg.rbf_basis(d, n_basis=n_basis, spread=spread)
    save_npz_atomic(
        Path(block.out_dir) / f"{block.task}_relevance.npz",
        {
            "task": np.array(block.task),
            "d": d,
            "f2": np.asarray(model.weights(d), dtype=np.float64),
            "phi": phi,
            "w": np.asarray(model.w, dtype=np.float64),
        },
    )


def combinations_from_pool(
    pool_size: int, n: int, count: int, rng: np.random.Generator
) -> list[tuple[int, ...]]:
    """``count`` distinct ``n``-subsets of ``range(pool_size)`` (all of them if fewer exist)."""
    total = math.comb(pool_size, n)
    if total <= count:
        return list(itertools.combinations(range(pool_size), n))
    chosen: set[tuple[int, ...]] = set()
    while len(chosen) < count:
        chosen.add(tuple(sorted(int(i) for i in rng.choice(pool_size, size=n, replace=False))))
    return sorted(chosen)


def _validation_error(model: Any, val_seg: Sequence[Any], rng: np.random.Generator) -> float:
    errs = [jdtw(generate_transport(model, d.frames, rng).positions, d.positions) for d in val_seg]
    return float(np.mean(errs))


def _n_demos(block: AnalysisBlock) -> list[Row]:
    """Fig. 7a: validation J_DTW against the number of training demos drawn from the pool."""
    pool = load_demonstrations(block.pool)
    val_seg = [transport_segment(d) for d in load_demonstrations(block.validation)]
    rows: list[Row] = []
    for n in (k for k in block.n_values if k <= len(pool)):
        combos = combinations_from_pool(len(pool), n, block.combinations, _rng(block, "combos", n))
        for c, combo in enumerate(combos):
            demos = [pool[i] for i in combo]
            for m in block.methods:
                model = fit_transport(m, block.task, demos, block.seed)
                err = _validation_error(model, val_seg, _rng(block, m, n, c))
                rows.append(
                    _row(
                        block, m, "validation", c, err, n_demos=n, combination=c, demos=list(combo)
                    )
                )
    return rows


def _augmented(block: AnalysisBlock) -> list[Row]:
    """Fig. 7b: augmented TP-GMM validation J_DTW against the number of augmented demos."""
    train = load_demonstrations(block.train)
    val_seg = [transport_segment(d) for d in load_demonstrations(block.validation)]
    rows: list[Row] = []
    for k in block.n_values:
        for r in range(block.repeats if k > 0 else 1):
            seed = int(spawn_key(block.seed, block.task, "augmented", k, r).generate_state(1)[0])
            if k == 0:
                model = fit_transport("tpgmm", block.task, train, seed)
            else:
                model = fit_transport(
                    "tpgmm-augmented", block.task, train, seed, n_total=len(train) + k
                )
            err = _validation_error(model, val_seg, _rng(block, k, r))
            rows.append(
                _row(block, "tpgmm-augmented", "validation", r, err, n_augmented=k, combination=r)
            )
    return rows
