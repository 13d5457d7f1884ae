"""The other learners' learned orientation on cup_pour, rerun at the report's code revision on
this machine: `python results/beyond_tasks/cup_rerun.py NEW_DIR results/beyond_tasks`.

NEW_DIR: the rows of `run_groups.py NEW_DIR` run from a frozen tree of commit 0871540 (code
revision REVISION, the report's) with its own venv, on this machine (AVX2, OpenBLAS Haswell;
the report's rows came from another machine), the demos recorded anew from the same seed:
fwmg, fwmg-direct, TP-GMM, augmented TP-GMM and DMP with `--orientation learned` on the
situations of README.md ("The cup's learned rows, rerun").

Writes, each file opening with its protocol: cup_rerun.md/.csv (per method: the new rows'
successes with Wilson 95 % intervals; the same method's report rows on the situations both
ran, the trials whose outcome (success, reason or stage) differs, exact McNemar; fwmg learned
against the method, both rerun here, on the situations both ran, exact McNemar) and
cup_rerun_outcomes.csv (one line per new trial)."""

import sys
from pathlib import Path

from combine_tables import ORDER, REVISION, read, report_outcomes

from experiments.paired_outcomes import outcomes_by, paired_counts
from experiments.stats import wilson_interval
from experiments.table_format import fmt_percent, to_csv, to_markdown
from experiments.table_protocol import rows_protocol
from experiments.tables import write_outcomes
from fwmg.atomic_file import write_text_atomic

TASK = "cup_pour"
LEARNED = "learned"
OUTCOME = ("success", "reason", "stage")
"""The fields that say what happened in a trial."""
COLUMNS = [
    "method",
    "situations",
    "successes",
    "rate",
    "wilson_low",
    "wilson_high",
    "report_situations",
    "outcome_differs",
    "now_only",
    "report_only",
    "rerun_mcnemar_p",
    "fwmg_only",
    "method_only",
    "fwmg_mcnemar_p",
    "fwmg_situations",
]
DEMOS = {TASK: [f"{TASK}_train_000.npz", f"{TASK}_train_001.npz"]}


def key(row: dict) -> tuple:
    return (row["method"], int(row["situation"]))


def outcome(row: dict) -> tuple[str, ...]:
    """What happened in a trial, as outcomes.csv writes it (None is empty)."""
    return tuple("" if row.get(f) is None else str(row.get(f)) for f in OUTCOME)


def records(new: list[dict], report: list[dict]) -> list[dict]:
    """One record per method (module docstring)."""
    method = lambda r: r["method"]  # noqa: E731
    now, before = outcomes_by(new, method), outcomes_by(report, method)
    report_by_key = {key(r): r for r in report}
    out = []
    for m in sorted(now, key=ORDER.index):
        n, wins = len(now[m]), sum(now[m].values())
        ci = wilson_interval(wins, n)
        rerun = paired_counts(now[m], before.get(m, {}))
        differ = sum(
            outcome(r) != outcome(report_by_key[key(r)])
            for r in new
            if r["method"] == m and key(r) in report_by_key
        )
        ours = paired_counts(now.get("fwmg", {}), now[m])
        out.append(
            {
                "method": m,
                "situations": n,
                "successes": wins,
                "rate": wins / n,
                "wilson_low": ci.low,
                "wilson_high": ci.high,
                "report_situations": rerun["situations"],
                "outcome_differs": differ,
                "now_only": rerun["a_only"],
                "report_only": rerun["b_only"],
                "rerun_mcnemar_p": rerun["mcnemar_p"],
                "fwmg_only": ours["a_only"],
                "method_only": ours["b_only"],
                "fwmg_mcnemar_p": ours["mcnemar_p"],
                "fwmg_situations": ours["situations"],
            }
        )
    return out


def markdown(rows: list[dict]) -> str:
    header = [
        "method (learned)",
        "this machine, Wilson 95 %",
        "the report's rows on the same situations: outcome differs / now only / report only, McNemar",
        "fwmg learned (rerun here) only / method only, McNemar",
    ]
    body = [
        [
            r["method"],
            f"{r['successes']}/{r['situations']} = {fmt_percent(r['rate'])}"
            f" [{fmt_percent(r['wilson_low'])}, {fmt_percent(r['wilson_high'])}]",
            f"{r['outcome_differs']} of {r['report_situations']} / {r['now_only']} /"
            f" {r['report_only']}, p = {r['rerun_mcnemar_p']:.2g}",
            "-"
            if r["method"] == "fwmg" or not r["fwmg_situations"]
            else f"{r['fwmg_only']} / {r['method_only']} of {r['fwmg_situations']},"
            f" p = {r['fwmg_mcnemar_p']:.2g}",
        ]
        for r in rows
    ]
    return to_markdown(header, body)


def main() -> None:
    new_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    new = [
        r
        for r in read(new_dir / "trials.jsonl")
        if r["task"] == TASK and r.get("variant") == LEARNED
    ]
    if not new:
        raise SystemExit(f"{new_dir}: no learned {TASK} rows of code revision {REVISION}")
    report = [
        r
        for r in report_outcomes(out / "outcomes.csv")
        if r["task"] == TASK and r["variant"] == LEARNED
    ]
    rows = records(new, report)
    intro = (
        f"{rows_protocol(new, DEMOS)}\nCode revision `{REVISION}` (the report's), rerun on this "
        "machine (AVX2, OpenBLAS Haswell) with the demos recorded anew from the same seed; the "
        "report's rows (outcomes.csv) came from another machine. `outcome differs`: success, "
        "reason or stage not the same as the report's trial."
    )
    write_text_atomic(out / "cup_rerun.csv", to_csv(rows, COLUMNS))
    print(write_text_atomic(out / "cup_rerun.md", f"{intro}\n\n{markdown(rows)}"))
    print(write_outcomes(new, out, [TASK], ORDER, stem="cup_rerun_outcomes"))


if __name__ == "__main__":
    main()
