"""TP-GMM model files: the fitted mixture, its selection and its training demos, without pickle
(``fwmg.model_io``); :meth:`fwmg.TPGMM.save` and :meth:`fwmg.TPGMM.load`."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from fwmg.baselines.tpgmm_em import EMDiagnostics
from fwmg.baselines.tpgmm_settings import TPGMMTuning
from fwmg.errors import ModelFileError
from fwmg.model_io import (
    demonstration_from_state,
    demonstration_state,
    load_model_state,
    save_state,
)
from fwmg.selection import Selection

if TYPE_CHECKING:
    from fwmg.baselines.tpgmm import TPGMM

T = TypeVar("T", bound="TPGMM")

MODEL_KIND = "fwmg-tpgmm"
MODEL_VERSION = 1


def tpgmm_params(model: TPGMM) -> dict[str, Any]:
    """``model``'s constructor arguments, JSON-serialisable."""
    t = model.tuning
    return {
        "n_components": model.n_components,
        "reg": model.reg,
        "tol": model.tol,
        "max_iter": model.max_iter,
        "n_frames": model.n_frames,
        "init": model.init,
        "seed": model.seed,
        "reproduction": model.reproduction,
        "orientation": model.orientation,
        "tuning": {
            "reg": list(t.reg),
            "n_components": list(t.n_components),
            "max_folds": t.max_folds,
            "tol": t.tol,
        },
    }


def save_tpgmm(model: TPGMM, path: str | os.PathLike[str]) -> None:
    """Save the fitted ``model`` (parameters, mixture, selection, training demos) to a ``.npz``
    or ``.json`` file, atomically and without pickle."""
    model._require_fitted()
    arrays: dict[str, NDArray[Any]] = {
        "priors": model.priors,
        "means": model.means,
        "covariances": model.covariances,
        "loglik_history": model.diagnostics.loglik_history,
    }
    demo_meta = []
    for i, demo in enumerate(model._demos):
        demo_arrays, meta = demonstration_state(demo, f"demo{i}_")
        arrays.update(demo_arrays)
        demo_meta.append(meta)
    header = {
        "kind": MODEL_KIND,
        "version": MODEL_VERSION,
        "params": tpgmm_params(model),
        "settings": model.settings(),
        "selection": None if model._selection is None else model._selection.to_dict(),
        "n_demos": len(model._demos),
        "demo_metadata": demo_meta,
        "diagnostics": {
            "n_iter": model.diagnostics.n_iter,
            "converged": model.diagnostics.converged,
            "time_s": model.diagnostics.time_s,
        },
    }
    save_state(path, arrays, header)


def load_tpgmm(cls: type[T], path: str | os.PathLike[str]) -> T:
    """Load a ``cls`` (:class:`fwmg.TPGMM`) written by :func:`save_tpgmm` (no refit, no re-tuning).

    Raises:
        ModelFileError: missing, corrupt, or not a TP-GMM file of this version.
    """
    arrays, meta = load_model_state(path, MODEL_KIND, MODEL_VERSION)
    try:
        params = dict(meta["params"])
        tuning = params.pop("tuning")
        model = cls(
            **params,
            tuning=TPGMMTuning(
                reg=tuple(tuning["reg"]),
                n_components=tuple(tuning["n_components"]),
                max_folds=int(tuning["max_folds"]),
                tol=float(tuning["tol"]),
            ),
        )
        demos = [
            demonstration_from_state(arrays, f"demo{i}_", meta["demo_metadata"][i])
            for i in range(int(meta["n_demos"]))
        ]
        settings = meta["settings"]
        model._set_fitted(
            demos,
            np.asarray(arrays["priors"], dtype=np.float64),
            np.asarray(arrays["means"], dtype=np.float64),
            np.asarray(arrays["covariances"], dtype=np.float64),
            int(settings["n_components"]),
            float(settings["reg"]),
        )
        model._selection = (
            None if meta["selection"] is None else Selection.from_dict(meta["selection"])
        )
        diag = meta["diagnostics"]
        model._diagnostics = EMDiagnostics(
            loglik_history=np.asarray(arrays["loglik_history"], dtype=np.float64),
            n_iter=int(diag["n_iter"]),
            converged=bool(diag["converged"]),
            time_s=float(diag["time_s"]),
        )
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        raise ModelFileError(f"{path} has an incomplete header: {exc}") from None
    return model
