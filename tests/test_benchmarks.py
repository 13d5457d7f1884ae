"""``make bench`` runs every ``benchmarks/bench_*.py`` without arguments: each must need none."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("bench_*.py"))


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.name)
def test_a_benchmark_runs_without_arguments(path: Path) -> None:
    """No positional argument and no ``required=True`` option in its command line."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "add_argument":
            names = [a.value for a in node.args if isinstance(a, ast.Constant)]
            assert all(str(n).startswith("-") for n in names), (path.name, names)
            required = [k for k in node.keywords if k.arg == "required"]
            assert not any(isinstance(k.value, ast.Constant) and k.value.value for k in required), (
                path.name,
                names,
            )


def test_every_benchmark_is_found() -> None:
    assert len(BENCHMARKS) >= 10
