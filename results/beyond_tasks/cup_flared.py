"""Every cup_pour row with the flared cup (commit fa6a34d on):
`python results/beyond_tasks/cup_flared.py ROWS_DIR results/beyond_tasks`.

ROWS_DIR: the rows of `run_groups.py ROWS_DIR --cup` run from a frozen tree of one commit with
its own venv (README.md, "The flared cup"). Keeps the cup_pour rows of the one code revision
ROWS_DIR holds on the 200 situations sampled from seed 0 and writes, each file opening with
its protocol: cup_flared.md (every method and orientation rule against fwmg, paced-slerp and
under the same rule: Wilson 95 % intervals, exact McNemar, the first failure by stage),
cup_flared_evaluation.md/.csv (the success tables of `fwmg evaluate`, with the failure
reasons) and cup_flared_outcomes.csv (one line per trial)."""

import json
import sys
from pathlib import Path

from combine_tables import DEMOS, ORDER, headline, only_revision, read

from experiments.table_protocol import rows_protocol
from experiments.tables import write_outcomes, write_success_tables

TASK = "cup_pour"


def main() -> None:
    rows_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    path = rows_dir / "trials.jsonl"
    every = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    revision = only_revision(every)
    rows = [r for r in read(path, revision) if r["task"] == TASK]
    if not rows:
        raise SystemExit(f"{path}: no {TASK} rows on the 200 situations of seed 0")
    kernel = rows[0].get("versions", {}).get("blas_kernel", "not recorded")
    protocol = (
        f"{rows_protocol(rows, {TASK: DEMOS[TASK]})}\nThe flared cup, code revision `{revision}` (OpenBLAS "
        f"kernel {kernel}); `run_groups.py OUT --cup`."
    )
    write_success_tables(rows, out, "cup_flared_evaluation", [TASK], ORDER, protocol)
    print(headline(rows, [], out, protocol, "cup_flared.md", [TASK]))
    print(write_outcomes(rows, out, [TASK], ORDER, stem="cup_flared_outcomes"))


if __name__ == "__main__":
    main()
