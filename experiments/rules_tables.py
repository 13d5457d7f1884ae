"""Each method under the plan rule sets (``experiments.plan_rules``), paired on the same
situations: exact McNemar tests of ``shared`` against each other rule set (``paper``,
``release-orientation``).

Rows of a variant with another rule set pair with the rows of the same variant without it
(same task, method, situation set and index). Nothing here runs a trial.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from experiments.paired_outcomes import outcomes_by, paired_counts, write_table_pair
from experiments.plan_options import DEFAULT_PLAN_RULES, PLAN_RULES
from experiments.results import Row
from experiments.table_format import ordered, to_markdown
from experiments.table_protocol import rows_protocol

RULES_COLUMNS = (
    "task",
    "method",
    "variant",
    "rules",
    "situations",
    "shared_successes",
    "other_successes",
    "shared_only",
    "other_only",
    "mcnemar_p",
)


def _split_rules(variant: str) -> tuple[str, str]:
    """(the variant without its plan rule set, the rule set)."""
    parts = [p for p in variant.split("+") if p]
    rules = next((p for p in parts if p in PLAN_RULES), DEFAULT_PLAN_RULES)
    return "+".join(p for p in parts if p != rules), rules


def rules_tests(
    rows: Iterable[Row], task_order: Sequence[str] = (), method_order: Sequence[str] = ()
) -> list[dict[str, Any]]:
    """Per (task, method, other parts of the variant, other rule set): ``shared`` against that
    rule set on their common situations."""

    def key(r: Row) -> tuple[str, str, str, str]:
        base, rules = _split_rules(str(r.get("variant", "")))
        return (r["task"], r["method"], base, rules)

    outcome = outcomes_by(rows, key)
    tasks = ordered({k[0] for k in outcome}, task_order)
    methods = ordered({k[1] for k in outcome}, method_order)
    records = []
    others = [r for r in PLAN_RULES if r != DEFAULT_PLAN_RULES]
    variants = sorted({k[2] for k in outcome})
    for t, m, v, rules in itertools.product(tasks, methods, variants, others):
        a, b = outcome.get((t, m, v, DEFAULT_PLAN_RULES)), outcome.get((t, m, v, rules))
        if not a or not b:
            continue
        counts = paired_counts(a, b)
        records.append(
            {
                "task": t,
                "method": m,
                "variant": v,
                "rules": rules,
                "situations": counts["situations"],
                "shared_successes": counts["a_successes"],
                "other_successes": counts["b_successes"],
                "shared_only": counts["a_only"],
                "other_only": counts["b_only"],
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
            f"`{r['rules']}`",
            f"{r['shared_successes']}/{r['situations']}",
            f"{r['other_successes']}/{r['situations']}",
            f"{r['shared_only']} / {r['other_only']}",
            f"{r['mcnemar_p']:.2g}",
        ]
        for r in records
    ]
    header = [
        "task",
        "method",
        "other options",
        "rule set",
        "shared",
        "that rule set",
        "only shared / only that set",
        "McNemar p",
    ]
    intro = rows_protocol(rows) if protocol is None else protocol
    return write_table_pair(out_dir, stem, records, RULES_COLUMNS, intro, to_markdown(header, body))
