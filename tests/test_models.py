"""Portable model files: corrupted, edited and old recipe files are refused clearly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments.errors import UsageError
from experiments.models import MODEL_FORMAT, _content_digest, load_fitted


def _write(path: Path, d: dict) -> Path:
    path.write_text(json.dumps(d))
    return path


def test_truncated_file_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "model.json"
    p.write_text('{"format": "fwmg-fitted-model", "vers')
    with pytest.raises(UsageError, match="truncated or corrupted"):
        load_fitted(p)


def test_old_recipe_file_says_to_refit(tmp_path: Path) -> None:
    p = _write(tmp_path / "model.json", {"format": MODEL_FORMAT, "version": 1, "demos": []})
    with pytest.raises(UsageError, match=r"version-1 model recipe.*fwmg fit"):
        load_fitted(p)


def test_edited_file_fails_its_checksum(tmp_path: Path) -> None:
    d = {"format": MODEL_FORMAT, "version": 2, "task": "flower_in_vase", "method": "fwmg"}
    d["content_sha256"] = _content_digest(d)
    d["method"] = "tpgmm"
    with pytest.raises(UsageError, match="checksum"):
        load_fitted(_write(tmp_path / "model.json", d))
