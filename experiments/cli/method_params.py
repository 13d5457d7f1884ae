"""Method parameters given on the command line: ``--method-param key=value``, typed.

A value is read as JSON when it is JSON (``3`` int, ``0.5`` float, ``true`` bool, ``null``,
``[1, 2]``, ``{"a": 1}``, ``"text"``), as a bool for Python's ``True``/``False``, and as
the text itself otherwise (``mode=fast``). The parameters travel in a
:class:`~experiments.trial_spec.FitSpec`, which is hashable and part of a trial's identity, so
lists become tuples and objects :class:`FrozenParams`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from experiments.errors import UsageError

Params = tuple[tuple[str, Any], ...]
"""Sorted ``(name, value)`` pairs, as :attr:`experiments.trial_spec.FitSpec.params` holds them."""

_PYTHON_WORDS = {"True": True, "False": False, "None": None}


class FrozenParams(dict):
    """A JSON object given as a parameter value: a dict that can be hashed (never mutate it)."""

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items())))


def freeze(value: Any) -> Any:
    """``value`` with lists as tuples and dicts as :class:`FrozenParams`, recursively."""
    if isinstance(value, dict):
        return FrozenParams({str(k): freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    return value


def parse_value(text: str) -> Any:
    """The typed value of ``text`` (module docstring)."""
    if text in _PYTHON_WORDS:
        return _PYTHON_WORDS[text]
    try:
        return freeze(json.loads(text))
    except ValueError:
        return text


def parse_method_params(items: Sequence[str] | None) -> Params:
    """``["n_basis=12", "spread=4.5"]`` as sorted typed pairs.

    Raises:
        UsageError: an item without ``=``, a name that is not a Python identifier, or a name
            given twice.
    """
    params: dict[str, Any] = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise UsageError(
                f"--method-param {item!r}: write NAME=VALUE with NAME a constructor argument "
                "(e.g. --method-param n_basis=12, spread=4.5, flag=true, lst=[1,2])."
            )
        if name in params:
            raise UsageError(f"--method-param {name} is given twice; give each name once.")
        params[name] = parse_value(text)
    return tuple(sorted(params.items()))
