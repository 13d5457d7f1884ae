"""Fail when the running environment or pyproject.toml disagrees with requirements.lock.

``python -m tools.check_lock`` (a step of ``make test``): every locked package is installed at its
locked version, and the lock's recorded digest of pyproject.toml's requirements is current.
"""

from __future__ import annotations

import sys
from importlib import metadata

from tools.lock_digest import (
    LOCK,
    canonical_name,
    locked_versions,
    recorded_digest,
    requirements_digest,
)


def mismatches() -> list[str]:
    """One line per locked package missing or at another version, and one if the lock is stale."""
    problems = []
    if recorded_digest() != requirements_digest():
        problems.append(
            f"{LOCK.name} is stale: pyproject.toml's requirements changed; run make lock"
        )
    installed = {canonical_name(d.metadata["Name"]): d.version for d in metadata.distributions()}
    for name, version in sorted(locked_versions().items()):
        have = installed.get(name)
        if have != version:
            problems.append(f"{name}: locked {version}, installed {have or 'nothing'}")
    return problems


def main() -> int:
    problems = mismatches()
    for p in problems:
        print(f"check-lock: {p}", file=sys.stderr)
    if not problems:
        print(f"check-lock: {len(locked_versions())} packages as locked in {LOCK.name}")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
