"""Tables built from result files only: success rates per task x method, the paper's Table 1.

Every function here reads rows (from the JSONL files) and returns or writes text; nothing runs
a trial. The success and paired tables are :mod:`experiments.success_tables`, Table 1 is
:mod:`experiments.jdtw_tables` and the formatting helpers :mod:`experiments.table_format`; this
module re-exports them and reads result files.
"""

from __future__ import annotations

from pathlib import Path

from experiments.jdtw_tables import (
    PAPER_TABLE1,
    TABLE1_COLUMNS,
    TABLE1_LABELS,
    TABLE1_METHODS,
    Table1Row,
    jdtw_key,
    table1,
    table1_label,
    write_table1,
)
from experiments.results import ResultsStore, Row
from experiments.success_tables import (
    OUTCOME_COLUMNS,
    PAIRED_COLUMNS,
    PAPER_SUCCESS,
    STRICT_IK_ERROR,
    SUCCESS_COLUMNS,
    SuccessSummary,
    paired_tests,
    strict_success,
    success_markdown,
    success_records,
    success_text,
    summarise_trials,
    write_outcomes,
    write_paired_table,
    write_success_tables,
)
from experiments.table_format import to_csv, to_markdown

__all__ = [
    "OUTCOME_COLUMNS",
    "PAIRED_COLUMNS",
    "PAPER_SUCCESS",
    "PAPER_TABLE1",
    "STRICT_IK_ERROR",
    "SUCCESS_COLUMNS",
    "TABLE1_COLUMNS",
    "TABLE1_LABELS",
    "TABLE1_METHODS",
    "SuccessSummary",
    "Table1Row",
    "jdtw_key",
    "paired_tests",
    "read_rows",
    "strict_success",
    "success_markdown",
    "success_records",
    "success_text",
    "summarise_trials",
    "table1",
    "table1_label",
    "to_csv",
    "to_markdown",
    "write_outcomes",
    "write_paired_table",
    "write_success_tables",
    "write_table1",
]


def read_rows(path: str | Path) -> list[Row]:
    """Every row of a JSONL results file (empty if it does not exist)."""
    return ResultsStore(path, key=None).read()
