"""The code revision that trial rows and J_DTW blocks carry (``experiments.revision``)."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from experiments import revision


@pytest.fixture
def tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    for name, text in {
        "fwmg/core.py": "x = 1\n",
        "envs/situations/set.json": "[]\n",
        "experiments/cli/entry_point.py": "y = 2\n",
        "assets/panda/panda.xml": "<mujoco/>\n",
        "fwmg/__pycache__/core.cpython-311.pyc": "bytecode",
        "README.md": "not code\n",
    }.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    monkeypatch.setattr(revision, "ROOT", tmp_path)
    return tmp_path


def hash_now() -> str:
    return revision.code_revision.__wrapped__()  # type: ignore[attr-defined]


def test_revision_changes_with_the_code_only(tree: Path) -> None:
    first = hash_now()
    assert len(first) == revision.LENGTH and first == hash_now()
    (tree / "README.md").write_text("edited\n")
    (tree / "fwmg/__pycache__/core.cpython-311.pyc").write_text("other bytecode")
    assert hash_now() == first
    for name in ("fwmg/core.py", "envs/situations/set.json", "assets/panda/panda.xml"):
        path = tree / name
        before = path.read_text()
        path.write_text(before + " ")
        assert hash_now() != first, name
        path.write_text(before)
        assert hash_now() == first
    (tree / "fwmg/core.py").rename(tree / "fwmg/moved.py")  # a rename is a change too
    assert hash_now() != first


def test_protocol_trials_and_paper_config_carry_the_revision() -> None:
    from experiments.paper import PaperConfig
    from experiments.runner import TrialSpec
    from experiments.trial_pipeline import trial_specs

    code = revision.code_revision()
    assert code == hash_now()  # cached per process, equal to a fresh hash of the tree

    class Situation:
        def to_dict(self) -> dict[str, float]:
            return {"x": 0.5}

    specs: list[TrialSpec] = trial_specs(
        "flower_in_vase", ["fwmg"], "random20", [Situation()], ["d0.npz"], 0
    )
    assert [s.revision for s in specs] == [code] and code in specs[0].key
    assert specs[0].base_row()["code_revision"] == code
    assert PaperConfig(tasks=("flower_in_vase",)).to_dict()["code_revision"] == code
    assert specs[0].base_row()["versions"] == revision.dependency_versions()
    assert (
        PaperConfig(tasks=("flower_in_vase",)).to_dict()["versions"]["mujoco"]
        == (revision.dependency_versions()["mujoco"])
    )


def test_another_mujoco_or_mink_version_makes_a_new_revision(
    tree: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A row made under another simulator, IK, QP solver or kernel compiler version, or another
    BLAS kernel or SIMD level, is stale: the revision changes."""
    first = hash_now()
    real = revision.dependency_versions.__wrapped__()  # type: ignore[attr-defined]
    assert set(real) == {
        *("mujoco", "mink", "daqp", "numpy", "scipy", "numba", "llvmlite"),
        *("blas_kernel", "simd"),
    }
    assert all(v != "not installed" for v in real.values())
    for name in real:
        other = {**real, name: real[name] + ".post1"}
        monkeypatch.setattr(revision, "dependency_versions", lambda other=other: other)
        assert hash_now() != first, name
    monkeypatch.setattr(revision, "dependency_versions", lambda: real)
    assert hash_now() == first


@pytest.mark.skipif(platform.machine() != "x86_64", reason="OpenBLAS's x86 kernels")
def test_another_blas_kernel_is_another_revision() -> None:
    """The same code and versions under two OpenBLAS kernels (``OPENBLAS_CORETYPE``, both
    available on every x86-64 CPU): two kernels named, two revisions."""
    script = (
        "import json; from experiments import revision; "
        "print(json.dumps([revision.numerics(), revision.code_revision()]))"
    )
    seen = {}
    for kernel in ("Nehalem", "Sandybridge"):
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel}
        out = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
        )
        numerics, code = json.loads(out.stdout)
        assert numerics["blas_kernel"] == kernel
        assert numerics["simd"].startswith("X86_V")
        seen[kernel] = code
    assert seen["Nehalem"] != seen["Sandybridge"]
