"""Success tables from trial rows: success rate per task x method with its Wilson interval,
failure reasons and mean J_DTW, and paired McNemar tests between methods.

Every function here reads rows and returns or writes text; nothing runs a trial. Rows are
sorted by key first, so the tables do not depend on completion order.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.paired_outcomes import outcomes_by, paired_counts, write_table_pair
from experiments.results import Row, sort_rows
from experiments.situations import is_moving
from experiments.stats import wilson_interval
from experiments.table_format import fmt_number, fmt_percent, ordered, to_csv, to_markdown
from experiments.table_protocol import rows_protocol
from fwmg.atomic_file import write_text_atomic

PAPER_SUCCESS: dict[tuple[str, str], float] = {
    ("flower_in_vase", "fwmg"): 0.70,
    ("flower_in_vase", "tpgmm-augmented"): 0.35,
    ("flower_in_vase", "tpgmm"): 0.0,
}
"""Success rates over 20 random situations reported by the paper, keyed by (task, method)."""

STRICT_IK_ERROR = 0.01
"""Largest IK error (m) over a whole trial for its success to count as strict: the arm followed
the plan within 1 cm throughout (the default rule lets the outcome judge smaller and
short-lived errors)."""


def strict_success(row: Row) -> bool:
    """Success with the IK error under :data:`STRICT_IK_ERROR` throughout the trial."""
    ik_max = (row.get("tracking_error") or {}).get("ik_max_m")
    return bool(row.get("success")) and ik_max is not None and float(ik_max) < STRICT_IK_ERROR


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
        stages: failures by the stage of their first failure (``envs.sim.failure_stage``), in
            stage order; rows without a stage count as ``unknown``.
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
    moving: bool = False
    stages: tuple[tuple[str, int], ...] = ()

    @property
    def paper_rate(self) -> float | None:
        """The paper's success rate of this task and method (static targets only), or None."""
        return None if self.moving else PAPER_SUCCESS.get((self.task, self.method))

    @property
    def label(self) -> str:
        """The method, with its plan variant in brackets when it is not the default."""
        return f"{self.method} [{self.variant}]" if self.variant else self.method

    def reasons_text(self) -> str:
        return ", ".join(f"{r} {n}" for r, n in self.reasons) or "-"

    def stages_text(self) -> str:
        return ", ".join(f"{r} {n}" for r, n in self.stages) or "-"


def summarise_trials(
    rows: Iterable[Row],
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> list[SuccessSummary]:
    """Success rate, interval, failure reasons and mean J_DTW per (task, method, variant)."""
    groups: dict[tuple[str, str, str], list[Row]] = {}
    for r in sort_rows(rows):
        groups.setdefault((r["task"], r["method"], r.get("variant", "")), []).append(r)
    tasks = ordered({t for t, _, _ in groups}, task_order)
    methods = ordered({m for _, m, _ in groups}, method_order)
    variants = sorted({v for _, _, v in groups})
    from envs.sim.failure_stage import STAGES  # lazily: the tables import without MuJoCo

    stage_rank = {name: i for i, name in enumerate((*STAGES, "unknown"))}
    out = []
    for t, m, v in itertools.product(tasks, methods, variants):
        rs = groups.get((t, m, v))
        if not rs:
            continue
        k = sum(bool(r.get("success")) for r in rs)
        ci = wilson_interval(k, len(rs))
        reasons = Counter(str(r.get("reason")) for r in rs if not r.get("success"))
        stages = Counter(str(r.get("stage") or "unknown") for r in rs if not r.get("success"))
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
                moving=all(is_moving(str(r.get("situation_set", ""))) for r in rs),
                stages=tuple(sorted(stages.items(), key=lambda kv: stage_rank.get(kv[0], 99))),
            )
        )
    return out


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
    "failure_stages",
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
            "paper_success_rate": s.paper_rate,
            "dtw_mean": None if s.dtw_mean is None else round(s.dtw_mean, 6),
            "dtw_n": s.dtw_n,
            "failure_reasons": s.reasons_text(),
            "failure_stages": s.stages_text(),
        }
        for s in summaries
    ]


def success_markdown(summaries: Sequence[SuccessSummary]) -> str:
    """Success rates with Wilson 95% intervals, the paper's rate where it reports one."""
    body = [
        [
            s.task,
            s.label,
            f"{s.successes}/{s.trials}",
            fmt_percent(s.rate),
            f"[{fmt_percent(s.low)}, {fmt_percent(s.high)}]",
            f"{s.strict}/{s.trials}",
            fmt_percent(s.paper_rate),
            fmt_number(s.dtw_mean),
            s.reasons_text(),
            s.stages_text(),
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
        "first failure by stage",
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
            lines.append(f"{'':35s}by stage: {s.stages_text()}")
    return "\n".join(lines) + "\n"


def write_success_tables(
    rows: Iterable[Row],
    out_dir: str | Path,
    stem: str = "success",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
    protocol: str | None = None,
) -> list[SuccessSummary]:
    """Write ``<stem>.csv`` and ``<stem>.md`` into ``out_dir``; return the summaries.
    ``protocol``: the paragraph the .md opens with (``experiments.table_protocol``; None:
    the one the rows tell)."""
    rows = list(rows)
    summaries = summarise_trials(rows, task_order, method_order)
    out = Path(out_dir)
    write_text_atomic(out / f"{stem}.csv", to_csv(success_records(summaries), SUCCESS_COLUMNS))
    text = rows_protocol(rows) if protocol is None else protocol
    write_text_atomic(out / f"{stem}.md", f"{text}\n\n{success_markdown(summaries)}")
    return summaries


OUTCOME_COLUMNS = (
    "task",
    "method",
    "variant",
    "situation",
    "success",
    "reason",
    "stage",
    "plans_checked",
    "plan_feasible",
)
"""The columns of :func:`write_outcomes`: which trial, and what happened in it."""


def write_outcomes(
    rows: Iterable[Row],
    out_dir: str | Path,
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
    columns: Sequence[str] = OUTCOME_COLUMNS,
    stem: str = "outcomes",
) -> Path:
    """Write ``<stem>.csv`` into ``out_dir``: one line per trial of ``rows`` with its
    ``columns`` (a field a row lacks is an empty cell), sorted by task and method (those in
    ``task_order``/``method_order`` first, in that order, then the rest by name), plan-rule
    variant and situation; return its path. Enough to recompute a run's success and paired
    tables without its ``trials.jsonl``."""
    rows = list(rows)
    tasks = ordered({str(r["task"]) for r in rows}, task_order)
    methods = ordered({str(r["method"]) for r in rows}, method_order)
    rows.sort(
        key=lambda r: (
            tasks.index(str(r["task"])),
            methods.index(str(r["method"])),
            r.get("variant", ""),
            r["situation"],
        )
    )
    records = [{c: r.get(c) for c in columns} for r in rows]
    return write_text_atomic(Path(out_dir) / f"{stem}.csv", to_csv(records, columns))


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
    outcome = outcomes_by(rows, lambda r: (r["task"], r.get("variant", ""), r["method"]))
    tasks = ordered({t for t, _, _ in outcome}, task_order)
    methods = ordered({m for _, _, m in outcome}, method_order)
    records = []
    for t, v in itertools.product(tasks, sorted({v for _, v, _ in outcome})):
        a = outcome.get((t, v, baseline))
        if not a:
            continue
        for m in methods:
            b = outcome.get((t, v, m))
            if m == baseline or not b:
                continue
            records.append(
                {
                    "task": t,
                    "variant": v,
                    "method_a": baseline,
                    "method_b": m,
                    **paired_counts(a, b),
                }
            )
    return records


def write_paired_table(
    rows: Iterable[Row],
    out_dir: str | Path,
    stem: str = "paired",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
    protocol: str | None = None,
) -> Path:
    """Write ``<stem>.csv`` and ``<stem>.md`` of :func:`paired_tests` (the .md says why when
    there is nothing to pair); return the .md path. ``protocol``: as for
    :func:`write_success_tables`."""
    rows_list = list(rows)
    records = paired_tests(rows_list, task_order=task_order, method_order=method_order)
    body = [
        [
            r["task"],
            r["variant"] or "defaults (shared, feasible, paced-slerp)",
            f"{r['method_a']} vs {r['method_b']}",
            f"{r['a_successes']}/{r['situations']} vs {r['b_successes']}/{r['situations']}",
            f"{r['a_only']} / {r['b_only']}",
            f"{r['mcnemar_p']:.2g}",
        ]
        for r in records
    ]
    header = ["task", "plan rules", "methods", "successes", "only A / only B", "McNemar p"]
    text = to_markdown(header, body)
    if not records:
        text = nothing_to_pair(rows_list) + "\n"
    intro = rows_protocol(rows_list) if protocol is None else protocol
    return write_table_pair(out_dir, stem, records, PAIRED_COLUMNS, intro, text)


def nothing_to_pair(rows: Sequence[Row], baseline: str = "fwmg") -> str:
    """Why a paired table is empty: the methods that ran, and what a pair needs."""
    methods = sorted({str(r["method"]) for r in rows})
    ran = ", ".join(methods) if methods else "no method"
    if baseline not in methods:
        need = f"{baseline} did not run"
    elif len(methods) == 1:
        need = f"only {baseline} ran"
    else:
        need = "no other method ran on the same task, plan rules and situations"
    return (
        f"No paired tests: they compare {baseline} with each other method on the same "
        f"situations, and {need} (methods here: {ran}). Run {baseline} and another method "
        f"with the same --out, e.g. `--method {baseline},tpgmm`."
    )
