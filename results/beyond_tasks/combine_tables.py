"""Tables of results/beyond_tasks from the rows of its runs (run.sh, README.md):
`python results/beyond_tasks/combine_tables.py ROWS_DIR results/beyond_tasks [NOW_DIR]`.

Reads ROWS_DIR/trials.jsonl (every method, both orientation rules, the expert) and
ROWS_DIR/two_frames/trials.jsonl (fwmg on the obstacle task's demos without the obstacle's
frame), keeps the rows of code revision REVISION on the 200 situations sampled from seed 0, and
writes, each file opening with its protocol: evaluation.md/.csv (the success tables of
`fwmg evaluate`, the first failure by stage included), headline.md (per task: every method and
orientation rule, and the two-frame fwmg, with Wilson 95 % intervals, the exact McNemar test
against fwmg with its defaults and against fwmg under the same orientation rule, each on the
situations both ran, and the first failure by stage),
outcomes.csv (one line per trial: enough to recompute every table here) and, given NOW_DIR
(the rows of `run_groups.py NOW_DIR --current-rules`), sides_paired.md/.csv: each of those rows under today's
shared rules against the report's, paired.

`combine_tables.py --paired-only results/beyond_tasks NOW_DIR`: sides_paired.md/.csv alone, the
report's side read from the committed outcomes.csv (for when the report's rows are gone), today's
from NOW_DIR's rows of the one code revision they hold."""

import csv
import json
import sys
from pathlib import Path

from experiments.paired_outcomes import outcomes_by, paired_cells, paired_counts, write_table_pair
from experiments.success_tables import PAIRED_COLUMNS, summarise_trials
from experiments.table_format import fmt_percent, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import write_outcomes, write_success_tables
from fwmg.atomic_file import write_text_atomic

REVISION = "48ccecf3a803"
CURRENT = "67e51529c2af"
"""The code revision of the rows under today's shared rules (`run_groups.py OUT --current-rules`, commit
b0b00d2): the source frame turned to the object's grasp sides, 22.5 degrees, 8 per demo."""
TASKS = ["cup_pour", "flower_past_obstacle"]
ORDER = ["expert", "fwmg", "fwmg-direct", "tpgmm-augmented", "tpgmm", "dmp"]
TWO_FRAMES = "fwmg, two frames"
"""The method label of fwmg fitted on the obstacle task's demos without the obstacle's frame."""
DEMOS = {t: [f"{t}_train_000.npz", f"{t}_train_001.npz"] for t in TASKS}


def read(path: Path, revision: str = REVISION) -> list[dict]:
    """The rows of ``path`` of code revision ``revision`` on the 200 situations of seed 0."""
    if not path.exists():
        return []
    with open(path) as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return [
        r
        for r in rows
        if r.get("situation_set") == "sampled200"
        and r.get("seed") == 0
        and r.get("code_revision") == revision
    ]


def relabelled(two_frames: list[dict]) -> list[dict]:
    """The two-frame fwmg's rows under their own method label, :data:`TWO_FRAMES`."""
    return [{**r, "method": TWO_FRAMES} for r in two_frames]


def interval(successes: int, trials: int, low: float, high: float) -> str:
    rate = successes / trials if trials else 0.0
    return f"{successes}/{trials} = {fmt_percent(rate)} [{fmt_percent(low)}, {fmt_percent(high)}]"


def versus(outcome: dict, s: object, this: dict, variant: str) -> str:
    """The McNemar test of a summary's trials (``this``) against fwmg under ``variant``, on the
    situations both ran; "-" for fwmg itself or when fwmg has no such rows."""
    base = outcome.get((s.task, "fwmg", variant))  # type: ignore[attr-defined]
    if not base or (s.method, s.variant) == ("fwmg", variant):  # type: ignore[attr-defined]
        return "-"
    c = paired_counts(this, base)
    return f"{c['a_only']} / {c['b_only']} of {c['situations']}, p = {c['mcnemar_p']:.2g}"


def headline(
    rows: list[dict],
    two_frames: list[dict],
    out: Path,
    protocol: str,
    name: str = "headline.md",
    tasks: list[str] = TASKS,
) -> Path:
    """Per task of ``tasks``: each (method, orientation rule) and the two-frame fwmg against
    fwmg; written to ``out / name``."""
    every = rows + relabelled(two_frames)
    summaries = summarise_trials(every, tasks, [*ORDER, TWO_FRAMES])
    outcome = outcomes_by(every, lambda r: (r["task"], r["method"], r.get("variant", "")))
    body = []
    for s in summaries:
        this = outcome[(s.task, s.method, s.variant)]

        body.append(
            [
                s.task,
                s.method,
                "its own" if s.method == "expert" else s.variant or "paced-slerp",
                interval(s.successes, s.trials, s.low, s.high),
                versus(outcome, s, this, ""),
                versus(outcome, s, this, s.variant) if s.variant else "-",
                s.stages_text() or "-",
            ]
        )
    header = [
        "task",
        "method",
        "orientation",
        "success, Wilson 95%",
        "against fwmg: only it / only fwmg, McNemar",
        "against fwmg with the same orientation rule",
        "first failure by stage",
    ]
    note = (
        f"`{TWO_FRAMES}`: fwmg fitted on the same two demos with the obstacle's frame removed "
        "(`python -m experiments.drop_frames ... --keep 3`), i.e. the paper's two task frames.\n"
        if two_frames
        else ""
    )
    text = f"{protocol}\n{note}\n{to_markdown(header, body)}"
    return write_text_atomic(out / name, text)


SIDES_COLUMNS = [
    "task",
    "method",
    "orientation",
    *PAIRED_COLUMNS[PAIRED_COLUMNS.index("situations") :],
]


def _orientation(record: dict) -> str:
    return "its own" if record["method"] == "expert" else record["orientation"]


def report_outcomes(path: Path) -> list[dict]:
    """The report's trials as rows (task, method, variant, situation, success, reason, stage)
    from its ``outcomes.csv``; an empty reason or stage is None, as in a trial row."""
    with open(path, newline="") as f:
        return [
            {**r, "situation_set": "sampled200", "seed": 0, "situation": int(r["situation"]),
             "success": r["success"] == "True", "reason": r["reason"] or None,
             "stage": r["stage"] or None}
            for r in csv.DictReader(f)
        ]  # fmt: skip


def only_revision(rows: list[dict]) -> str:
    revisions = sorted({str(r.get("code_revision")) for r in rows})
    if len(revisions) != 1:
        raise SystemExit(f"expected the rows of one code revision, found {revisions}")
    return revisions[0]


def sides_paired(
    report: list[dict],
    current: list[dict],
    out: Path,
    protocol: str,
    current_text: str = f"the rows of code revision `{CURRENT}` (`run_groups.py OUT "
    "--current-rules`), the same situations and demos (their arrays identical to the report's)",
) -> Path:
    """Per (task, method, orientation rule) run under both: today's rules (a) against the
    report's (b), exact McNemar on the same situations; ``current_text`` says what the rows of
    today's rules are."""
    key = lambda r: (r["task"], r["method"], r.get("variant", ""))  # noqa: E731
    before, now = outcomes_by(report, key), outcomes_by(current, key)
    records = [
        {
            "task": k[0],
            "method": k[1],
            "orientation": k[2] or "paced-slerp",
            **paired_counts(a, before[k]),
        }
        for k, a in sorted(
            now.items(), key=lambda kv: (kv[0][0], [*ORDER, TWO_FRAMES].index(kv[0][1]))
        )
        if k in before
    ]
    body = [[r["task"], r["method"], _orientation(r), *paired_cells(r)] for r in records]
    header = [
        "task",
        "method",
        "orientation",
        "today's rules (grasp sides, 8 turns)",
        "the report's rules",
        "only today / only the report",
        "McNemar p",
    ]
    intro = (
        f"{protocol}\nToday's rules: {current_text}: "
        "the shared rules with the source frame turned to the object's grasp sides, "
        "22.5 degrees, the 8 nearest each demo's yaw. The report's rules: code revision "
        f"`{REVISION}`, quarter turns on flower_past_obstacle, 4 turns of 22.5 degrees on "
        "cup_pour."
    )
    return write_table_pair(
        out, "sides_paired", records, SIDES_COLUMNS, intro, to_markdown(header, body)
    )


def paired_only(out: Path, now: Path) -> Path:
    """sides_paired from the committed outcomes.csv and NOW_DIR's rows (module docstring)."""
    current = [json.loads(x) for x in (now / "trials.jsonl").read_text().splitlines() if x]
    revision = only_revision(current)
    current = read(now / "trials.jsonl", revision)
    current += relabelled(read(now / "two_frames" / "trials.jsonl", revision))
    kernel = current[0].get("versions", {}).get("blas_kernel", "not recorded")
    text = (
        f"the rows of code revision `{revision}` (`run_groups.py OUT --current-rules`, OpenBLAS "
        f"kernel {kernel}), the same 200 situations, the demos recorded anew by the expert from "
        "the same seed (the report's demo files are gone; its rows came from the earlier "
        "sessions' machine, kernel not recorded)"
    )
    protocol = rows_protocol(current, {t: DEMOS[t] for t in sorted({r["task"] for r in current})})
    return sides_paired(report_outcomes(out / "outcomes.csv"), current, out, protocol, text)


if __name__ == "__main__":
    if sys.argv[1] == "--paired-only":
        print(paired_only(Path(sys.argv[2]), Path(sys.argv[3])))
        sys.exit(0)
    source, out = Path(sys.argv[1]), Path(sys.argv[2])
    rows = read(source / "trials.jsonl")
    two_frames = read(source / "two_frames" / "trials.jsonl")
    protocol = rows_protocol(rows, DEMOS)
    write_success_tables(rows, out, "evaluation", TASKS, ORDER, protocol)
    headline(rows, two_frames, out, protocol)
    write_outcomes(rows + relabelled(two_frames), out, TASKS, [*ORDER, TWO_FRAMES])
    if len(sys.argv) > 3:  # the rows under today's rules (run_groups.py --current-rules)
        now = Path(sys.argv[3])
        current = read(now / "trials.jsonl", CURRENT)
        current += relabelled(read(now / "two_frames" / "trials.jsonl", CURRENT))
        sides_paired(rows + relabelled(two_frames), current, out, protocol)
