"""Text helpers shared by the result tables: value ordering, number formatting, CSV and Markdown."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from typing import Any


def ordered(values: Iterable[str], preferred: Sequence[str]) -> list[str]:
    """The distinct ``values``: those in ``preferred`` first, in its order, then the rest sorted."""
    vals = set(values)
    head = [v for v in preferred if v in vals]
    return head + sorted(vals - set(head))


def fmt_number(x: float | None, digits: int = 4) -> str:
    """``x`` with ``digits`` decimals, ``-`` for None or NaN."""
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def fmt_percent(x: float | None) -> str:
    """The fraction ``x`` as a whole percentage, ``-`` for None."""
    return "-" if x is None else f"{100 * x:.0f}%"


def round_or_none(x: float | None, digits: int = 6) -> float | None:
    """``x`` rounded to ``digits`` decimals, None stays None."""
    return None if x is None else round(x, digits)


def to_csv(records: Sequence[dict[str, Any]], columns: Sequence[str]) -> str:
    """``records`` as CSV text with a header of ``columns`` (None becomes an empty cell)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    for r in records:
        w.writerow({c: "" if r.get(c) is None else r.get(c) for c in columns})
    return buf.getvalue()


def to_markdown(header: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    """A Markdown table of ``header`` and the rows of ``body``."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in body]
    return "\n".join(lines) + "\n"
