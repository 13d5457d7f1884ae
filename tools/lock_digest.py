"""The digest of pyproject.toml's requirements that requirements.lock records on its first line.

It covers what decides the resolution: the build system's requirements, the dependencies, every
optional extra and ``requires-python``, each normalised (parsed by :mod:`packaging`), so that
reformatting the file does not make the lock stale but changing any requirement does.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"
LOCK = ROOT / "requirements.lock"
DIGEST_PREFIX = "# pyproject-requirements-sha256: "


def pyproject_requirements(path: Path = PYPROJECT) -> dict[str, list[str]]:
    """Requirement strings by group: ``build``, ``dependencies`` and each extra's name."""
    data = tomllib.loads(path.read_text())
    project = data["project"]
    groups = {
        "build": data["build-system"]["requires"],
        "dependencies": project.get("dependencies", []),
        **project.get("optional-dependencies", {}),
    }
    return {name: sorted(str(Requirement(r)) for r in reqs) for name, reqs in groups.items()}


def requirements_digest(path: Path = PYPROJECT) -> str:
    """SHA-256 of the normalised requirements and ``requires-python``."""
    data = tomllib.loads(path.read_text())
    payload = {
        "requires-python": data["project"].get("requires-python", ""),
        "groups": pyproject_requirements(path),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def locked_versions(path: Path = LOCK) -> dict[str, str]:
    """``{normalised name: version}`` of every ``name==version`` line of the lock."""
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, version = line.split("==", 1)
            pins[canonical_name(name.split("[", 1)[0])] = version.split(";", 1)[0].strip()
    return pins


def recorded_digest(path: Path = LOCK) -> str:
    """The digest on the lock's first line ("" if it has none)."""
    first = path.read_text().splitlines()[0] if path.exists() else ""
    return first[len(DIGEST_PREFIX) :].strip() if first.startswith(DIGEST_PREFIX) else ""


def canonical_name(name: str) -> str:
    """PEP 503 normalised project name."""
    import re

    return re.sub(r"[-_.]+", "-", name).lower()
