"""Synthetic demos: seeded, clearly different, and exactly consistent with the method."""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pytest

from fwmg import FwmgError, PairwiseObjective, make_synthetic_demos, synthetic_f2
from fwmg.synthetic import sample_situation


def test_same_seed_same_demos_different_seed_different_demos() -> None:
    a = make_synthetic_demos(3, np.random.default_rng(1))
    b = make_synthetic_demos(3, np.random.default_rng(1))
    c = make_synthetic_demos(3, np.random.default_rng(2))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.positions, y.positions)
    assert not np.allclose(a[0].positions, c[0].positions)
    assert len(sample_situation(np.random.default_rng(0))) == 2


def test_situations_differ_clearly_and_the_true_f2_reproduces_exactly() -> None:
    demos = make_synthetic_demos(4, np.random.default_rng(0))
    for a, b in itertools.combinations(demos, 2):
        rel = [d.frames[1].relative_to(d.frames[0]).b for d in (a, b)]
        assert np.linalg.norm(rel[0] - rel[1]) > 0.06
    assert PairwiseObjective(demos).value_for(synthetic_f2) < 1e-12
    assert demos[0].orientations is not None and demos[0].metadata["synthetic"] is True


def test_bad_arguments_raise() -> None:
    with pytest.raises(FwmgError, match="n >= 1"):
        make_synthetic_demos(0, np.random.default_rng(0))
    with pytest.raises(FwmgError, match="offset"):
        make_synthetic_demos(2, np.random.default_rng(0), offset=2.0)


def test_cli_synthetic_prints_the_table() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "experiments.cli", "synthetic", "--seed", "1"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "training" in out and "validation" in out and "f2 fitted" in out
    rows = [line.split() for line in out.splitlines() if line.strip().startswith(("0.", "1."))]
    assert len(rows) == 6
    assert all(abs(float(r[3])) < 0.05 for r in rows)
    bad = subprocess.run(
        [sys.executable, "-m", "experiments.cli", "synthetic", "--n-validation", "0"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "--n-validation" in bad.stderr
