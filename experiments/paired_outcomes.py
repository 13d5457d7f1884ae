"""Trial outcomes paired by situation, and the McNemar counts of two such sets: the part the
paired tables (``experiments.success_tables`` for methods, ``experiments.rules_tables`` for
plan rule sets) share. Nothing here runs a trial.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from experiments.results import Row, sort_rows
from experiments.stats import mcnemar_exact
from experiments.table_format import to_csv
from fwmg.atomic_file import write_text_atomic

Key = TypeVar("Key", bound=Hashable)
Outcomes = dict[tuple[str, int], bool]
"""Success per situation, keyed by (situation set, index)."""


def outcomes_by(rows: Iterable[Row], key: Callable[[Row], Key]) -> dict[Key, Outcomes]:
    """Each group's (by ``key`` of a row) success per situation, rows taken in key order."""
    out: dict[Key, Outcomes] = {}
    for r in sort_rows(rows):
        out.setdefault(key(r), {})[(r["situation_set"], int(r["situation"]))] = bool(r["success"])
    return out


def paired_counts(a: Outcomes, b: Outcomes) -> dict[str, Any]:
    """The exact McNemar test of ``a`` against ``b`` on their common situations: ``situations``,
    ``a_successes``, ``b_successes``, ``a_only``, ``b_only``, ``mcnemar_p``."""
    common = sorted(set(a) & set(b))
    test = mcnemar_exact([a[k] for k in common], [b[k] for k in common])
    return {
        "situations": len(common),
        "a_successes": test.a_only + test.both,
        "b_successes": test.b_only + test.both,
        "a_only": test.a_only,
        "b_only": test.b_only,
        "mcnemar_p": test.p_value,
    }


def paired_cells(counts: dict[str, Any]) -> list[str]:
    """The Markdown cells of :func:`paired_counts`: a's successes, b's (each over the common
    situations), the discordant pairs ``a only / b only`` and the McNemar p."""
    n = counts["situations"]
    return [
        f"{counts['a_successes']}/{n}",
        f"{counts['b_successes']}/{n}",
        f"{counts['a_only']} / {counts['b_only']}",
        f"{counts['mcnemar_p']:.2g}",
    ]


def write_table_pair(
    out_dir: str | Path,
    stem: str,
    records: Sequence[dict[str, Any]],
    columns: Sequence[str],
    intro: str,
    table: str,
) -> Path:
    """Write ``<stem>.csv`` (``records``' ``columns``) and ``<stem>.md`` (``intro``, a blank
    line, then ``table``: the Markdown of the records, or why there are none); return the .md
    path."""
    out = Path(out_dir)
    write_text_atomic(out / f"{stem}.csv", to_csv(records, columns))
    return write_text_atomic(out / f"{stem}.md", f"{intro}\n\n{table}")
