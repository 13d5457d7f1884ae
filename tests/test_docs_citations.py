"""The repository cites its own documents: ``docs/design.md`` for the design, never a file
outside it, and every ``docs/<page>.md`` it names exists."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OUTSIDE = re.compile(r"DESIGN\.md|DESIGN \d|DESIGN section|\.\./shared|/work/shared")
"""Citations of the design document that lived outside the repository."""
DOC_PAGE = re.compile(r"docs/[A-Za-z0-9_]+\.md")


def _text_files() -> list[Path]:
    try:
        listed = subprocess.run(
            ["git", "ls-files"], cwd=ROOT, check=True, capture_output=True, text=True
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    suffixes = {".py", ".md", ".toml", ".cfg", ".txt"}
    return [
        ROOT / n
        for n in listed
        if not n.startswith("results/") and Path(n).suffix in suffixes and (ROOT / n).is_file()
    ]


def test_no_file_cites_a_document_outside_the_repository() -> None:
    this = Path(__file__).resolve()
    found = [
        f"{p.relative_to(ROOT)}:{i}: {line.strip()}"
        for p in _text_files()
        if p.resolve() != this
        for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
        if OUTSIDE.search(line)
    ]
    assert not found, "cite docs/design.md instead:\n" + "\n".join(found)


def test_every_cited_docs_page_exists() -> None:
    missing = sorted(
        {
            f"{p.relative_to(ROOT)}: {page}"
            for p in _text_files()
            for page in DOC_PAGE.findall(p.read_text(errors="replace"))
            if not (ROOT / page).is_file()
        }
    )
    assert not missing, missing
