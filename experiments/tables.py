"""Tables built from result files only: success rates per task x method, the paper's Table 1.

Every function here reads rows (from the JSONL files) and returns or writes text; nothing runs
a trial. Rows are sorted by key first, so the tables do not depend on completion order.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import zlib
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.results import ResultsStore, Row, sort_rows
from experiments.stats import Interval, bootstrap_mean_interval, mcnemar_exact, wilson_interval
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

PAPER_SUCCESS: dict[tuple[str, str], float] = {
    ("flower_in_vase", "fwmg"): 0.70,
    ("flower_in_vase", "tpgmm-augmented"): 0.35,
    ("flower_in_vase", "tpgmm"): 0.0,
}
"""Success rates over 20 random situations reported by the paper, keyed by (task, method)."""

TABLE1_METHODS = ("fwmg", "tpgmm-augmented", "tpgmm")

STRICT_IK_ERROR = 0.01
"""Largest IK error (m) over a whole trial for its success to count as strict: the arm followed
the plan within 1 cm throughout (the default rule lets the outcome judge smaller and
short-lived errors)."""


def strict_success(row: Row) -> bool:
    """Success with the IK error under :data:`STRICT_IK_ERROR` throughout the trial."""
    ik_max = (row.get("tracking_error") or {}).get("ik_max_m")
    return bool(row.get("success")) and ik_max is not None and float(ik_max) < STRICT_IK_ERROR


"""The three methods of the paper's Table 1, in its column order."""


@dataclass(frozen=True)
class SuccessSummary:
    """Success statistics of one task x method (x plan variant).

    Attributes:
        task, method: what was run.
        variant: the trials' plan variant (``experiments.plan_options``; "" for the defaults).
        trials: number of trials; successes: how many succeeded.
        rate, low, high: success rate and its Wilson 95% interval.
        reasons: failure reason -> count, most frequent first.
        dtw_mean: mean J_DTW over the trials with ground truth, or None.
        dtw_n: number of those trials.
        strict: successes with the IK error under 1 cm throughout (:func:`strict_success`).
    """

    task: str
    method: str
    trials: int
    successes: int
    rate: float
    low: float
    high: float
    reasons: tuple[tuple[str, int], ...]
    dtw_mean: float | None
    dtw_n: int
    variant: str = ""
    strict: int = 0

    @property
    def label(self) -> str:
        """The method, with its plan variant in brackets when it is not the default."""
        return f"{self.method} [{self.variant}]" if self.variant else self.method

    def reasons_text(self) -> str:
        return ", ".join(f"{r} {n}" for r, n in self.reasons) or "-"


def _order(values: Iterable[str], preferred: Sequence[str]) -> list[str]:
    vals = set(values)
    head = [v for v in preferred if v in vals]
    return head + sorted(vals - set(head))


def summarise_trials(
    rows: Iterable[Row],
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> list[SuccessSummary]:
    """Success rate, interval, failure reasons and mean J_DTW per (task, method, variant)."""
    groups: dict[tuple[str, str, str], list[Row]] = {}
    for r in sort_rows(rows):
        groups.setdefault((r["task"], r["method"], r.get("variant", "")), []).append(r)
    tasks = _order({t for t, _, _ in groups}, task_order)
    methods = _order({m for _, m, _ in groups}, method_order)
    variants = sorted({v for _, _, v in groups})
    out = []
    for t, m, v in itertools.product(tasks, methods, variants):
        rs = groups.get((t, m, v))
        if not rs:
            continue
        k = sum(bool(r.get("success")) for r in rs)
        ci = wilson_interval(k, len(rs))
        reasons = Counter(str(r.get("reason")) for r in rs if not r.get("success"))
        dtws = [float(r["dtw"]) for r in rs if r.get("dtw") is not None]
        out.append(
            SuccessSummary(
                task=t,
                method=m,
                trials=len(rs),
                successes=k,
                rate=ci.rate,
                low=ci.low,
                high=ci.high,
                reasons=tuple(sorted(reasons.items(), key=lambda kv: (-kv[1], kv[0]))),
                dtw_mean=sum(dtws) / len(dtws) if dtws else None,
                dtw_n=len(dtws),
                variant=v,
                strict=sum(strict_success(r) for r in rs),
            )
        )
    return out


def _fmt(x: float | None, digits: int = 4) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f}%"


SUCCESS_COLUMNS = (
    "task",
    "method",
    "variant",
    "trials",
    "successes",
    "success_rate",
    "strict_successes",
    "ci95_low",
    "ci95_high",
    "paper_success_rate",
    "dtw_mean",
    "dtw_n",
    "failure_reasons",
)


def success_records(summaries: Sequence[SuccessSummary]) -> list[dict[str, Any]]:
    """Summaries as flat records (the CSV columns)."""
    return [
        {
            "task": s.task,
            "method": s.method,
            "variant": s.variant,
            "trials": s.trials,
            "successes": s.successes,
            "success_rate": round(s.rate, 6),
            "strict_successes": s.strict,
            "ci95_low": round(s.low, 6),
            "ci95_high": round(s.high, 6),
            "paper_success_rate": PAPER_SUCCESS.get((s.task, s.method)),
            "dtw_mean": None if s.dtw_mean is None else round(s.dtw_mean, 6),
            "dtw_n": s.dtw_n,
            "failure_reasons": s.reasons_text(),
        }
        for s in summaries
    ]


def to_csv(records: Sequence[dict[str, Any]], columns: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    for r in records:
        w.writerow({c: "" if r.get(c) is None else r.get(c) for c in columns})
    return buf.getvalue()


def to_markdown(header: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in body]
    return "\n".join(lines) + "\n"


def success_markdown(summaries: Sequence[SuccessSummary]) -> str:
    """Success rates with Wilson 95% intervals, the paper's rate where it reports one."""
    body = [
        [
            s.task,
            s.label,
            f"{s.successes}/{s.trials}",
            _pct(s.rate),
            f"[{_pct(s.low)}, {_pct(s.high)}]",
            f"{s.strict}/{s.trials}",
            _pct(PAPER_SUCCESS.get((s.task, s.method))),
            _fmt(s.dtw_mean),
            s.reasons_text(),
        ]
        for s in summaries
    ]
    header = [
        "task",
        "method",
        "success",
        "rate",
        "Wilson 95%",
        "strict (IK < 1 cm)",
        "paper",
        "J_DTW",
        "failures",
    ]
    return to_markdown(header, body)


def success_text(summaries: Sequence[SuccessSummary]) -> str:
    """The per task x method summary printed by ``fwmg evaluate``."""
    lines = []
    for s in summaries:
        dtw = "" if s.dtw_mean is None else f"  J_DTW {s.dtw_mean:.4f} (n={s.dtw_n})"
        lines.append(
            f"{s.task:18s} {s.label:16s} {s.successes:3d}/{s.trials:<3d} "
            f"{100 * s.rate:5.1f}%  95% CI [{100 * s.low:5.1f}%, {100 * s.high:5.1f}%]"
            f"  strict {s.strict}/{s.trials}{dtw}"
        )
        if s.reasons:
            lines.append(f"{'':35s}failures: {s.reasons_text()}")
    return "\n".join(lines) + "\n"


def write_success_tables(
    rows: Iterable[Row],
    out_dir: str | Path,
    stem: str = "success",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> list[SuccessSummary]:
    """Write ``<stem>.csv`` and ``<stem>.md`` into ``out_dir``; return the summaries."""
    summaries = summarise_trials(rows, task_order, method_order)
    out = Path(out_dir)
    write_text_atomic(out / f"{stem}.csv", to_csv(success_records(summaries), SUCCESS_COLUMNS))
    write_text_atomic(out / f"{stem}.md", success_markdown(summaries))
    return summaries


PAIRED_COLUMNS = (
    "task",
    "variant",
    "method_a",
    "method_b",
    "situations",
    "a_successes",
    "b_successes",
    "a_only",
    "b_only",
    "mcnemar_p",
)


def paired_tests(
    rows: Iterable[Row],
    baseline: str = "fwmg",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """Exact McNemar tests of ``baseline`` against every other method, per (task, variant),
    on the situations both ran (paired by situation set and index)."""
    outcome: dict[tuple[str, str, str], dict[tuple[str, int], bool]] = {}
    for r in sort_rows(rows):
        key = (r["task"], r.get("variant", ""), r["method"])
        outcome.setdefault(key, {})[(r["situation_set"], int(r["situation"]))] = bool(r["success"])
    tasks = _order({t for t, _, _ in outcome}, task_order)
    methods = _order({m for _, _, m in outcome}, method_order)
    records = []
    for t, v in itertools.product(tasks, sorted({v for _, v, _ in outcome})):
        a = outcome.get((t, v, baseline))
        if not a:
            continue
        for m in methods:
            b = outcome.get((t, v, m))
            if m == baseline or not b:
                continue
            common = sorted(set(a) & set(b))
            test = mcnemar_exact([a[k] for k in common], [b[k] for k in common])
            records.append(
                {
                    "task": t,
                    "variant": v,
                    "method_a": baseline,
                    "method_b": m,
                    "situations": len(common),
                    "a_successes": test.a_only + test.both,
                    "b_successes": test.b_only + test.both,
                    "a_only": test.a_only,
                    "b_only": test.b_only,
                    "mcnemar_p": test.p_value,
                }
            )
    return records


def write_paired_table(
    rows: Iterable[Row],
    out_dir: str | Path,
    stem: str = "paired",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> Path:
    """Write ``<stem>.csv`` and ``<stem>.md`` of :func:`paired_tests`; return the .md path."""
    records = paired_tests(rows, task_order=task_order, method_order=method_order)
    out = Path(out_dir)
    write_text_atomic(out / f"{stem}.csv", to_csv(records, PAIRED_COLUMNS))
    body = [
        [
            r["task"],
            r["variant"] or "defaults (feasible, paced-slerp)",
            f"{r['method_a']} vs {r['method_b']}",
            f"{r['a_successes']}/{r['situations']} vs {r['b_successes']}/{r['situations']}",
            f"{r['a_only']} / {r['b_only']}",
            f"{r['mcnemar_p']:.2g}",
        ]
        for r in records
    ]
    header = ["task", "plan rules", "methods", "successes", "only A / only B", "McNemar p"]
    return write_text_atomic(out / f"{stem}.md", to_markdown(header, body))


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
    tasks = _order({k[0] for k in (*single, *pairs)}, task_order)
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


def _round(x: float | None, digits: int = 6) -> float | None:
    return None if x is None else round(x, digits)


def write_table1(
    rows: Iterable[Row], out_dir: str | Path, task_order: Sequence[str] = ()
) -> list[Table1Row]:
    """Write ``table1.csv`` and ``table1.md`` (ours next to the paper's); return the rows."""
    t1 = table1(rows, task_order)
    records = [
        {
            "task": r.task,
            "split": r.split,
            "method": r.method,
            "jdtw": _round(r.jdtw),
            "n": r.n,
            "percent_of_tpgmm": _round(
                None if r.percent_of_tpgmm is None else 100 * r.percent_of_tpgmm, 1
            ),
            "pairs_mean": _round(r.pairs.rate) if r.pairs else None,
            "pairs_ci95_low": _round(r.pairs.low) if r.pairs else None,
            "pairs_ci95_high": _round(r.pairs.high) if r.pairs else None,
            "n_pairs": r.n_pairs,
            "pairs_percent_of_tpgmm": _round(
                None if r.pairs_percent_of_tpgmm is None else 100 * r.pairs_percent_of_tpgmm, 1
            ),
            "paper_jdtw": r.paper,
            "paper_percent_of_tpgmm": _round(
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
            + (f" ({_pct(r.percent_of_tpgmm)})" if own and r.percent_of_tpgmm else "")
        )
        over_pairs = "-"
        if r.pairs is not None:
            over_pairs = f"{r.pairs.rate:.4f} [{r.pairs.low:.4f}, {r.pairs.high:.4f}]" + (
                f" ({_pct(r.pairs_percent_of_tpgmm)})" if own and r.pairs_percent_of_tpgmm else ""
            )
        paper = "-"
        if r.paper is not None:
            paper = f"{r.paper:.4f}" + (
                f" ({_pct(r.paper_percent)})" if own and r.paper_percent else ""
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
    write_text_atomic(out / "table1.md", to_markdown(header, body))
    return t1


def read_rows(path: str | Path) -> list[Row]:
    """Every row of a JSONL results file (empty if it does not exist)."""
    return ResultsStore(path, key=None).read()
