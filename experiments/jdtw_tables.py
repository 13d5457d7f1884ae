"""The paper's Table 1 from J_DTW rows: mean J_DTW per task x split x method, on the protocol's
demo pair and over training pairs with a bootstrap interval, next to the paper's values.

Every function here reads rows and returns or writes text; nothing runs a trial. Rows are
sorted by key first, so the table does not depend on completion order.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.results import Row
from experiments.stats import Interval, bootstrap_mean_interval
from experiments.table_format import fmt_percent, ordered, round_or_none, to_csv, to_markdown
from experiments.table_protocol import table1_protocol
from fwmg.atomic_file import write_text_atomic

PAPER_TABLE1: dict[tuple[str, str, str], float] = {
    ("roller_on_holder", "training", "fwmg"): 0.0151,
    ("roller_on_holder", "training", "tpgmm-augmented"): 0.0393,
    ("roller_on_holder", "training", "tpgmm"): 0.0293,
    ("roller_on_holder", "validation", "fwmg"): 0.0805,
    ("roller_on_holder", "validation", "tpgmm-augmented"): 0.1687,
    ("roller_on_holder", "validation", "tpgmm"): 0.6657,
    ("flower_in_vase", "training", "fwmg"): 0.0214,
    ("flower_in_vase", "training", "tpgmm-augmented"): 0.0591,
    ("flower_in_vase", "training", "tpgmm"): 0.0427,
    ("flower_in_vase", "validation", "fwmg"): 0.0786,
    ("flower_in_vase", "validation", "tpgmm-augmented"): 0.1639,
    ("flower_in_vase", "validation", "tpgmm"): 0.7062,
}
"""J_DTW of the paper's Table 1, keyed by (task, split, method)."""

TABLE1_METHODS = ("fwmg", "tpgmm-augmented", "tpgmm")
"""The three methods of the paper's Table 1, in its column order."""


def jdtw_key(row: Row) -> tuple[Any, ...]:
    """Identity of a J_DTW row: (task, method, split, index, n_demos, combination)."""
    return (
        row["task"],
        row["method"],
        row["split"],
        row["index"],
        row.get("n_demos", 0),
        row.get("combination", 0),
    )


TABLE1_LABELS = ("fwmg", "fwmg [first]", "fwmg [mean over references]", "tpgmm-augmented", "tpgmm")
"""Table 1's method rows: the frame-weighted generator under the ``nearest`` reference (the
paper's comparison), ``first`` (the authors' code) and the mean over every reference demo,
then the baselines."""


@dataclass(frozen=True)
class Table1Row:
    """One line of Table 1: a method's mean J_DTW on one split of one task.

    Attributes:
        task, split, method: what it is (``method`` one of :data:`TABLE1_LABELS`).
        jdtw, n: mean over the protocol's pair (training: its 2 demos; validation: the 4
            validation demos), and the number of errors averaged; None when not run.
        percent_of_tpgmm: ``jdtw`` over TP-GMM's.
        pairs: mean over the training pairs from the pool (each pair's own mean first; for
            augmented TP-GMM over its augmentation seeds too), with the 95% bootstrap interval
            over pairs; None when not run. n_pairs: how many pairs.
        pairs_percent_of_tpgmm: ``pairs.rate`` over TP-GMM's.
        paper, paper_percent: the paper's value and percentage of TP-GMM.
    """

    task: str
    split: str
    method: str
    jdtw: float | None
    n: int
    percent_of_tpgmm: float | None
    paper: float | None
    paper_percent: float | None
    pairs: Interval | None = None
    n_pairs: int = 0
    pairs_percent_of_tpgmm: float | None = None


def table1_label(row: Row) -> str | None:
    """The :data:`TABLE1_LABELS` entry a J_DTW row counts towards (None: none, e.g. a
    per-index reference row, which only counts towards the mean over references)."""
    method, ref = row["method"], row.get("reference")
    if method == "fwmg":
        if ref in (None, "loo", "nearest"):
            return "fwmg"
        return "fwmg [first]" if ref == "first" else None
    return method if method in TABLE1_METHODS else None


def _table1_groups(rows: Iterable[Row], experiment: str) -> dict[tuple[str, str, str], list[Row]]:
    groups: dict[tuple[str, str, str], list[Row]] = {}
    for r in sorted(rows, key=jdtw_key):
        if r.get("experiment", "table1") != experiment or r.get("dtw") is None:
            continue
        label = table1_label(r)
        if label is not None:
            groups.setdefault((r["task"], r["split"], label), []).append(r)
        if r["method"] == "fwmg" and isinstance(r.get("reference"), int):
            key = (r["task"], r["split"], "fwmg [mean over references]")
            groups.setdefault(key, []).append(r)
    return groups


def _mean(rows: Sequence[Row]) -> float:
    return sum(float(r["dtw"]) for r in rows) / len(rows)


def _pair_means(rows: Sequence[Row]) -> list[float]:
    by_pair: dict[int, list[Row]] = {}
    for r in rows:
        by_pair.setdefault(int(r.get("combination", 0)), []).append(r)
    return [_mean(by_pair[c]) for c in sorted(by_pair)]


def table1(
    rows: Iterable[Row], task_order: Sequence[str] = (), methods: Sequence[str] = TABLE1_LABELS
) -> list[Table1Row]:
    """Table 1 per (task, split, method): the protocol's pair (``table1`` rows) and the mean
    over training pairs with a 95% bootstrap interval (``table1pairs`` rows)."""
    rows = list(rows)
    single = _table1_groups(rows, "table1")
    pairs = _table1_groups(rows, "table1pairs")
    tasks = ordered({k[0] for k in (*single, *pairs)}, task_order)
    out = []
    for t in tasks:
        for split in ("training", "validation"):
            ref_single = single.get((t, split, "tpgmm"))
            ref_pairs = pairs.get((t, split, "tpgmm"))
            ref_mean = _mean(ref_single) if ref_single else None
            ref_pair_means = _pair_means(ref_pairs) if ref_pairs else []
            ref_pairs_mean = sum(ref_pair_means) / len(ref_pair_means) if ref_pair_means else None
            paper_ref = PAPER_TABLE1.get((t, split, "tpgmm"))
            for m in methods:
                vals, pair_rows = single.get((t, split, m)), pairs.get((t, split, m))
                if not vals and not pair_rows:
                    continue
                mean = _mean(vals) if vals else None
                interval = None
                if pair_rows:
                    rng = np.random.default_rng(zlib.crc32(f"{t}/{split}/{m}".encode()))
                    interval = bootstrap_mean_interval(_pair_means(pair_rows), rng)
                paper = (
                    PAPER_TABLE1.get((t, split, m.split(" ")[0])) if m in TABLE1_METHODS else None
                )
                out.append(
                    Table1Row(
                        task=t,
                        split=split,
                        method=m,
                        jdtw=mean,
                        n=len(vals) if vals else 0,
                        percent_of_tpgmm=mean / ref_mean if mean is not None and ref_mean else None,
                        paper=paper,
                        paper_percent=paper / paper_ref
                        if paper is not None and paper_ref
                        else None,
                        pairs=interval,
                        n_pairs=len(_pair_means(pair_rows)) if pair_rows else 0,
                        pairs_percent_of_tpgmm=interval.rate / ref_pairs_mean
                        if interval is not None and ref_pairs_mean
                        else None,
                    )
                )
    return out


TABLE1_COLUMNS = (
    "task",
    "split",
    "method",
    "jdtw",
    "n",
    "percent_of_tpgmm",
    "pairs_mean",
    "pairs_ci95_low",
    "pairs_ci95_high",
    "n_pairs",
    "pairs_percent_of_tpgmm",
    "paper_jdtw",
    "paper_percent_of_tpgmm",
)


def write_table1(
    rows: Iterable[Row], out_dir: str | Path, task_order: Sequence[str] = ()
) -> list[Table1Row]:
    """Write ``table1.csv`` and ``table1.md`` (ours next to the paper's, after the protocol:
    ``experiments.table_protocol.table1_protocol``); return the rows."""
    rows = list(rows)
    t1 = table1(rows, task_order)
    records = [
        {
            "task": r.task,
            "split": r.split,
            "method": r.method,
            "jdtw": round_or_none(r.jdtw),
            "n": r.n,
            "percent_of_tpgmm": round_or_none(
                None if r.percent_of_tpgmm is None else 100 * r.percent_of_tpgmm, 1
            ),
            "pairs_mean": round_or_none(r.pairs.rate) if r.pairs else None,
            "pairs_ci95_low": round_or_none(r.pairs.low) if r.pairs else None,
            "pairs_ci95_high": round_or_none(r.pairs.high) if r.pairs else None,
            "n_pairs": r.n_pairs,
            "pairs_percent_of_tpgmm": round_or_none(
                None if r.pairs_percent_of_tpgmm is None else 100 * r.pairs_percent_of_tpgmm, 1
            ),
            "paper_jdtw": r.paper,
            "paper_percent_of_tpgmm": round_or_none(
                None if r.paper_percent is None else 100 * r.paper_percent, 1
            ),
        }
        for r in t1
    ]
    out = Path(out_dir)
    write_text_atomic(out / "table1.csv", to_csv(records, TABLE1_COLUMNS))
    body = []
    n_pairs = max((r.n_pairs for r in t1), default=0)
    for r in t1:
        own = r.method != "tpgmm"
        ours = (
            "-"
            if r.jdtw is None
            else f"{r.jdtw:.4f}"
            + (f" ({fmt_percent(r.percent_of_tpgmm)})" if own and r.percent_of_tpgmm else "")
        )
        over_pairs = "-"
        if r.pairs is not None:
            over_pairs = f"{r.pairs.rate:.4f} [{r.pairs.low:.4f}, {r.pairs.high:.4f}]" + (
                f" ({fmt_percent(r.pairs_percent_of_tpgmm)})"
                if own and r.pairs_percent_of_tpgmm
                else ""
            )
        paper = "-"
        if r.paper is not None:
            paper = f"{r.paper:.4f}" + (
                f" ({fmt_percent(r.paper_percent)})" if own and r.paper_percent else ""
            )
        body.append([r.task, r.split, r.method, ours, over_pairs, paper])
    header = [
        "task",
        "error",
        "method",
        "protocol pair: J_DTW (% of TP-GMM)",
        f"{n_pairs} pairs: mean [95% bootstrap] (% of TP-GMM)",
        "paper J_DTW (% of TP-GMM)",
    ]
    text = f"{table1_protocol(rows)}\n\n{to_markdown(header, body)}"
    write_text_atomic(out / "table1.md", text)
    return t1
