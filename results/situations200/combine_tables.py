"""Tables of results/situations200 from the rows of its runs (README.md):
`python results/situations200/combine_tables.py NEW/trials.jsonl OLD/trials.jsonl results/situations200`.

NEW: the rows of code revision REVISION (commit 3818c40, the shared rules with the grasp-side
turns) of every learner under the shared rules. OLD: the rows of revision PREVIOUS (commit
fa9f7cd): the expert's and every method's under the paper rules, whose code the grasp-side
commit does not touch (five situations per task of each were rerun at REVISION and came out
identical, README.md), and every method's under the shared rules with the quarter turns,
marked `quarter-turns` here (the rule before; the with and without of the new one).

Writes, each file opening with its protocol: evaluation.md/.csv (every method under every
rule set), paired.md/.csv (fwmg against every other method, per rule set), rules_paired.md/.csv
(each method, shared against paper), sides_paired.md/.csv (each method, the grasp sides against
the quarter turns), headline.md (per task and method all three with their McNemar p, and fwmg
against the method under the shared rules), coverage.md (the situations each method ran under
each rule set), outcomes.csv (one line per trial: enough to recompute every table here) and
front_page.md (the README's table)."""

import sys
from pathlib import Path

from experiments.motion import PAPER_METHODS
from experiments.paired_outcomes import outcomes_by, paired_cells, paired_counts, write_table_pair
from experiments.rules_tables import rules_tests, write_rules_table
from experiments.success_tables import PAIRED_COLUMNS, paired_tests, summarise_trials
from experiments.table_format import fmt_percent, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import OUTCOME_COLUMNS as BASE_OUTCOME_COLUMNS
from experiments.tables import read_rows, write_outcomes, write_paired_table, write_success_tables
from fwmg.atomic_file import write_text_atomic

REVISION = "82452ab4a55c"
PREVIOUS = "ed0c54a61c2b"
QUARTER = "quarter-turns"
"""The mark of the previous shared rules' rows (the source body's quarter turns)."""
QUARTER_TEXT = (
    "the shared rules before the grasp sides (commit fa9f7cd, code revision `ed0c54a61c2b`): "
    "the source frame turned by the source body's quarter turns (0, +-90, 180 degrees), 4 per "
    "demo; otherwise as the rows without a mark."
)
ORDER = ["expert", *PAPER_METHODS, "dmp", "fwmg-direct"]
TASKS = ["flower_in_vase", "roller_on_holder"]
DEMOS = {
    t: [f"{t}_train_000.npz", f"{t}_train_001.npz"] for t in TASKS
}  # results/situations200/demos/<task>/train, the protocol's


def _ours(row: dict) -> bool:
    return row.get("situation_set") == "sampled200" and row.get("seed") == 0


def combined_rows(new: list[dict], old: list[dict]) -> list[dict]:
    """The new store's shared rows of the learners, the old store's expert and paper rows, and
    the old store's shared rows of the learners marked :data:`QUARTER`."""
    rows = [
        r
        for r in new
        if _ours(r)
        and r.get("code_revision") == REVISION
        and r.get("variant", "") == ""
        and r["method"] != "expert"
    ]
    for r in old:
        if not _ours(r) or r.get("code_revision") != PREVIOUS:
            continue
        variant = r.get("variant", "")
        if variant == "paper" or (variant == "" and r["method"] == "expert"):
            rows.append(r)
        elif variant == "":
            rows.append({**r, "variant": QUARTER})
    return rows


def sides_tests(rows: list[dict]) -> list[dict]:
    """Per (task, method): the shared rules with the grasp sides against the quarter turns."""
    outcome = outcomes_by(rows, lambda r: (r["task"], r["method"], r.get("variant", "")))
    records = []
    for t in TASKS:
        for m in ORDER:
            a, b = outcome.get((t, m, "")), outcome.get((t, m, QUARTER))
            if a and b:
                records.append({"task": t, "method": m, **paired_counts(a, b)})
    return records


SIDES_COLUMNS = ["task", "method", *PAIRED_COLUMNS[PAIRED_COLUMNS.index("situations") :]]


def write_sides_table(rows: list[dict], out: Path, protocol: str) -> Path:
    records = sides_tests(rows)
    body = [[r["task"], r["method"], *paired_cells(r)] for r in records]
    header = [
        "task",
        "method",
        "grasp sides (new)",
        "quarter turns (before)",
        "only new / only before",
        "McNemar p",
    ]
    return write_table_pair(
        out, "sides_paired", records, SIDES_COLUMNS, protocol, to_markdown(header, body)
    )


def headline(rows: list[dict], out: Path, protocol: str) -> Path:
    """Per task and method: shared and paper successes (Wilson 95%), McNemar shared vs paper,
    and fwmg vs the method under the shared rules."""
    summaries = {(s.task, s.method, s.variant): s for s in summarise_trials(rows, TASKS, ORDER)}
    rules = {
        (r["task"], r["method"]): r
        for r in rules_tests(rows, TASKS, ORDER)
        if not r["variant"] and r["rules"] == "paper"
    }
    sides = {(r["task"], r["method"]): r for r in sides_tests(rows)}
    versus = {
        (r["task"], r["method_b"]): r
        for r in paired_tests(rows, "fwmg", TASKS, ORDER)
        if not r["variant"]
    }
    body = []
    for t in TASKS:
        for m in ORDER:
            new, old = summaries.get((t, m, "")), summaries.get((t, m, "paper"))
            quarter = summaries.get((t, m, QUARTER))
            if new is None and old is None:
                continue

            def cell(s):  # type: ignore[no-untyped-def]
                if s is None:
                    return "not run"
                return f"{s.successes}/{s.trials} = {fmt_percent(s.rate)} [{fmt_percent(s.low)}, {fmt_percent(s.high)}]"

            r, v, q = rules.get((t, m)), versus.get((t, m)), sides.get((t, m))
            body.append(
                [
                    t,
                    m,
                    cell(new),
                    new.stages_text() if new else "-",
                    cell(quarter),
                    "-"
                    if q is None
                    else f"{q['a_only']} / {q['b_only']}, p = {q['mcnemar_p']:.2g}",
                    cell(old),
                    "-"
                    if r is None
                    else f"{r['shared_only']} / {r['other_only']}, p = {r['mcnemar_p']:.2g}",
                    "-"
                    if v is None
                    else f"{v['a_only']} / {v['b_only']}, p = {v['mcnemar_p']:.2g}",
                ]
            )
    header = [
        "task",
        "method",
        "shared rules (grasp sides)",
        "first failure by stage (shared)",
        "shared rules, quarter turns (before)",
        "only grasp sides / only quarter turns, McNemar",
        "paper rules",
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
        for v in ("shared", QUARTER, "paper")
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
        quarter = summaries.get((t, m, QUARTER))
        before = "" if quarter is None else f"{quarter.successes}/{quarter.trials}"
        paper = "" if old is None else f"{old.successes}/{old.trials}"
        return text + f" ({before}; {paper})" if before or paper else text

    body = [
        [NAMES[m], cell(TASKS[0], m), cell(TASKS[1], m)]
        for m in ORDER
        if any((t, m, "") in summaries for t in TASKS)
    ]
    header = [
        "method",
        "flower: shared rules (quarter turns; paper rules)",
        "roller: shared rules (quarter turns; paper rules)",
    ]
    return write_text_atomic(out / "front_page.md", to_markdown(header, body) + "\n")


if __name__ == "__main__":
    new, old = (read_rows(p) for p in sys.argv[1:3])
    rows = combined_rows(new, old)
    out = Path(sys.argv[3])
    protocol = rows_protocol(rows, DEMOS, {QUARTER: QUARTER_TEXT})
    write_success_tables(rows, out, "evaluation", TASKS, ORDER, protocol)
    write_paired_table(rows, out, "paired", TASKS, ORDER, protocol)
    write_rules_table(rows, out, "rules_paired", TASKS, ORDER, protocol)
    write_sides_table(rows, out, protocol)
    headline(rows, out, protocol)
    coverage(rows, out, protocol)
    write_outcomes(rows, out, TASKS, ORDER, OUTCOME_COLUMNS)
    front_page(rows, out)
