"""Each method under the two plan rule sets (``experiments.plan_rules``), paired on the same
situations: exact McNemar tests of ``shared`` against ``paper``.

Rows of a variant with the ``paper`` rule pair with the rows of the same variant without it
(same task, method, situation set and index). Nothing here runs a trial.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from experiments.paired_outcomes import outcomes_by, paired_counts, write_table_pair
from experiments.results import Row
from experiments.table_format import ordered, to_markdown
from experiments.table_protocol import rows_protocol

RULES_COLUMNS = (
    "task",
    "method",
    "variant",
    "situations",
    "shared_successes",
    "paper_successes",
    "shared_only",
    "paper_only",
    "mcnemar_p",
)


def _split_rules(variant: str) -> tuple[str, str]:
    """(the variant without its plan rule set, the rule set)."""
    parts = [p for p in variant.split("+") if p]
    rules = "paper" if "paper" in parts else "shared"
    return "+".join(p for p in parts if p != "paper"), rules


def rules_tests(
    rows: Iterable[Row], task_order: Sequence[str] = (), method_order: Sequence[str] = ()
) -> list[dict[str, Any]]:
    """Per (task, method, other rules): ``shared`` vs ``paper`` on their common situations."""

    def key(r: Row) -> tuple[str, str, str, str]:
        base, rules = _split_rules(str(r.get("variant", "")))
        return (r["task"], r["method"], base, rules)

    outcome = outcomes_by(rows, key)
    tasks = ordered({k[0] for k in outcome}, task_order)
    methods = ordered({k[1] for k in outcome}, method_order)
    records = []
    for t, m, v in itertools.product(tasks, methods, sorted({k[2] for k in outcome})):
        a, b = outcome.get((t, m, v, "shared")), outcome.get((t, m, v, "paper"))
        if not a or not b:
            continue
        counts = paired_counts(a, b)
        records.append(
            {
                "task": t,
                "method": m,
                "variant": v,
                "situations": counts["situations"],
                "shared_successes": counts["a_successes"],
                "paper_successes": counts["b_successes"],
                "shared_only": counts["a_only"],
                "paper_only": counts["b_only"],
                "mcnemar_p": counts["mcnemar_p"],
            }
        )
    return records


def write_rules_table(
    rows: Iterable[Row],
    out_dir: str | Path,
    stem: str = "rules_paired",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
    protocol: str | None = None,
) -> Path:
    """Write ``<stem>.csv`` and ``<stem>.md`` of :func:`rules_tests`; return the .md path."""
    rows = list(rows)
    records = rules_tests(rows, task_order, method_order)
    body = [
        [
            r["task"],
            r["method"],
            r["variant"] or "defaults",
            f"{r['shared_successes']}/{r['situations']}",
            f"{r['paper_successes']}/{r['situations']}",
            f"{r['shared_only']} / {r['paper_only']}",
            f"{r['mcnemar_p']:.2g}",
        ]
        for r in records
    ]
    header = [
        "task",
        "method",
        "other rules",
        "shared",
        "paper",
        "only shared / only paper",
        "McNemar p",
    ]
    intro = rows_protocol(rows) if protocol is None else protocol
    return write_table_pair(out_dir, stem, records, RULES_COLUMNS, intro, to_markdown(header, body))
