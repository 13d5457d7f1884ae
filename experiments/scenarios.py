"""The moving-target table: each method and re-generation rule in the moving scenario against
the same method in the static scenario (open loop), on the same situations.

The moving situations are the static ones with a target motion each (``situations_of(...,
scenario="moving")``), so situation ``i`` pairs up across the two runs: the table gives both
success counts, the difference in points and an exact McNemar test on the pairs.

Run: ``python -m experiments.scenarios STATIC_TRIALS MOVING_TRIALS OUT_DIR`` (two
``trials.jsonl``); writes ``OUT_DIR/scenarios.md`` and ``scenarios.csv``.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from experiments.plan_options import PlanOptions
from experiments.results import Row
from experiments.stats import mcnemar_exact, wilson_interval
from experiments.tables import read_rows, to_csv, to_markdown
from fwmg.atomic_file import write_text_atomic

COLUMNS = (
    "task",
    "method",
    "replan",
    "situations",
    "moving_successes",
    "static_successes",
    "difference_points",
    "moving_only",
    "static_only",
    "mcnemar_p",
)


def _outcomes(rows: Iterable[Row]) -> dict[tuple[str, str, str], dict[int, bool]]:
    out: dict[tuple[str, str, str], dict[int, bool]] = {}
    for r in rows:
        replan = PlanOptions.from_variant(r.get("variant") or "").replan
        out.setdefault((r["task"], r["method"], replan), {})[int(r["situation"])] = bool(
            r["success"]
        )
    return out


def scenario_comparison(
    static_rows: Iterable[Row],
    moving_rows: Iterable[Row],
    method_order: Sequence[str] = ("fwmg", "tpgmm-augmented", "tpgmm"),
) -> list[dict[str, Any]]:
    """Per task, method and re-generation rule of the moving run: its successes against the
    same method's static (open-loop) successes on the same situations, with McNemar's p."""
    static = _outcomes(static_rows)
    moving = _outcomes(moving_rows)
    rank = {m: i for i, m in enumerate(method_order)}
    records = []
    for task, method, replan in sorted(
        moving, key=lambda k: (k[0], rank.get(k[1], len(rank)), k[1], k[2] != "online")
    ):
        ref = static.get((task, method, "none"))
        if not ref:
            continue
        mine = moving[(task, method, replan)]
        common = sorted(set(ref) & set(mine))
        test = mcnemar_exact([mine[i] for i in common], [ref[i] for i in common])
        n = len(common)
        a, b = test.a_only + test.both, test.b_only + test.both
        records.append(
            {
                "task": task,
                "method": method,
                "replan": replan,
                "situations": n,
                "moving_successes": a,
                "static_successes": b,
                "difference_points": 100.0 * (a - b) / n if n else 0.0,
                "moving_only": test.a_only,
                "static_only": test.b_only,
                "mcnemar_p": test.p_value,
            }
        )
    return records


def write_scenario_table(
    static_rows: Iterable[Row], moving_rows: Iterable[Row], out_dir: str | Path
) -> Path:
    """Write ``scenarios.csv`` and ``scenarios.md`` of :func:`scenario_comparison`."""
    records = scenario_comparison(static_rows, moving_rows)
    out = Path(out_dir)
    write_text_atomic(out / "scenarios.csv", to_csv(records, COLUMNS))
    body = []
    for r in records:
        n = r["situations"]
        ci = wilson_interval(r["moving_successes"], n)
        body.append(
            [
                r["task"],
                r["method"],
                r["replan"],
                f"{r['moving_successes']}/{n} ({100 * r['moving_successes'] / n:.0f}%, "
                f"[{100 * ci.low:.0f}%, {100 * ci.high:.0f}%])",
                f"{r['static_successes']}/{n}",
                f"{r['difference_points']:+.1f}",
                f"{r['moving_only']} / {r['static_only']}",
                f"{r['mcnemar_p']:.2g}",
            ]
        )
    header = [
        "task",
        "method",
        "re-generation",
        "moving target: success (Wilson 95%)",
        "same method, static target",
        "difference (points)",
        "only moving / only static",
        "McNemar p",
    ]
    return write_text_atomic(out / "scenarios.md", to_markdown(header, body))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: python -m experiments.scenarios STATIC_TRIALS MOVING_TRIALS OUT_DIR")
    print(write_scenario_table(read_rows(sys.argv[1]), read_rows(sys.argv[2]), sys.argv[3]))
