"""Tables of results/beyond_tasks from the rows of its runs (run.sh, README.md):
`python results/beyond_tasks/combine_tables.py ROWS_DIR results/beyond_tasks`.

Reads ROWS_DIR/trials.jsonl (every method, both orientation rules, the expert) and
ROWS_DIR/two_frames/trials.jsonl (fwmg on the obstacle task's demos without the obstacle's
frame), keeps the rows of code revision REVISION on the 200 situations sampled from seed 0, and
writes, each file opening with its protocol: evaluation.md/.csv (the success tables of
`fwmg evaluate`, the first failure by stage included), headline.md (per task: every method and
orientation rule, and the two-frame fwmg, with Wilson 95 % intervals, the exact McNemar test
against fwmg with its defaults and against fwmg under the same orientation rule, each on the
situations both ran, and the first failure by stage) and
outcomes.csv (one line per trial: enough to recompute every table here)."""

import json
import sys
from pathlib import Path

from experiments.paired_outcomes import outcomes_by, paired_counts
from experiments.success_tables import summarise_trials
from experiments.table_format import fmt_percent, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import write_outcomes, write_success_tables
from fwmg.atomic_file import write_text_atomic

REVISION = "48ccecf3a803"
TASKS = ["cup_pour", "flower_past_obstacle"]
ORDER = ["expert", "fwmg", "fwmg-direct", "tpgmm-augmented", "tpgmm", "dmp"]
TWO_FRAMES = "fwmg, two frames"
"""The method label of fwmg fitted on the obstacle task's demos without the obstacle's frame."""
DEMOS = {t: [f"{t}_train_000.npz", f"{t}_train_001.npz"] for t in TASKS}


def read(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path) as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return [
        r
        for r in rows
        if r.get("situation_set") == "sampled200"
        and r.get("seed") == 0
        and r.get("code_revision") == REVISION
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


def headline(rows: list[dict], two_frames: list[dict], out: Path, protocol: str) -> Path:
    """Per task: each (method, orientation rule) and the two-frame fwmg against fwmg."""
    every = rows + relabelled(two_frames)
    summaries = summarise_trials(every, TASKS, [*ORDER, TWO_FRAMES])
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
        "(`python -m experiments.drop_frames ... --keep 3`), i.e. the paper's two task frames."
    )
    text = f"{protocol}\n{note}\n\n{to_markdown(header, body)}"
    return write_text_atomic(out / "headline.md", text)


if __name__ == "__main__":
    source, out = Path(sys.argv[1]), Path(sys.argv[2])
    rows = read(source / "trials.jsonl")
    two_frames = read(source / "two_frames" / "trials.jsonl")
    protocol = rows_protocol(rows, DEMOS)
    write_success_tables(rows, out, "evaluation", TASKS, ORDER, protocol)
    headline(rows, two_frames, out, protocol)
    write_outcomes(rows + relabelled(two_frames), out, TASKS, [*ORDER, TWO_FRAMES])
