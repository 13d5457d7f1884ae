"""Frame-weighted generator model files: parameters, ``w``, the fit's diagnostics, the learned
orientation and the training demos, without pickle (``fwmg.model_io``);
:meth:`fwmg.FrameWeightedGenerator.save` and :meth:`~fwmg.FrameWeightedGenerator.load`."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from fwmg.errors import ModelFileError
from fwmg.fit_diagnostics import FitDiagnostics
from fwmg.model_io import (
    demonstration_from_state,
    demonstration_state,
    load_model_state,
    save_state,
)
from fwmg.orientation_fit import LearnedOrientation

if TYPE_CHECKING:
    from fwmg.generator import FrameWeightedGenerator

G = TypeVar("G", bound="FrameWeightedGenerator")

MODEL_KIND = "fwmg.FrameWeightedGenerator"
MODEL_VERSION = 1


def save_generator(model: FrameWeightedGenerator, path: str | os.PathLike[str]) -> None:
    """Save the fitted ``model`` (parameters, ``w``, diagnostics, training demos) to a
    ``.npz`` or ``.json`` file, atomically and without pickle."""
    model._check_fitted()
    arrays: dict[str, NDArray[Any]] = {}
    demo_meta = []
    for i, demo in enumerate(model.demos):
        demo_arrays, meta = demonstration_state(demo, f"demo{i}_")
        arrays.update(demo_arrays)
        demo_meta.append(meta)
    if model.w is not None:
        arrays["w"] = model.w
    header = {
        "kind": MODEL_KIND,
        "class": type(model).__name__,
        "version": MODEL_VERSION,
        "params": model._params(),
        "n_demos": len(model.demos),
        "demo_metadata": demo_meta,
        "diagnostics": None if model.diagnostics is None else model.diagnostics.to_dict(),
        "orientation_model": (
            None if model.orientation_model is None else model.orientation_model.to_dict()
        ),
    }
    save_state(path, arrays, header)


def load_generator(cls: type[G], path: str | os.PathLike[str]) -> G:
    """Load a ``cls`` (:class:`fwmg.FrameWeightedGenerator` or a subclass) written by
    :func:`save_generator`.

    Raises:
        ModelFileError: missing, corrupt, or not a frame-weighted generator file.
    """
    arrays, meta = load_model_state(path, MODEL_KIND, MODEL_VERSION)
    try:
        model = cls(**meta["params"])
        demos = [
            demonstration_from_state(arrays, f"demo{i}_", meta["demo_metadata"][i])
            for i in range(int(meta["n_demos"]))
        ]
    except (KeyError, TypeError, IndexError) as exc:
        raise ModelFileError(f"{path} has an incomplete header: {exc}") from None
    model._set_demos(demos)
    if "w" in arrays:
        model.w = np.asarray(arrays["w"], dtype=np.float64)
    if meta.get("diagnostics") is not None:
        model.diagnostics = FitDiagnostics.from_dict(meta["diagnostics"])
    if meta.get("orientation_model") is not None:
        model.orientation_model = LearnedOrientation.from_dict(meta["orientation_model"])
    return model
