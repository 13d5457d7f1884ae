"""What a trial is: :class:`FitSpec` (the model to fit), :class:`TrialSpec` (one trial, and its
identity in the results store), :func:`spawn_key` (independent random streams from names, ``fwmg.seeds``) and the
:class:`Pipeline` protocol that fits and runs them.

The specs are frozen, hashable and picklable: the runner (:mod:`experiments.runner`) ships them
to worker processes and keys its model cache and results by them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from experiments.identity import inputs_digest
from experiments.results import Row, json_safe, trial_key
from experiments.revision import dependency_versions
from fwmg.errors import UnknownMethodError
from fwmg.seeds import spawn_key

if TYPE_CHECKING:
    from fwmg.method_plugins import MethodOrigin


@dataclass(frozen=True)
class FitSpec:
    """What to fit: everything a worker needs to refit the model deterministically.

    Attributes:
        task: task name.
        method: method name (registry key, installed entry point or import path
            ``package.module:ClassName``; a worker imports it by this name).
        demos: demo file paths, in order.
        seed: seed of the fit's random generator.
        params: method parameter overrides as sorted ``(name, value)`` pairs.
    """

    task: str
    method: str
    demos: tuple[str, ...]
    seed: int
    params: tuple[tuple[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "method": self.method,
            "demos": list(self.demos),
            "seed": self.seed,
            "params": dict(self.params),
        }


@dataclass(frozen=True)
class TrialSpec:
    """One trial.

    Attributes:
        task: task name.
        method: method name.
        situation_set: the set the situation comes from ("random20", "validation", "random").
        situation: index of the situation in its set.
        seed: the run's seed.
        fit: how to fit the method the trial executes.
        situation_params: the situation as a JSON-safe dict (``Situation.to_dict()``).
        ground_truth: path of the demo recorded in this situation (for J_DTW), or None.
        variant: how the pipeline runs the trial when it has options ("" for its default).
        revision: the code revision the trial runs under (``experiments.revision``; "" when
            the pipeline does not track one), part of its identity: rows of other code are
            not reused.

    Its identity (:attr:`key`) adds :attr:`inputs_sha256`, the digest of the training demos'
    contents, the fit's settings, the situation's content and the ground truth
    (:func:`experiments.identity.inputs_digest`): rows of other inputs are not reused either.
    """

    task: str
    method: str
    situation_set: str
    situation: int
    seed: int
    fit: FitSpec
    situation_params: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    ground_truth: str | None = None
    variant: str = ""
    revision: str = ""

    @property
    def key(self) -> tuple[Any, ...]:
        """The identity of this trial's row (:func:`experiments.results.trial_key`)."""
        return trial_key(self.base_row())

    @property
    def inputs_sha256(self) -> str:
        """Digest of the inputs that decide the outcome besides the key's names."""
        from fwmg.method_plugins import is_builtin_method

        fit = self.fit.to_dict()
        del fit["demos"]  # their contents are digested, not their paths
        origin = _method_origin(self.fit.method)
        if origin is not None and not is_builtin_method(self.fit.method):
            # the code revision covers fwmg's own methods only: a method of your own counts
            # with its version and source digest, so editing it redoes its trials
            fit["origin"] = origin.to_dict()
        return inputs_digest(self.fit.demos, fit, self.situation_params, self.ground_truth)

    def base_row(self) -> Row:
        row: Row = {
            "task": self.task,
            "method": self.method,
            "situation_set": self.situation_set,
            "situation": self.situation,
            "seed": self.seed,
            "variant": self.variant,
            "code_revision": self.revision,
            "versions": dependency_versions(),
            "inputs_sha256": self.inputs_sha256,
            "method_params": json_safe(dict(self.fit.params)),
        }
        origin = _method_origin(self.fit.method)
        if origin is not None:
            row.update(method_import_path=origin.import_path, method_version=origin.version)
        return row

    def rng(self) -> np.random.Generator:
        """The trial's own generator, derived from the seed and the trial's identity."""
        return np.random.default_rng(
            spawn_key(self.seed, self.task, self.method, self.situation_set, self.situation)
        )


def _method_origin(name: str) -> MethodOrigin | None:
    """Where method ``name`` comes from; None for a name no registry knows (the runner also
    runs pipelines of their own names). An import path that does not load raises."""
    from fwmg.method_plugins import is_import_path, method_origin

    try:
        return method_origin(name)
    except UnknownMethodError:
        if is_import_path(name):
            raise
        return None


class Pipeline(Protocol):
    """What the runner runs. Implementations must be picklable (module-level classes)."""

    def fit(self, spec: FitSpec) -> Any: ...

    def trial(self, model: Any, spec: TrialSpec) -> Row: ...
