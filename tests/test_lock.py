"""requirements.lock against pyproject.toml: the lock pins what pyproject asks for, and is current.

``make lock`` (tools/lock.sh) writes the lock with a digest of pyproject.toml's requirements on
its first line; editing a requirement without refreshing the lock fails here. Every requirement
(dependencies, every extra, the build system) has a pin in the lock that satisfies it, so the
ranges library users install from and the versions the benchmark runs on cannot drift apart.
"""

from __future__ import annotations

from pathlib import Path

from packaging.markers import default_environment
from packaging.requirements import Requirement

from tools import lock_digest

LOCK_ENV = {**default_environment(), "python_version": "3.11", "python_full_version": "3.11.7"}
"""The Python the lock is made for (CI's)."""


def test_the_lock_records_the_current_requirements() -> None:
    assert lock_digest.recorded_digest() == lock_digest.requirements_digest(), (
        "requirements.lock is stale: pyproject.toml's requirements changed; run `make lock`"
    )


def test_every_requirement_has_a_satisfying_pin() -> None:
    pins = lock_digest.locked_versions()
    for group, reqs in lock_digest.pyproject_requirements().items():
        for text in reqs:
            req = Requirement(text)
            if req.marker is not None and not req.marker.evaluate({**LOCK_ENV, "extra": ""}):
                continue
            name = lock_digest.canonical_name(req.name)
            assert name in pins, f"{group}: {text} has no pin in requirements.lock"
            assert req.specifier.contains(pins[name], prereleases=True), (
                f"{group}: {text} not satisfied by the locked {name}=={pins[name]}"
            )


def test_the_digest_follows_requirements_not_formatting(tmp_path: Path) -> None:
    text = lock_digest.PYPROJECT.read_text()
    same = tmp_path / "same.toml"
    same.write_text(text.replace('"numpy>=1.26"', '"numpy >= 1.26"'))
    other = tmp_path / "other.toml"
    other.write_text(text.replace('"numpy>=1.26"', '"numpy>=1.27"'))
    assert '"numpy>=1.26"' in text
    digest = lock_digest.requirements_digest()
    assert lock_digest.requirements_digest(same) == digest
    assert lock_digest.requirements_digest(other) != digest


def test_mink_stays_bounded_and_the_result_packages_are_pinned() -> None:
    reqs = {
        Requirement(r).name: Requirement(r)
        for r in lock_digest.pyproject_requirements()["dependencies"]
    }
    assert not reqs["mink"].specifier.contains("1.4.0"), "mink's private kernels: keep it < 1.4"
    pins = lock_digest.locked_versions()
    for name in ("mujoco", "mink", "numpy", "scipy", "ruff", "mypy", "pytest"):
        assert name in pins, name
