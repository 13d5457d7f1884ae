"""The obstacle task under today's shared rules (an insertion's orientation held from the demos'
entry into the target, which flower_past_obstacle declares):
`python results/beyond_tasks/hold_tables.py NOW_DIR BEFORE_DIR results/beyond_tasks`.

NOW_DIR: the rows of code revision REVISION (commit d4271f8), made on this machine by
`run_groups.py NOW_DIR --current-rules` with the groups of README.md ("Under the entry hold").
BEFORE_DIR: the grasp-side rows of code revision BEFORE (commit d672c04, the same machine), the
rules that `--plan-rules release-orientation` keeps (`sides_paired.md`). Both hold
`trials.jsonl` and `two_frames/trials.jsonl` (fwmg on the demos without the bar's frame).

Writes, each file opening with its protocol: hold_paired.md/.csv (each method that ran under
both, today's rules against the grasp sides, paired by situation), hold_headline.md (today's
successes with Wilson intervals, fwmg against each method by the exact McNemar test on the
situations both ran, the first failure by stage; the expert's rows are the report's, its plans
use no demos) and hold_outcomes.csv (one line per trial of both rule sets: enough to recompute
both tables)."""

import sys
from pathlib import Path

from combine_tables import TWO_FRAMES, report_outcomes

from experiments.paired_outcomes import outcomes_by, paired_cells, paired_counts, write_table_pair
from experiments.stats import wilson_interval
from experiments.success_tables import OUTCOME_COLUMNS, PAIRED_COLUMNS, summarise_trials
from experiments.table_format import fmt_percent, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import read_rows, write_outcomes
from fwmg.atomic_file import write_text_atomic

TASK = "flower_past_obstacle"
REVISION = "8907c0532fb7"
BEFORE = "25d71c05e67e"
REPORT = "48ccecf3a803"
RELEASE = "release-orientation"
ORDER = ["expert", "fwmg", TWO_FRAMES, "fwmg-direct", "tpgmm-augmented", "tpgmm", "dmp"]
DEMOS = {TASK: [f"{TASK}_train_000.npz", f"{TASK}_train_001.npz"]}
COLUMNS = ["task", "method", "orientation", *PAIRED_COLUMNS[4:]]
"""hold_paired.csv's columns: a is today's rules, b the grasp sides before the hold."""


def rows_of(folder: Path, revision: str, variant: str | None = None) -> list[dict]:
    """The obstacle rows of ``revision`` on the 200 situations of seed 0 in ``folder`` (the
    two-frame fwmg's under :data:`TWO_FRAMES`); ``variant``: the plan rules to file them
    under (the grasp-side rows were made as their revision's shared rules)."""
    rows = []
    for path, label in (
        (folder / "trials.jsonl", None),
        (folder / "two_frames/trials.jsonl", TWO_FRAMES),
    ):
        for r in read_rows(path) if path.exists() else []:
            if (
                r.get("task") == TASK
                and r.get("situation_set") == "sampled200"
                and r.get("seed") == 0
                and r.get("code_revision") == revision
            ):
                r = {**r, "method": label or r["method"]}
                if variant is not None:
                    r["variant"] = _relabel(r.get("variant", ""), variant)
                rows.append(r)
    if not rows:
        raise SystemExit(f"{folder}: no {TASK} rows of code revision {revision}")
    return rows


def _relabel(variant: str, rules: str) -> str:
    """A grasp-side row's variant under today's names: the rules, then its orientation rule."""
    return rules if variant == "" else f"{rules}+{variant}"


def _orientation(variant: str) -> str:
    return "learned" if "learned" in variant else "paced-slerp"


def hold_paired(now: list[dict], before: list[dict], out: Path, protocol: str) -> Path:
    """Per method and orientation rule: today's shared rules (a) against the grasp sides (b)."""
    key = lambda r: (r["method"], _orientation(r.get("variant", "")))  # noqa: E731
    today, then = outcomes_by(now, key), outcomes_by(before, key)
    records = [
        {"task": TASK, "method": k[0], "orientation": k[1], **paired_counts(today[k], then[k])}
        for k in sorted(today, key=lambda k: (ORDER.index(k[0]), k[1] != "paced-slerp"))
        if k in then
    ]
    body = [[r["method"], r["orientation"], *paired_cells(r)] for r in records]
    header = [
        "method",
        "orientation",
        "entry hold",
        "grasp sides",
        "only hold / only before",
        "McNemar p",
    ]
    intro = (
        f"{protocol}\nThe entry hold: code revision `{REVISION}`; the grasp sides before it: code "
        f"revision `{BEFORE}` (the rules `--plan-rules {RELEASE}` keeps); both on this machine "
        "(AVX2, OpenBLAS Haswell), on the same 200 situations and demos."
    )
    return write_table_pair(out, "hold_paired", records, COLUMNS, intro, to_markdown(header, body))


def report_expert(path: Path) -> list[dict]:
    """The report's expert rows (outcomes.csv): its plans use no demos, so the hold does not
    change them."""
    return [
        r
        for r in report_outcomes(path)
        if r["task"] == TASK and r["method"] == "expert" and r["variant"] == ""
    ]


def hold_headline(now: list[dict], expert: list[dict], out: Path, protocol: str) -> Path:
    """Today's rows: successes, Wilson 95 % intervals, fwmg (same orientation rule) against
    each method, the first failure by stage."""
    rows = now + expert
    key = lambda r: (r["method"], _orientation(r.get("variant", "")))  # noqa: E731
    by = outcomes_by(rows, key)
    summaries = {(s.method, s.variant): s for s in summarise_trials(rows)}
    body = []
    for k in sorted(by, key=lambda k: (ORDER.index(k[0]), k[1] != "paced-slerp")):
        outcome = by[k]
        n, wins = len(outcome), sum(outcome.values())
        ci = wilson_interval(wins, n)
        ours = (
            by.get(("fwmg", k[1]), {}) if k[0] != "expert" else by.get(("fwmg", "paced-slerp"), {})
        )
        versus = "-"
        if k[0] != "fwmg" and ours:
            c = paired_counts(ours, outcome)
            versus = f"{c['a_only']} / {c['b_only']}, p = {c['mcnemar_p']:.2g}"
        variant = next(r.get("variant", "") for r in rows if key(r) == k)
        body.append(
            [
                k[0],
                "its own" if k[0] == "expert" else k[1],
                f"{wins}/{n}",
                f"{fmt_percent(wins / n)} [{fmt_percent(ci.low)}, {fmt_percent(ci.high)}]",
                versus,
                summaries[(k[0], variant)].stages_text(),
            ]
        )
    header = [
        "method",
        "orientation",
        "success",
        "rate [Wilson 95%]",
        "fwmg only / method only",
        "stages",
    ]
    intro = (
        f"{protocol}\nCode revision `{REVISION}` (today's shared rules, the entry hold "
        f"included), this machine. The expert's rows are the report's (code revision `{REPORT}`): "
        "its plans use no demos. `fwmg only / method only`: against fwmg under the same "
        "orientation rule (the expert: against fwmg's default), exact McNemar."
    )
    return write_text_atomic(out / "hold_headline.md", f"{intro}\n\n{to_markdown(header, body)}\n")


def main() -> None:
    now_dir, before_dir, out = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    now = rows_of(now_dir, REVISION)
    before = rows_of(before_dir, BEFORE, variant=RELEASE)
    protocol = rows_protocol(now, DEMOS)
    print(hold_paired(now, before, out, protocol))
    print(hold_headline(now, report_expert(out / "outcomes.csv"), out, protocol))
    print(write_outcomes(now + before, out, [TASK], ORDER, OUTCOME_COLUMNS, stem="hold_outcomes"))


if __name__ == "__main__":
    main()
