"""The tables of the tasks beyond the paper: ``python -m experiments.beyond_report DIR ...``.

For each task folder (``fwmg evaluate``'s ``trials.jsonl``, with ``two_frames/trials.jsonl`` of
the demos without the obstacle's frame where there is one, and ``experiments.expert_ceiling``'s
``expert.jsonl``): successes per method and plan variant with Wilson 95 % intervals, the exact
McNemar test of each against ``fwmg`` (default variant) on the same situations, and the failures
by stage, from each row's events (today's plan rules, no stage field in the rows):

* **reach and grasp**: the trial ended before the lift-off (no grasp, or it slipped);
* **transport**: after the lift-off, before the final check (collisions, loss, spill, IK, ...);
* **final check**: ``not_placed`` / ``not_poured`` (and ``timeout``).

Prints Markdown; writes nothing.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

from experiments.stats import mcnemar_exact, wilson_interval

FINAL_REASONS = ("not_placed", "not_poured", "timeout")


def _rows(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _label(row: dict[str, Any]) -> str:
    return row["method"] + (f" ({row['variant']})" if row.get("variant") else "")


def stage(row: dict[str, Any]) -> str:
    """The stage at which a failed trial failed (module docstring)."""
    if row.get("reason") in FINAL_REASONS:
        return "final check"
    events = row.get("events") or {}
    return "transport" if events.get("lift_off_time") is not None else "reach and grasp"


def outcomes(folder: Path) -> dict[str, dict[int, dict[str, Any]]]:
    """label -> situation index -> row, the expert's rows labelled ``expert``."""
    by: dict[str, dict[int, dict[str, Any]]] = {}
    for row in _rows(folder / "trials.jsonl"):
        by.setdefault(_label(row), {})[int(row["situation"])] = row
    for row in _rows(folder / "two_frames" / "trials.jsonl"):  # the demos without frame 3
        by.setdefault(_label(row) + ", two frames", {})[int(row["situation"])] = row
    for row in _rows(folder / "expert.jsonl"):
        by.setdefault("expert (ceiling)", {})[int(row["index"])] = row
    return by


def task_table(folder: Path) -> str:
    """The Markdown table of one task folder."""
    by = outcomes(folder)
    base = by.get("fwmg", {})
    lines = [
        "| method | success | 95 % CI | vs fwmg: only it / only fwmg, p | failures by stage |",
        "|---|---|---|---|---|",
    ]
    for label, rows in by.items():
        n = len(rows)
        k = sum(bool(r["success"]) for r in rows.values())
        ci = wilson_interval(k, n)
        common = sorted(set(rows) & set(base))
        if label == "fwmg" or not common:
            paired = "-"
        else:
            test = mcnemar_exact(
                [bool(rows[i]["success"]) for i in common],
                [bool(base[i]["success"]) for i in common],
            )
            paired = f"{test.a_only} / {test.b_only}, p = {test.p_value:.3g}"
        stages: Counter[str] = Counter()
        for r in rows.values():
            if not r["success"]:
                stages[f"{stage(r)}: {r['reason']}"] += 1
        failures = "; ".join(f"{s} {c}" for s, c in sorted(stages.items())) or "-"
        lines.append(
            f"| {label} | {k}/{n} | [{ci.low:.0%}, {ci.high:.0%}] | {paired} | {failures} |"
        )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    for folder in argv:
        print(f"### {Path(folder).name}\n\n{task_table(Path(folder))}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
