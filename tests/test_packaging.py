"""An ordinary (non-editable) install of fwmg: the sdist and the wheel carry the package data, and
the installed ``fwmg`` runs from a folder outside the repository without seeing the source tree.

The wheel is installed with ``--no-deps`` into a fresh venv; its dependencies come from this
interpreter's site-packages through a ``.pth`` path line. A path line adds the folder to
``sys.path`` without processing the ``.pth`` files inside it, so the repository's editable
``__editable__`` finder stays inactive there, and the venv's own site-packages comes first.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("fwmg", "envs", "experiments")
ASSETS = "assets"
"""The models' folder at the top of the repository, installed as ``envs/assets``."""
TASK = "flower_in_vase"  # records and evaluates faster than roller_on_holder; seed 0 succeeds
WHERE = """\
import json, sys, envs, experiments, fwmg
from envs.package_data import ASSETS_DIR
files = [envs.__file__, experiments.__file__, fwmg.__file__, str(ASSETS_DIR)]
print(json.dumps(files + [[type(f).__name__ for f in sys.meta_path]]))
"""
"""Where the installed interpreter finds the packages and the models, and its import finders."""


def _source_files() -> set[str]:
    """Every file of the source tree that the installed packages must hold: their modules, the
    MJCF models with their README and LICENSE (top-level ``assets/``), the situation sets and
    ``py.typed``."""
    names = {p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    names |= {p for p in (ROOT / ASSETS).rglob("*") if p.is_file()}
    names |= set((ROOT / "envs" / "situations").glob("*.json"))
    names.add(ROOT / "fwmg" / "py.typed")
    return {p.relative_to(ROOT).as_posix() for p in names if "__pycache__" not in p.parts}


def _package_files() -> set[str]:
    """:func:`_source_files` where the wheel installs them: ``assets/`` as ``envs/assets/``."""
    return {f"envs/{name}" if name.startswith(f"{ASSETS}/") else name for name in _source_files()}


def test_the_build_lists_every_package_folder() -> None:
    """``pyproject.toml`` lists the packages (to map ``assets/`` to ``envs.assets``): a folder
    with an ``__init__.py`` left out of the list would be missing from the wheel."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {
        init.parent.relative_to(ROOT).as_posix().replace("/", ".")
        for pkg in PACKAGES
        for init in (ROOT / pkg).rglob("__init__.py")
    }
    assert set(setuptools["packages"]) == folders | {"envs.assets"}, (
        f"add to [tool.setuptools] packages: {sorted(folders - set(setuptools['packages']))}"
    )
    assert setuptools["package-dir"] == {"envs.assets": ASSETS}


def _run(cmd: list[str | Path], cwd: Path, env: dict[str, str] | None = None) -> str:
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, (
        f"{' '.join(map(str, cmd))} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    )
    return proc.stdout


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Folder with the sdist and the wheel that ``python -m build`` makes of the repository
    (from a copy of it, so the build leaves nothing behind in the tree)."""
    base = tmp_path_factory.mktemp("dist")
    src = base / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    for pkg in (*PACKAGES, ASSETS):
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    _run([sys.executable, "-m", "build", "--outdir", base / "out", src], cwd=base)
    return base / "out"


def _one(folder: Path, pattern: str) -> Path:
    found = sorted(folder.glob(pattern))
    assert len(found) == 1, f"expected one {pattern} in {folder}, found {found}"
    return found[0]


def test_wheel_and_sdist_hold_the_models_situation_sets_and_py_typed(dist: Path) -> None:
    expected = _package_files()
    assert {
        "envs/assets/panda/panda.xml",
        "envs/assets/panda/scene.xml",
        "envs/assets/panda/README.md",
        "envs/assets/panda/LICENSE",
        "envs/situations/flower_in_vase_train.json",
        "envs/situations/roller_on_holder_random20.json",
        "fwmg/py.typed",
    } <= expected
    with zipfile.ZipFile(_one(dist, "fwmg-*.whl")) as whl:
        in_wheel = {n for n in whl.namelist() if n.split("/")[0] in PACKAGES}
    assert in_wheel == expected, (
        f"missing from the wheel: {sorted(expected - in_wheel)}; "
        f"unexpected: {sorted(in_wheel - expected)}"
    )
    with tarfile.open(_one(dist, "fwmg-*.tar.gz")) as sdist:
        in_sdist = {n.split("/", 1)[1] for n in sdist.getnames() if "/" in n}
    in_source = _source_files() | {"pyproject.toml", "README.md"}
    assert in_source <= in_sdist, sorted(in_source - in_sdist)


@pytest.mark.slow  # about 15-20 s: build, venv, record and one trial
def test_installed_wheel_records_and_evaluates_outside_the_repository(
    dist: Path, tmp_path: Path
) -> None:
    venv = tmp_path / "venv"
    # No PYTHONPATH: with it the repository would be on sys.path, for pip as for fwmg.
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["VIRTUAL_ENV"] = str(venv)
    env.setdefault("MUJOCO_GL", "egl")
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp_path, env=env)
    python = venv / "bin" / "python"
    # Installed before the .pth exists, so pip sees an empty environment (not the editable fwmg).
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            python,
            "install",
            "--no-deps",
            "--no-index",
            _one(dist, "fwmg-*.whl"),
        ],
        cwd=tmp_path,
        env=env,
    )
    site = Path(
        _run(
            [python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
            cwd=tmp_path,
            env=env,
        ).strip()
    )
    deps = dict.fromkeys([sysconfig.get_path("purelib"), sysconfig.get_path("platlib")])
    (site / "_fwmg_test_dependencies.pth").write_text("".join(f"{d}\n" for d in deps))

    work = tmp_path / "work"
    work.mkdir()
    where = json.loads(_run([python, "-c", WHERE], cwd=work, env=env))
    for path in where[:4]:
        assert Path(path).resolve().is_relative_to(venv.resolve()), where
    assert not any("editable" in name.lower() for name in where[4]), where[4]

    fwmg = venv / "bin" / "fwmg"
    assert "record" in _run([fwmg, "--help"], cwd=work, env=env)
    _run([fwmg, "record", "--task", TASK, "--set", "train", "--out", "D"], cwd=work, env=env)
    _run(
        [
            fwmg,
            "evaluate",
            "--task",
            TASK,
            "--method",
            "fwmg",
            "--situations",
            "1",
            "--jobs",
            "1",
            "--demos",
            "D",
            "--out",
            "E",
            "--no-progress",
        ],
        cwd=work,
        env=env,
    )
    rows = [json.loads(line) for line in (work / "E" / "trials.jsonl").read_text().splitlines()]
    assert [(r["task"], r["method"], r["success"]) for r in rows] == [(TASK, "fwmg", True)], rows
