"""``fwmg realdata`` on a synthetic folder in the authors' layout: the table, valid JSON with
the figures the table prints, determinism, and missing or malformed folders (exit code 2)."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from framogen_folder import write_folder

from experiments.cli.entry_point import EXIT_USAGE, main
from experiments.realdata import ANCHORS, AUTHORS_F2

REFERENCES = ["nearest", "first", "0", "1", "mean"]


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("FraMoGen")
    write_folder(root)
    return root


@pytest.fixture(scope="module")
def result(clone: Path) -> dict[str, Any]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["realdata", "--framogen", str(clone), "--json"]) == 0
    return json.loads(out.getvalue())


def test_json_has_every_figure(result: dict[str, Any]) -> None:
    rows = {(r["method"], r["reference"]): r for r in result["rows"]}
    for reference in REFERENCES:
        assert ("fwmg", reference) in rows
    for method in ("tpgmm", "tpgmm-augmented"):
        assert rows[(method, "-")]["validation"] > 0
    for ablation in ("fixed-f2-0", "fixed-f2-1"):
        assert {"first", "nearest"} <= {ref for m, ref in rows if m == ablation}
    # the synthetic demos are exactly consistent with the method: fwmg reproduces them
    assert rows[("fwmg", "nearest")]["training"] < 1e-3
    assert rows[("fwmg", "nearest")]["training_reference_rule"] < 1e-12  # itself
    assert rows[("fwmg", "first")]["validation"] < 1e-3
    assert rows[("fixed-f2-0", "first")]["validation"] > 10 * rows[("fwmg", "first")]["validation"]
    # the mean over references is the mean of the index rows
    mean = rows[("fwmg", "mean")]["validation"]
    assert mean == pytest.approx(
        (rows[("fwmg", "0")]["validation"] + rows[("fwmg", "1")]["validation"]) / 2
    )
    # 'first' is index 0
    assert (
        rows[("fwmg", "first")]["validation_per_demo"] == rows[("fwmg", "0")]["validation_per_demo"]
    )
    assert len(rows[("fwmg", "first")]["validation_per_demo"]) == 4
    assert rows[("fwmg", "first")]["authors_training"] == ANCHORS["fwmg first training"]
    assert (
        rows[("fixed-f2-1", "first")]["authors_validation"]
        == ANCHORS["fixed-f2-1 first validation"]
    )
    f2 = result["f2"]
    np.testing.assert_allclose(f2["d"], np.linspace(0, 1, 11), atol=1e-12)
    assert len(f2["fitted"]) == 11 and set(f2["authors"]) == {str(k) for k in AUTHORS_F2}
    assert result["fit"]["time_s"] > 0 and result["fit"]["success"]
    assert result["protocol"]["training"] == ["static_5", "static_8"]


def test_table_prints_the_rows_and_anchors(
    clone: Path,
    result: dict[str, Any],
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["realdata", "--framogen", str(clone)]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    for method, reference in [("fwmg", r) for r in REFERENCES] + [("tpgmm-augmented", "-")]:
        assert any(line.split()[:2] == [method, reference] for line in lines)
    first = next(line for line in lines if line.split()[:2] == ["fwmg", "first"])
    row = next(r for r in result["rows"] if (r["method"], r["reference"]) == ("fwmg", "first"))
    assert first.split()[2:] == [
        f"{row['training']:.4f}",
        f"{row['training_reference_rule']:.4f}",
        f"{row['validation']:.4f}",
        "0.0107",
        "0.0196",
    ]
    assert "f2 fitted" in text and "0.97" in text


def test_is_deterministic(
    clone: Path, result: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["realdata", "--framogen", str(clone), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["rows"] == result["rows"] and again["f2"] == result["f2"]


def _run_bad(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == EXIT_USAGE
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and captured.out == ""
    return captured.err


def test_missing_or_malformed_folder_exits_2(
    tmp_path: Path, clone: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _run_bad(["realdata", "--framogen", str(tmp_path / "nowhere")], capsys)
    assert "nowhere is not a directory" in err and "3D_flower/learning_demos/static_K.npy" in err
    empty = tmp_path / "empty"
    empty.mkdir()
    err = _run_bad(["realdata", "--framogen", str(empty)], capsys)
    assert "missing" in err and "left_to_right.npy" in err and "expected layout" in err
    write_folder(tmp_path / "partial")
    (tmp_path / "partial" / "3D_flower" / "learning_demos" / "static_13.npy").unlink()
    err = _run_bad(["realdata", "--framogen", str(tmp_path / "partial")], capsys)
    assert "static_13.npy" in err and "expected layout" in err
    np.save(tmp_path / "partial" / "3D_flower" / "learning_demos" / "static_13.npy", np.ones(5))
    err = _run_bad(["realdata", "--framogen", str(tmp_path / "partial")], capsys)
    assert "static_13.npy: expected an array of shape (10, T)" in err


def test_framogen_is_required(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["realdata"])
    assert exc.value.code == 2
    assert "--framogen" in capsys.readouterr().err
