"""The code revision that results depend on, so that a rerun never reuses stale results.

:func:`code_revision` hashes every file of the library (``fwmg``), the simulation (``envs``,
with its situation sets and the robot models: ``assets/`` of the source tree, ``envs/assets/``
of the installed wheel, hashed under the latter name in both) and the pipeline (``experiments``).
Trial rows carry it (``code_revision``, part of their identity) and so do the J_DTW studies'
block configs, so after any change of the code a rerun with the same ``--out`` redoes the work
instead of reusing rows computed by other code; with the code unchanged it resumes. Code
outside these (e.g. a method registered from your own package) is not hashed.

The revision also covers the versions of the packages that decide the numbers
(:data:`RESULT_PACKAGES`: the simulator, the IK, the numerics and the kernels' compiler) and the
machine's numerics
(:func:`numerics`: the OpenBLAS kernel and the SIMD level numpy runs): a row made under another
MuJoCo or mink version, or on a CPU whose kernels round otherwise, is stale and rerun. Rows and
configs record them as ``versions``.
"""

from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("fwmg", "envs", "experiments")
"""Packages under the project root (or site-packages) whose files the results depend on."""
SOURCE_ASSETS = "assets"
"""The models' folder at the top of the source tree; the wheel installs it as ``envs/assets``."""
INSTALLED_ASSETS = Path("envs", "assets")

LENGTH = 12
"""Hex digits of the revision kept."""

RESULT_PACKAGES = ("mujoco", "mink", "daqp", "numpy", "scipy", "numba", "llvmlite")
"""Distributions whose versions decide the results (recorded beside the code revision): the
simulator, the IK and its QP solver (called directly by ``envs.sim.arm_ik`` and
``envs.sim.reach``), the numerics, and the compiler of the DTW, EM, IK and impedance kernels
(numba on llvmlite: another LLVM may round a compiled loop otherwise)."""


def _files(folder: Path) -> list[Path]:
    return sorted(
        p
        for p in folder.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    )


def _source_files() -> list[tuple[Path, Path]]:
    """(name in the installed layout, path) of every file under :data:`SOURCES` and the models,
    sorted by name."""
    files = {p.relative_to(ROOT): p for name in SOURCES for p in _files(ROOT / name)}
    if not (ROOT / INSTALLED_ASSETS).is_dir():  # the source tree
        assets = ROOT / SOURCE_ASSETS
        files.update({INSTALLED_ASSETS / p.relative_to(assets): p for p in _files(assets)})
    return sorted(files.items())


@functools.cache
def dependency_versions() -> dict[str, str]:
    """``{distribution: version}`` of :data:`RESULT_PACKAGES` ("not installed" where absent),
    then :func:`numerics`."""
    versions = {}
    for name in RESULT_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return {**versions, **numerics()}


@functools.cache
def numerics() -> dict[str, str]:
    """The machine's side of the last bits: ``blas_kernel``, the OpenBLAS kernel numpy runs
    (``Haswell``, ``SkylakeX``, ...; ``none`` without OpenBLAS), and ``simd``, the highest x86
    level numpy's own loops dispatch to (``X86_V3`` = AVX2, ``X86_V4`` = AVX-512; ``none``
    elsewhere). The same plan pours 47 % of the cup's balls under one kernel and 100 % under
    another, so they decide outcomes as the versions do."""
    from threadpoolctl import threadpool_info

    try:  # importing numpy loads its BLAS, which threadpool_info then finds
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:  # pragma: no cover - numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__  # type: ignore[no-redef]
    blas = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    levels = sorted(k for k, on in __cpu_features__.items() if on and k.startswith("X86_V"))
    return {
        "blas_kernel": str(blas[0].get("architecture", "none")) if blas else "none",
        "simd": levels[-1] if levels else "none",
    }


@functools.cache
def code_revision() -> str:
    """SHA-256 (first :data:`LENGTH` hex digits) of the paths and bytes of every file under
    :data:`SOURCES` and the models and of :func:`dependency_versions`; the same in every process of a run."""
    h = hashlib.sha256()
    for name, version in dependency_versions().items():
        h.update(f"{name}=={version}\0".encode())
    for relative, path in _source_files():
        h.update(relative.as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:LENGTH]
