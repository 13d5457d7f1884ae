"""Saved fitted models: a JSON description that refits deterministically, plus the method's own
file where it has one (``save(path)``, e.g. the frame-weighted generator's ``.npz``).

No pickles. Loading checks the demo files' SHA-256 against the saved ones, so a model file
never silently refits on different data.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

from experiments.errors import UsageError
from experiments.protocol import (
    SEGMENT_FRAMES,
    FittedMotion,
    fit_segmented,
    fit_transport,
    load_demonstrations,
)
from experiments.results import write_json_atomic
from experiments.runner import FitSpec
from fwmg import method_settings

MODEL_FORMAT = "fwmg-fitted-model"
MODEL_VERSION = 1


def sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def save_fitted(spec: FitSpec, out_dir: str | Path) -> tuple[Path, FittedMotion]:
    """Fit ``spec`` and write ``model.json`` (and the transport model's own file if the method
    can save itself) into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    motion = fit_segmented(spec)
    fit_time = time.perf_counter() - t0
    description: dict[str, Any] = {
        "format": MODEL_FORMAT,
        "version": MODEL_VERSION,
        **spec.to_dict(),
        "demos": [str(Path(p).resolve()) for p in spec.demos],
        "demo_sha256": [sha256(p) for p in spec.demos],
        "segment_frames": [list(f) for f in SEGMENT_FRAMES],
        "fit_time_s": fit_time,
        "files": {},
    }
    transport = fit_transport(
        spec.method, spec.task, load_demonstrations(spec.demos), spec.seed, **dict(spec.params)
    )
    if callable(getattr(transport, "save", None)):
        name = f"transport_{spec.method}.npz"
        transport.save(out / name)
        description["files"]["transport"] = name
    for attr in ("w", "diagnostics"):
        value = getattr(transport, attr, None)
        if value is not None:
            description.setdefault("transport_model", {})[attr] = _jsonable(value)
    description.setdefault("transport_model", {})["settings"] = method_settings(transport)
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
    """Refit the model a ``model.json`` describes, after checking its demo files."""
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
        raise UsageError(f"{p}: not a valid model file ({exc}).") from None
    if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
        raise UsageError(f"{p}: not an fwmg model file (format {MODEL_FORMAT!r} expected).")
    spec = _fit_spec(p, d)
    for demo, digest in zip(spec.demos, d["demo_sha256"]):
        if not Path(demo).is_file():
            raise UsageError(f"{p}: its demo file {demo} is missing.")
        if sha256(demo) != digest:
            raise UsageError(
                f"{p}: its demo file {demo} changed since the fit; refit with `fwmg fit`."
            )
    return spec, fit_segmented(spec)


REQUIRED_FIELDS = ("task", "method", "demos", "demo_sha256", "seed")
"""Fields every ``model.json`` holds."""


def _fit_spec(p: Path, d: dict[str, Any]) -> FitSpec:
    """The FitSpec a model description gives, after checking each field."""
    import envs
    from fwmg import method_names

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
    if d["method"] not in method_names():
        raise UsageError(
            f"{p}: unknown method {d['method']!r}; valid methods are {', '.join(method_names())}."
        )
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
        params=tuple(sorted(params.items())),
    )
