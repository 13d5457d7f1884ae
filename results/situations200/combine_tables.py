"""Tables of results/situations200 from the rows of its two runs (see README.md):
`python combine_tables.py TRIALS_JSONL OUT_DIR`. The paper's three methods come from the first
run (code revision 680b9d24a9f2, both reference rules), the ablations and DMP from the second
(revision ff4dc21ff670, feasible only); rows of other revisions in the file are left out."""

import json
import sys

from experiments.tables import write_paired_table, write_success_tables

FIRST, SECOND = "680b9d24a9f2", "ff4dc21ff670"
PAPER_METHODS = {"fwmg", "tpgmm-augmented", "tpgmm"}
ORDER = ["fwmg", "tpgmm-augmented", "tpgmm", "fixed-f2-0", "fixed-f2-1", "linear-f2", "switch-f2", "dmp"]
TASKS = ["flower_in_vase", "roller_on_holder"]


def wanted(row: dict) -> bool:
    if row.get("situation_set") != "sampled200":
        return False
    if row["method"] in PAPER_METHODS:
        return row.get("code_revision") == FIRST and row.get("variant", "") in ("", "nearest")
    return row.get("code_revision") == SECOND and row.get("variant", "") == ""


if __name__ == "__main__":
    with open(sys.argv[1]) as f:
        rows = [r for r in map(json.loads, f) if wanted(r)]
    write_success_tables(rows, sys.argv[2], "evaluation", TASKS, ORDER)
    write_paired_table(rows, sys.argv[2], "paired", TASKS, ORDER)
