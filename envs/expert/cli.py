"""``python -m envs.expert.cli --task T --n 100 --seed 0 [--style S]``: the expert's success rate
(``envs.expert.run.measure_success_rate``), one line per situation and a summary."""

from __future__ import annotations

import argparse
import json

from envs.expert.planner import DEFAULT_STYLE, EXPERT_STYLES
from envs.expert.run import ExpertRun, measure_success_rate


def main() -> None:
    """The expert's success rate over ``--n`` situations of a task."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--task", required=True)
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--style", choices=EXPERT_STYLES, default=DEFAULT_STYLE)
    parser.add_argument("--out", default=None, help="JSONL file for one row per situation")
    parser.add_argument("--first", type=int, default=0, help="first situation index to run")
    parser.add_argument("--stop", type=int, default=None, help="stop before this index")
    args = parser.parse_args()

    def show(i: int, run: ExpertRun) -> None:
        o = run.outcome
        print(i, o.success, o.reason, o.detail or "", flush=True)

    indices = range(args.first, args.n if args.stop is None else args.stop)
    rows = measure_success_rate(args.task, args.n, args.seed, show, indices, args.style)
    if args.out:
        with open(args.out, "w") as f:
            f.writelines(json.dumps(r) + "\n" for r in rows)
    rate = sum(r["success"] for r in rows) / len(rows)
    print(f"{args.task}: {rate:.1%} success over {len(rows)} situations (seed {args.seed})")


if __name__ == "__main__":
    main()
