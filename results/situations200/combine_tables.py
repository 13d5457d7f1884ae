"""Tables of results/situations200 from the rows of its runs (README.md):
`python results/situations200/combine_tables.py results/situations200/trials.jsonl results/situations200`.

Keeps the rows of code revision REVISION (the commit the runs used, see README.md) on the 200
situations sampled from seed 0, and writes, each file opening with its protocol:
evaluation.md/.csv (every method under both rule sets), paired.md/.csv (fwmg against every
other method, per rule set), rules_paired.md/.csv (each method, shared against paper) and
headline.md (per task and method: shared, paper, their McNemar p, and fwmg against the method
under the shared rules), coverage.md (the situations each method ran under each rule set) and
outcomes.csv (one line per trial: enough to recompute every table here)."""

import json
import sys
from pathlib import Path

from experiments.motion import PAPER_METHODS
from experiments.rules_tables import rules_tests, write_rules_table
from experiments.success_tables import paired_tests, summarise_trials
from experiments.table_format import fmt_percent, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import OUTCOME_COLUMNS as BASE_OUTCOME_COLUMNS
from experiments.tables import write_outcomes, write_paired_table, write_success_tables
from fwmg.atomic_file import write_text_atomic

REVISION = "ed0c54a61c2b"
ORDER = ["expert", *PAPER_METHODS, "dmp", "fwmg-direct"]
TASKS = ["flower_in_vase", "roller_on_holder"]
DEMOS = {
    t: [f"{t}_train_000.npz", f"{t}_train_001.npz"] for t in TASKS
}  # results/situations200/demos/<task>/train, the protocol's


def wanted(row: dict) -> bool:
    return (
        row.get("situation_set") == "sampled200"
        and row.get("seed") == 0
        and row.get("code_revision") == REVISION
        and row.get("variant", "") in ("", "paper")
    )


def headline(rows: list[dict], out: Path, protocol: str) -> Path:
    """Per task and method: shared and paper successes (Wilson 95%), McNemar shared vs paper,
    and fwmg vs the method under the shared rules."""
    summaries = {(s.task, s.method, s.variant): s for s in summarise_trials(rows, TASKS, ORDER)}
    rules = {(r["task"], r["method"]): r for r in rules_tests(rows, TASKS, ORDER)}
    versus = {
        (r["task"], r["method_b"]): r
        for r in paired_tests(rows, "fwmg", TASKS, ORDER)
        if not r["variant"]
    }
    body = []
    for t in TASKS:
        for m in ORDER:
            new, old = summaries.get((t, m, "")), summaries.get((t, m, "paper"))
            if new is None and old is None:
                continue

            def cell(s):  # type: ignore[no-untyped-def]
                if s is None:
                    return "not run"
                return f"{s.successes}/{s.trials} = {fmt_percent(s.rate)} [{fmt_percent(s.low)}, {fmt_percent(s.high)}]"

            r, v = rules.get((t, m)), versus.get((t, m))
            body.append(
                [
                    t,
                    m,
                    cell(new),
                    new.stages_text() if new else "-",
                    cell(old),
                    "-"
                    if r is None
                    else f"{r['shared_only']} / {r['paper_only']}, p = {r['mcnemar_p']:.2g}",
                    "-"
                    if v is None
                    else f"{v['a_only']} / {v['b_only']}, p = {v['mcnemar_p']:.2g}",
                ]
            )
    header = [
        "task",
        "method",
        "shared rules (new)",
        "first failure by stage (shared)",
        "paper rules (old)",
        "only shared / only paper, McNemar",
        "fwmg vs method (shared): only fwmg / only method, McNemar",
    ]
    return write_text_atomic(out / "headline.md", f"{protocol}\n\n{to_markdown(header, body)}")


OUTCOME_COLUMNS = [*BASE_OUTCOME_COLUMNS, "source_turn_deg", "yaw_offset_deg"]
"""The common columns and how far each plan turned the source and the grasp's yaw."""


def _ranges(indices: list[int]) -> str:
    """``[0, 1, 2, 5]`` as ``0-2, 5``."""
    out, start = [], None
    for i, k in enumerate(indices):
        if start is None:
            start = k
        if i + 1 == len(indices) or indices[i + 1] != k + 1:
            out.append(f"{start}" if start == k else f"{start}-{k}")
            start = None
    return ", ".join(out)


def coverage(rows: list[dict], out: Path, protocol: str) -> Path:
    """The situations each (task, method, rule set) ran."""
    ran: dict[tuple[str, str, str], list[int]] = {}
    for r in rows:
        ran.setdefault((r["task"], r["method"], r["variant"] or "shared"), []).append(
            r["situation"]
        )
    body = [
        [t, m, v, str(len(ran[(t, m, v)])), _ranges(sorted(ran[(t, m, v)]))]
        for t in TASKS
        for m in ORDER
        for v in ("shared", "paper")
        if (t, m, v) in ran
    ]
    header = ["task", "method", "plan rules", "situations", "which (of the 200)"]
    return write_text_atomic(out / "coverage.md", f"{protocol}\n\n{to_markdown(header, body)}")


NAMES = {
    "expert": "scripted expert (ceiling)",
    "fwmg": "frame-weighted (fwmg)",
    "tpgmm-augmented": "augmented TP-GMM",
    "tpgmm": "TP-GMM",
    "fixed-f2-0": "f2 = 0",
    "fixed-f2-1": "f2 = 1",
    "linear-f2": "linear f2",
    "switch-f2": "switch f2 (MimicGen-like)",
    "dmp": "DMP",
    "fwmg-direct": "fwmg-direct (K = 3, one segment)",
}


def front_page(rows: list[dict], out: Path) -> Path:
    """The README's table: per method and task, the shared rules' success with its Wilson
    interval, the paper rules' on the same situations beside it."""
    summaries = {(s.task, s.method, s.variant): s for s in summarise_trials(rows, TASKS, ORDER)}

    def cell(t: str, m: str) -> str:
        new, old = summaries.get((t, m, "")), summaries.get((t, m, "paper"))
        if new is None:
            return "not run"
        text = f"{new.successes}/{new.trials} = {fmt_percent(new.rate)} [{fmt_percent(new.low)}, {fmt_percent(new.high)}]"
        return text + (f" ({old.successes}/{old.trials})" if old is not None else "")

    body = [
        [NAMES[m], cell(TASKS[0], m), cell(TASKS[1], m)]
        for m in ORDER
        if any((t, m, "") in summaries for t in TASKS)
    ]
    header = ["method", "flower: shared rules (paper rules)", "roller: shared rules (paper rules)"]
    return write_text_atomic(out / "front_page.md", to_markdown(header, body) + "\n")


if __name__ == "__main__":
    with open(sys.argv[1]) as f:
        rows = [r for r in map(json.loads, f) if wanted(r)]
    out = Path(sys.argv[2])
    protocol = rows_protocol(rows, DEMOS)
    write_success_tables(rows, out, "evaluation", TASKS, ORDER, protocol)
    write_paired_table(rows, out, "paired", TASKS, ORDER, protocol)
    write_rules_table(rows, out, "rules_paired", TASKS, ORDER, protocol)
    headline(rows, out, protocol)
    coverage(rows, out, protocol)
    write_outcomes(rows, out, TASKS, ORDER, OUTCOME_COLUMNS)
    front_page(rows, out)
