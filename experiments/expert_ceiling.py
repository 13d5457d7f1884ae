"""The scripted expert's ceiling on an evaluation's situations:
``python -m experiments.expert_ceiling --task T --situations random20|validation|N --out F``.

One expert run per situation (``envs.expert.run.run_expert``: it chooses a grasp side by its
kinematic check, no retry after a failed trial), seeded by ``spawn_key(seed, task, "expert",
i)``; one JSON row per situation appended to ``F`` (a rerun skips the situations already
there), and the count printed with its Wilson 95 % interval.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from experiments.runner import spawn_key
from experiments.situations import situations_of
from experiments.stats import wilson_interval


def expert_rows(task: str, which: str | int, seed: int, out: Path) -> list[dict[str, Any]]:
    """Run the expert on every situation of ``which`` not yet in ``out``; all rows of ``out``."""
    from envs.expert.run import run_expert

    done = {row["index"] for row in read_rows(out)}
    for i, situation in enumerate(situations_of(task, which, seed)):
        if i in done:
            continue
        t0 = time.perf_counter()
        run = run_expert(task, situation, np.random.default_rng(spawn_key(seed, task, "expert", i)))
        row = {
            "task": task,
            "situations": which,
            "index": i,
            "success": run.outcome.success,
            "reason": run.outcome.reason,
            "detail": run.outcome.detail,
            "wall_time_s": time.perf_counter() - t0,
        }
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")
    return read_rows(out)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of an expert-ceiling file (none if it does not exist)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.expert_ceiling", description=__doc__)
    p.add_argument("--task", required=True)
    p.add_argument("--situations", default="random20", help="random20, validation or a count N")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    which: str | int = int(args.situations) if args.situations.isdigit() else args.situations
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = expert_rows(args.task, which, args.seed, args.out)
    k, n = sum(r["success"] for r in rows), len(rows)
    ci = wilson_interval(k, n)
    print(f"{args.task} expert {k}/{n}  95% CI [{ci.low:.1%}, {ci.high:.1%}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
