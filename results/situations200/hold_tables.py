"""Tables of today's shared rules (an insertion's orientation held from the demos' entry into
the target) on the 200 situations: `python results/situations200/hold_tables.py NOW_DIR
results/situations200`.

NOW_DIR/trials.jsonl: the rows of code revision REVISION (commit 94c81b5), made on this machine
by `run_groups.py NOW_DIR entry-hold` (README.md). The grasp-side rows before the hold are the
committed outcomes.csv's rows without a mark (code revision 82452ab4a55c, another CPU): the
rules `--plan-rules release-orientation` keeps. Frame-weighted under `release-orientation` was
rerun here too, which measures what the change of machine alone does.

Writes, each file opening with its protocol: hold_paired.md/.csv (each method, today's shared
rules against the grasp sides before the hold, paired by situation), hold_headline.md (today's
successes with Wilson intervals and frame-weighted against each method, exact McNemar, all on
this machine's rows) and hold_outcomes.csv (one line per trial of NOW_DIR)."""

import csv
import sys
from pathlib import Path

from experiments.motion import PAPER_METHODS
from experiments.paired_outcomes import outcomes_by, paired_cells, paired_counts, write_table_pair
from experiments.stats import wilson_interval
from experiments.success_tables import PAIRED_COLUMNS, summarise_trials
from experiments.table_format import fmt_percent, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import OUTCOME_COLUMNS, read_rows, write_outcomes
from fwmg.atomic_file import write_text_atomic

REVISION = "14076a18a2ef"
BEFORE = "82452ab4a55c"
RELEASE = "release-orientation"
ORDER = ["expert", *PAPER_METHODS, "dmp", "fwmg-direct"]
TASKS = ["flower_in_vase", "roller_on_holder"]
DEMOS = {t: [f"{t}_train_000.npz", f"{t}_train_001.npz"] for t in TASKS}
COLUMNS = ["task", "method", "rules", *PAIRED_COLUMNS[4:]]
"""hold_paired.csv's columns: a is today's rules, b the grasp sides before the hold."""


def now_rows(path: Path) -> list[dict]:
    rows = [
        r
        for r in read_rows(path)
        if r.get("situation_set") == "sampled200"
        and r.get("seed") == 0
        and r.get("code_revision") == REVISION
    ]
    if not rows:
        raise SystemExit(f"{path}: no rows of code revision {REVISION} on sampled200, seed 0")
    return rows


def committed_rows(path: Path) -> list[dict]:
    """The committed grasp-side rows (no mark) as rows of the rules that keep them."""
    with path.open(newline="") as f:
        return [
            {
                "task": r["task"],
                "method": r["method"],
                "variant": RELEASE,
                "situation_set": "sampled200",
                "situation": int(r["situation"]),
                "seed": 0,
                "success": r["success"] == "True",
            }
            for r in csv.DictReader(f)
            if r["variant"] == ""
        ]


def _key(r: dict) -> tuple[str, str, str]:
    return (r["task"], r["method"], r.get("variant", ""))


def _order(k: tuple[str, str, str]) -> tuple[int, int, str]:
    return (TASKS.index(k[0]), ORDER.index(k[1]), k[2])


def hold_paired(now: list[dict], before: list[dict], out: Path, protocol: str) -> Path:
    """Per task and method: today's shared rules (a) against the grasp sides before the hold
    (b, the committed rows); and frame-weighted's `release-orientation` rows of this machine
    (a) against the committed ones (b): the machine alone."""
    today, then = outcomes_by(now, _key), outcomes_by(before, _key)
    records = []
    for k in sorted(today, key=_order):
        b = then.get((k[0], k[1], RELEASE))
        if b is None or k[1] == "expert":
            continue
        rules = "shared" if k[2] == "" else f"{k[2]} (this machine)"
        records.append({"task": k[0], "method": k[1], "rules": rules, **paired_counts(today[k], b)})
    for k in sorted(today, key=_order):  # both rule sets on this machine
        b = today.get((k[0], k[1], RELEASE))
        if k[2] == "" and b is not None:
            counts = paired_counts(today[k], b)
            records.append(
                {"task": k[0], "method": k[1], "rules": f"shared against {RELEASE}", **counts}
            )
    body = [[r["task"], r["method"], r["rules"], *paired_cells(r)] for r in records]
    header = [
        "task",
        "method",
        "today (rules)",
        "grasp sides before the hold (committed)",
        "only today / only before",
        "McNemar p",
    ]
    intro = (
        f"{protocol}\nToday: code revision `{REVISION}` on this machine (AVX2, OpenBLAS "
        f"Haswell). Before: the committed rows without a mark in outcomes.csv, code revision "
        f"`{BEFORE}` on another CPU: the grasp-side rules that `--plan-rules {RELEASE}` keeps. "
        f"The `{RELEASE} (this machine)` rows rerun those rules here: what the machine alone "
        f"changes; the `shared against {RELEASE}` rows pair the two rule sets on this machine "
        "(the second column is then this machine's)."
    )
    return write_table_pair(out, "hold_paired", records, COLUMNS, intro, to_markdown(header, body))


def committed_expert(path: Path) -> list[dict]:
    """The committed expert rows (its plans do not use the demos, so no rule of today's
    changes them; another CPU), as rows of today's shared rules."""
    with path.open(newline="") as f:
        return [
            {
                "task": r["task"],
                "method": "expert",
                "variant": "",
                "situation_set": "sampled200",
                "situation": int(r["situation"]),
                "seed": 0,
                "success": r["success"] == "True",
                "reason": r["reason"] or None,
                "stage": r["stage"] or None,
            }
            for r in csv.DictReader(f)
            if r["variant"] == "" and r["method"] == "expert"
        ]


def hold_headline(now: list[dict], out: Path, protocol: str, expert: list[dict]) -> Path:
    """Today's shared rules: successes with Wilson 95 % intervals, the first failure by stage,
    and frame-weighted against each method (exact McNemar, common situations); the committed
    ``expert`` rows where this run has none of its own."""
    shared = [r for r in now if r.get("variant", "") == ""]
    if not any(r["method"] == "expert" for r in shared):
        shared += expert
        protocol += (
            f"\nThe `expert` rows are the committed ones (code revision `{BEFORE}`, another CPU): "
            "its plans do not use the demos, so the entry hold does not change them."
        )
    by = outcomes_by(shared, lambda r: (r["task"], r["method"]))
    summaries = {(s.task, s.method): s for s in summarise_trials(shared)}
    lines = [protocol, ""]
    for task in TASKS:
        lines.append(f"## {task}\n")
        body = []
        ours = by.get((task, "fwmg"), {})
        for m in sorted({k[1] for k in by if k[0] == task}, key=ORDER.index):
            outcome = by[(task, m)]
            n, k = len(outcome), sum(outcome.values())
            ci = wilson_interval(k, n)
            versus = "-"
            if m != "fwmg" and ours:
                c = paired_counts(ours, outcome)
                versus = f"{c['a_only']} / {c['b_only']}, p = {c['mcnemar_p']:.2g}"
            s = summaries[(task, m)]
            body.append(
                [
                    m,
                    f"{k}/{n}",
                    f"{fmt_percent(k / n)} [{fmt_percent(ci.low)}, {fmt_percent(ci.high)}]",
                    versus,
                    s.stages_text(),
                ]
            )
        header = ["method", "success", "rate [Wilson 95%]", "fwmg only / method only", "stages"]
        lines += [to_markdown(header, body), ""]
    return write_text_atomic(out / "hold_headline.md", "\n".join(lines))


def main() -> None:
    now_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    now = now_rows(now_dir / "trials.jsonl")
    before = committed_rows(out / "outcomes.csv")
    protocol = rows_protocol(now, DEMOS)
    print(hold_paired(now, before, out, protocol))
    print(hold_headline(now, out, protocol, committed_expert(out / "outcomes.csv")))
    columns = [*OUTCOME_COLUMNS, "source_turn_deg", "yaw_offset_deg"]
    print(write_outcomes(now, out, TASKS, ORDER, columns, stem="hold_outcomes"))


if __name__ == "__main__":
    main()
