"""Saved fitted models: one portable ``model.json`` (format version 2), no pickles.

The file holds everything generation needs: the method (a name or an import path
``package.module:ClassName``, with where its code came from: ``method_origin``), its parameters
and settings, the seed,
the segment layout (``EXECUTION_SEGMENT_FRAMES``), the reference demos themselves (each demo file's bytes,
base64, with its SHA-256), the transport model's weights, the package versions, and a SHA-256
of all of it (``content_sha256``). Loading needs no demo files: it checks the checksum (a
corrupted or edited file is refused), refuses a model whose demo files, still at the paths it
was fitted from (``demo_paths``), now differ from its demos, rebuilds the demos from the file and refits them
deterministically, then checks that the refit's weights equal the saved ones (a different
numpy / scipy giving a different fit is an error, not a silent change). Version-1 files (a
recipe naming demo files by absolute path) are refused with a message to refit.
"""

from __future__ import annotations

import base64
import hashlib
import json
import tempfile
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from experiments.cli.method_params import freeze
from experiments.demos import load_demonstrations
from experiments.errors import UsageError
from experiments.motion import FittedMotion, fit_segmented, fit_transport
from experiments.results import write_json_atomic
from experiments.segments import demo_segment_frames
from experiments.trial_spec import FitSpec
from fwmg import method_origin, method_settings

MODEL_FORMAT = "fwmg-fitted-model"
MODEL_VERSION = 2
VERSIONED_PACKAGES = ("fwmg", "numpy", "scipy", "mujoco", "mink")


def package_versions() -> dict[str, str]:
    out = {}
    for name in VERSIONED_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _content_digest(description: dict[str, Any]) -> str:
    body = {k: v for k, v in description.items() if k != "content_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def save_fitted(spec: FitSpec, out_dir: str | Path) -> tuple[Path, FittedMotion]:
    """Fit ``spec`` and write the portable ``model.json`` (module docstring) into ``out_dir``;
    the transport model's own file too where the method can save itself."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    motion = fit_segmented(spec)
    fit_time = time.perf_counter() - t0
    description: dict[str, Any] = {
        "format": MODEL_FORMAT,
        "version": MODEL_VERSION,
        **spec.to_dict(),
        "demos": [Path(p).name for p in spec.demos],
        "demo_paths": [str(Path(p).resolve()) for p in spec.demos],
        "demo_sha256": [sha256(p) for p in spec.demos],
        "demo_files": [base64.b64encode(Path(p).read_bytes()).decode() for p in spec.demos],
        "segment_frames": [list(f) for f in demo_segment_frames(motion.demos)],
        "packages": package_versions(),
        "method_origin": method_origin(spec.method).to_dict(),
        "fit_time_s": fit_time,
        "files": {},
    }
    transport = fit_transport(
        spec.method, spec.task, load_demonstrations(spec.demos), spec.seed, **dict(spec.params)
    )
    if callable(getattr(transport, "save", None)):
        name = f"transport_{spec.method.replace(':', '.')}.npz"
        transport.save(out / name)
        description["files"]["transport"] = name
    for attr in ("w", "diagnostics"):
        value = getattr(transport, attr, None)
        if value is not None:
            description.setdefault("transport_model", {})[attr] = _jsonable(value)
    description.setdefault("transport_model", {})["settings"] = _jsonable(
        method_settings(transport)
    )
    description["content_sha256"] = _content_digest(description)
    path = write_json_atomic(out / "model.json", description)
    return path, motion


def _jsonable(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "_asdict"):
        return {k: _jsonable(v) for k, v in value._asdict().items()}
    if hasattr(value, "__dataclass_fields__"):
        return {k: _jsonable(getattr(value, k)) for k in value.__dataclass_fields__}
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value if isinstance(value, (int, float, str, bool, type(None))) else repr(value)


def load_fitted(path: str | Path) -> tuple[FitSpec, FittedMotion]:
    """Load a portable ``model.json`` (module docstring): checks, then the fitted motion.

    Raises:
        UsageError: missing, corrupted or edited file, an old recipe file, or a refit that
            differs from the saved weights.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "model.json"
    try:
        d = json.loads(p.read_text())
    except FileNotFoundError:
        raise UsageError(
            f"model file {str(p)!r} does not exist; write one with `fwmg fit`."
        ) from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"{p}: not a valid model file, truncated or corrupted ({exc}).") from None
    if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
        raise UsageError(f"{p}: not an fwmg model file (format {MODEL_FORMAT!r} expected).")
    if d.get("version") == 1:
        raise UsageError(
            f"{p}: a version-1 model recipe (it names demo files by path and refits from them); "
            "this fwmg reads portable version-2 models: rerun `fwmg fit` on the demos."
        )
    if d.get("version") != MODEL_VERSION:
        raise UsageError(
            f"{p}: model format version {d.get('version')!r}; this fwmg reads version "
            f"{MODEL_VERSION}."
        )
    if d.get("content_sha256") != _content_digest(d):
        raise UsageError(f"{p}: corrupted or edited (its content checksum does not match).")
    checked = _fit_spec(p, d)
    if not isinstance(d.get("demo_files"), list) or len(d["demo_files"]) != len(checked.demos):
        raise UsageError(f"{p}: not a complete model file: its embedded demos are missing.")
    _check_named_demos(p, d)
    folder = Path(tempfile.mkdtemp(prefix="fwmg_model_"))
    files = []
    for name, digest, blob in zip(d["demos"], d["demo_sha256"], d["demo_files"]):
        raw = base64.b64decode(blob)
        if hashlib.sha256(raw).hexdigest() != digest:
            raise UsageError(f"{p}: its embedded demo {name} is corrupted.")
        target = folder / name
        target.write_bytes(raw)
        files.append(str(target))
    spec = FitSpec(
        task=checked.task,
        method=checked.method,
        demos=tuple(files),
        seed=checked.seed,
        params=checked.params,
    )
    motion = fit_segmented(spec)
    saved_w = d.get("transport_model", {}).get("w")
    if saved_w is not None:
        transport = fit_transport(
            spec.method, spec.task, motion.demos, spec.seed, **dict(spec.params)
        )
        if _jsonable(getattr(transport, "w", None)) != saved_w:
            raise UsageError(
                f"{p}: the refit's weights differ from the saved ones (packages then: "
                f"{d.get('packages')}, now: {package_versions()})."
            )
    return spec, motion


def _check_named_demos(p: Path, d: dict[str, Any]) -> None:
    """Refuse a model whose demo files, still where it was fitted, now hold other demos: it
    was made from other inputs (a moved model, whose files are gone, uses its embedded ones)."""
    paths = d.get("demo_paths", [])
    if not isinstance(paths, list) or len(paths) not in (0, len(d["demo_sha256"])):
        raise UsageError(f"{p}: 'demo_paths' must list one path per demo.")
    for path, digest in zip(paths, d["demo_sha256"]):
        if Path(path).is_file() and sha256(path) != digest:
            raise UsageError(
                f"{p} was fitted on another version of {path} (its SHA-256 then: "
                f"{digest[:12]}..., now: {sha256(path)[:12]}...): the demos changed since the "
                "fit; fit again with `fwmg fit` on the demos as they are now."
            )


REQUIRED_FIELDS = ("task", "method", "demos", "demo_sha256", "seed")
"""Fields every ``model.json`` holds."""


def _fit_spec(p: Path, d: dict[str, Any]) -> FitSpec:
    """The FitSpec a model description gives, after checking each field."""
    import envs
    from fwmg import UnknownMethodError, get_method_spec

    missing = [k for k in REQUIRED_FIELDS if k not in d]
    if missing:
        raise UsageError(
            f"{p}: not a complete model file: missing {', '.join(missing)} (a model file holds "
            f"{', '.join(REQUIRED_FIELDS)}); write it again with `fwmg fit`."
        )
    if d["task"] not in envs.task_names():
        raise UsageError(
            f"{p}: unknown task {d['task']!r}; valid tasks are {', '.join(envs.task_names())}."
        )
    try:
        get_method_spec(d["method"])
    except UnknownMethodError as exc:
        raise UsageError(f"{p}: {exc}") from None
    seed = d["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise UsageError(f"{p}: 'seed' must be an integer, got {seed!r}.")
    demos, digests = d["demos"], d["demo_sha256"]
    if (
        not isinstance(demos, list)
        or not isinstance(digests, list)
        or not all(isinstance(x, str) for x in demos + digests)
        or len(demos) != len(digests)
        or not demos
    ):
        raise UsageError(
            f"{p}: 'demos' and 'demo_sha256' must be lists of the same, non-zero length of "
            "file names and SHA-256 digests."
        )
    params = d.get("params", {})
    if not isinstance(params, dict):
        raise UsageError(f"{p}: 'params' must be an object of method parameters, got {params!r}.")
    return FitSpec(
        task=d["task"],
        method=d["method"],
        demos=tuple(demos),
        seed=seed,
        params=tuple(sorted((k, freeze(v)) for k, v in params.items())),
    )
