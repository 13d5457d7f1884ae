"""J_DTW studies on recorded demos (no trials): Table 1, Figs. 5, 6, 7a and 7b.

Each study is a *block* (task x study) that a worker runs from demo files alone and that
writes its own files under ``<out>/analysis/``: a JSONL of J_DTW rows, plus ``.npz`` arrays for
the figures. A block whose files exist with the same configuration is skipped on a rerun.

All J_DTW values are on the transport-and-place segment (the paper's protocol): methods are
fitted on the training demos' transport segments and generate in a demo's (source, target)
frames; the error is ``fwmg.dtw_distance`` between generated and demonstrated positions.
Training error uses leave-one-out references for frame-weighted methods (generating in a
demo's own situation from itself would be exact by construction).

The four studies stay in one module (about 420 lines): they share the block, its row identity
and the error helpers, and each study is one short function.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from experiments.demos import load_demonstrations
from experiments.jdtw_tables import TABLE1_METHODS
from experiments.motion import fit_segment_model, fit_transport, generate_transport, jdtw
from experiments.results import ResultsStore, Row, save_npz_atomic, write_json_atomic
from experiments.revision import code_revision, dependency_versions
from experiments.segments import transport_segment
from experiments.training_sets import combinations_from_pool, frame2_offset, training_pairs
from fwmg import method_settings
from fwmg.seeds import spawn_key

if TYPE_CHECKING:
    from fwmg import Demonstration, Frame

STUDIES = ("table1", "table1pairs", "n_demos", "augmented")
"""Study names: Table 1 on the protocol's pair (+ Figs. 5 and 6), Table 1 over training pairs
from the pool, error vs demos (7a), error vs augmented (7b)."""

REFERENCE_RULES = ("nearest", "first")
"""Reference rules of the frame-weighted family reported in Table 1 (plus every demo index,
whose mean is the "mean over references")."""

N_PAIRS = 10
"""Training pairs drawn from the pool for Table 1's intervals."""

N_AUGMENTATION_SEEDS = 5
"""Augmentation seeds per training pair for augmented TP-GMM in Table 1's intervals."""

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
        str(row.get("reference")),
        row.get("repeat", 0),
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
        c["versions"] = dependency_versions()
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
    studies = {
        "table1": _table1,
        "table1pairs": _table1_pairs,
        "n_demos": _n_demos,
        "augmented": _augmented,
    }
    rows = studies[block.study](block)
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


def _has_references(model: Any) -> bool:
    return hasattr(model, "select_reference")


def _reference(model: Any, rule: str | int, frames: Sequence[Frame]) -> int:
    """The demo index that reference ``rule`` picks (``nearest``, ``first`` or an index)."""
    if rule == "nearest":
        return int(np.argmin(model.reference_distances(frames)))
    return 0 if rule == "first" else int(rule)


def _errors(
    block: AnalysisBlock,
    method: str,
    model: Any,
    train_seg: Sequence[Demonstration],
    val_seg: Sequence[Demonstration],
    rng_names: tuple[Any, ...] = (),
    **extra: Any,
) -> tuple[list[Row], dict[int, Any]]:
    """Training and validation J_DTW rows of one fitted transport model, and its validation
    trajectories by index.

    Training: a method with reference demos transforms the other demo (leave-one-out; from
    itself it would be exact by construction); others reproduce the demo in its own frames.
    Validation: methods with references get one row set per rule of :data:`REFERENCE_RULES`
    and per demo index (``reference`` field); the others one set (``reference`` None).
    """
    rows: list[Row] = []
    refs = _has_references(model)
    for i, d in enumerate(train_seg):
        others = [k for k in range(len(train_seg)) if k != i]
        ref = others[0] if refs and others else None
        traj = generate_transport(model, d.frames, _rng(block, method, *rng_names, "train", i), ref)
        rows.append(
            _row(
                block,
                method,
                "training",
                i,
                jdtw(traj.positions, d.positions),
                reference="loo" if refs else None,
                **extra,
            )
        )
    rules: list[Any] = [*REFERENCE_RULES, *range(len(train_seg))] if refs else [None]
    trajectories: dict[int, Any] = {}
    for rule in rules:
        for j, d in enumerate(val_seg):
            rng = _rng(block, method, *rng_names, "validation", j)
            if rule is None:
                traj = generate_transport(model, d.frames, rng)
            else:
                traj = generate_transport(model, d.frames, rng, _reference(model, rule, d.frames))
            rows.append(
                _row(
                    block,
                    method,
                    "validation",
                    j,
                    jdtw(traj.positions, d.positions),
                    reference=rule,
                    **extra,
                )
            )
            if rule in (None, "nearest"):
                trajectories[j] = traj
    return rows, trajectories


def _table1(block: AnalysisBlock) -> list[Row]:
    """Training/validation J_DTW per method on the protocol's pair; saves Fig. 5 weights and
    Fig. 6 trajectories."""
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
        new, trajectories = _errors(
            block, m, model, train_seg, val_seg, settings=method_settings(model)
        )
        rows += new
        for j in FIG6_SITUATIONS:
            if j in trajectories and m in TABLE1_METHODS:
                fig6[f"{m}_{j}"] = trajectories[j].positions
        if m == "fwmg":
            _save_relevance(block, model)
    save_npz_atomic(Path(block.out_dir) / f"{block.task}_trajectories.npz", fig6)
    return rows


def _table1_pairs(block: AnalysisBlock) -> list[Row]:
    """Table 1 over training pairs from the pool (one block per pair index in ``n_values``):
    each pair validated on the protocol's validation demos; augmented TP-GMM with
    ``block.repeats`` augmentation seeds."""
    pool_seg = [transport_segment(d) for d in load_demonstrations(block.pool)]
    val_seg = [transport_segment(d) for d in load_demonstrations(block.validation)]
    pairs = training_pairs(pool_seg, block.combinations)
    rows: list[Row] = []
    for c in (c for c in block.n_values if c < len(pairs)):
        pair = pairs[c]
        train = [pool_seg[i] for i in pair]
        gap = float(np.linalg.norm(frame2_offset(train[0]) - frame2_offset(train[1])))
        extra: dict[str, Any] = {"combination": c, "demos": list(pair), "pair_distance": gap}
        for m in block.methods:
            repeats = range(block.repeats) if m == "tpgmm-augmented" else range(1)
            for r in repeats:
                seed = int(spawn_key(block.seed, block.task, "pairs", c, r).generate_state(1)[0])
                model = fit_segment_model(m, block.task, train, seed)
                new, _ = _errors(
                    block,
                    m,
                    model,
                    train,
                    val_seg,
                    ("pair", c, r),
                    repeat=r,
                    settings=method_settings(model),
                    **extra,
                )
                rows += new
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
            "f2": np.asarray(model.f2_relevance(d), dtype=np.float64),
            "phi": phi,
            "w": np.asarray(model.w, dtype=np.float64),
        },
    )


def _validation_error(
    model: Any, val_seg: Sequence[Demonstration], rng: np.random.Generator
) -> float:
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
