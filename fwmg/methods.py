"""One interface for every motion-generation method, and the registry experiments iterate over.

A method is anything with ``fit(demos) -> self`` and ``generate(frames, rng=None) ->
Trajectory`` (:class:`Method`). The registry maps a name to a :class:`MethodSpec`, a factory
with default parameters; :func:`make_method` builds one, :func:`register_method` adds your own::

    import fwmg

    class Replay:  # replays the first demo rigidly with frame 1
        def fit(self, demos):
            self.demo = demos[0]
            return self

        def generate(self, frames, rng=None):
            local = self.demo.frames[0].to_local(self.demo.positions)
            return fwmg.Trajectory(positions=frames[0].to_world(local))

    fwmg.register_method("replay", Replay)
    model = fwmg.make_method("replay").fit(demos)
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from fwmg.errors import FitError, FwmgError, InvalidDemonstrationError, UnknownMethodError
from fwmg.frames import Frame
from fwmg.trajectory import Demonstration, Trajectory

if TYPE_CHECKING:
    from typing_extensions import Self


@runtime_checkable
class Method(Protocol):
    """A motion-generation method: learn from demonstrations, generate for new frames."""

    def fit(self, demos: Sequence[Demonstration]) -> Self:
        """Learn from ``demos`` (each with the task frames of its situation); return self."""
        ...

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        """The motion for the situation ``frames`` (frame 1 start, frame 2 end)."""
        ...


def check_demonstrations(
    demos: Sequence[Any], method: str, n_frames: int | None = None
) -> list[Demonstration]:
    """``demos`` as a list, after checking they are Demonstrations (with ``n_frames`` frames).

    Args:
        demos: what was passed to ``fit``.
        method: the method's name, for the messages.
        n_frames: the exact number of frames required, or None for any (>= 2).

    Raises:
        FitError: no demonstrations.
        InvalidDemonstrationError: an item is not a Demonstration (e.g. a Trajectory, which has
            no task frames) or has another number of frames.
    """
    demos = list(demos)
    if not demos:
        raise FitError(f"{method} needs at least one demonstration, got none.")
    for i, demo in enumerate(demos):
        if not isinstance(demo, Demonstration):
            raise InvalidDemonstrationError(
                f"demos[{i}] is a {type(demo).__name__} without task frames; {method} needs "
                "fwmg.Demonstration objects (e.g. Trajectory.to_demonstration(frames))."
            )
    counts = [d.n_frames for d in demos]
    if n_frames is not None and any(c != n_frames for c in counts):
        raise InvalidDemonstrationError(
            f"{method} was built for n_frames={n_frames} task frames, but the demonstrations "
            f"have {counts}; pass demos with exactly {n_frames} frames (split multi-frame demos "
            "into segments, e.g. with fwmg.Segmented) or set n_frames."
        )
    return demos


MethodFactory = Callable[..., Method]
"""Builds an unfitted method from keyword parameters."""


@dataclass(frozen=True)
class MethodSpec:
    """A registered method: its factory, default parameters and a one-line description.

    Calling the spec builds the method: ``spec(**overrides)`` is
    ``spec.factory(**{**spec.defaults, **overrides})``.
    """

    name: str
    factory: MethodFactory
    defaults: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""

    def __call__(self, **overrides: Any) -> Method:
        return self.factory(**{**self.defaults, **overrides})


def _lazy(module: str, class_name: str) -> MethodFactory:
    """Factory importing ``module.class_name`` on first use (keeps ``import fwmg`` light)."""

    def factory(**params: Any) -> Method:
        cls = getattr(importlib.import_module(module), class_name)
        return cls(**params)

    factory.__name__ = factory.__qualname__ = class_name
    return factory


def dmp_available() -> bool:
    """Whether the optional ``movement_primitives`` (``dmp`` extra) can be found."""
    return all(
        importlib.util.find_spec(m) is not None for m in ("movement_primitives", "pytransform3d")
    )


METHODS: dict[str, MethodSpec] = {}
"""Registered methods by name; iterate it (or :func:`method_names`) rather than hard-coding."""


def register_method(
    name: str,
    factory: MethodFactory,
    defaults: Mapping[str, Any] | None = None,
    description: str = "",
    overwrite: bool = False,
) -> MethodSpec:
    """Register ``factory`` under ``name``; returns its spec.

    Args:
        name: registry key (e.g. ``"my-method"``).
        factory: callable building an unfitted :class:`Method` from keyword parameters (a
            class works).
        defaults: parameters passed to ``factory`` unless overridden in :func:`make_method`.
        description: one line for listings.
        overwrite: replace an existing entry instead of raising.

    Raises:
        FwmgError: ``name`` is empty, already registered (without ``overwrite``), or
            ``factory`` is not callable.
    """
    if not isinstance(name, str) or not name:
        raise FwmgError(f"method name must be a non-empty string, got {name!r}.")
    if not callable(factory):
        raise FwmgError(f"factory for {name!r} must be callable, got {type(factory).__name__}.")
    if name in METHODS and not overwrite:
        raise FwmgError(
            f"method {name!r} is already registered; pass overwrite=True to replace it."
        )
    spec = MethodSpec(name, factory, dict(defaults or {}), description)
    METHODS[name] = spec
    return spec


def method_names() -> list[str]:
    """Registered method names, in registration order."""
    return list(METHODS)


def get_method_spec(name: str) -> MethodSpec:
    """The spec registered under ``name``; raises UnknownMethodError listing the valid names."""
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise UnknownMethodError(
            f"unknown method {name!r}; registered methods: {', '.join(method_names())}."
        ) from None


def make_method(name: str, **overrides: Any) -> Method:
    """Build the method registered as ``name`` with its defaults updated by ``overrides``."""
    return get_method_spec(name)(**overrides)


def method_settings(model: Any) -> dict[str, Any]:
    """JSON-safe settings a fitted method chose or was given, for result rows.

    ``model.settings()`` when the method has it (TP-GMM: the chosen ``n_components``, ``reg``
    and how they were set), else ``{}``.
    """
    settings = getattr(model, "settings", None)
    return dict(settings()) if callable(settings) else {}


register_method(
    "fwmg",
    _lazy("fwmg.generator", "FrameWeightedGenerator"),
    {"n_basis": 10, "spread": 5.0},
    "frame-weighted motion generation (the paper's method)",
)
register_method(
    "tpgmm",
    _lazy("fwmg.tpgmm", "TPGMM"),
    {"n_components": "auto", "reg": "auto"},
    "TP-GMM with GMR (Calinon 2016); K and reg chosen on the training demos "
    "(the paper's: n_components=6, reg=1e-6)",
)
register_method(
    "tpgmm-augmented",
    _lazy("fwmg.augment", "AugmentedTPGMM"),
    {"n_total": 9, "n_components": "auto", "reg": "auto"},
    "TP-GMM on the demos augmented to n_total by frame-weighted generation, K and reg "
    "chosen on the augmented set; pass situation_sampler(rng) -> [Frame, Frame]",
)
register_method(
    "fixed-f2-0",
    _lazy("fwmg.ablations", "FixedF2Generator"),
    {"value": 0.0},
    "ablation: f2 = 0, rigid with frame 1",
)
register_method(
    "fixed-f2-1",
    _lazy("fwmg.ablations", "FixedF2Generator"),
    {"value": 1.0},
    "ablation: f2 = 1, rigid with frame 2",
)
register_method(
    "linear-f2", _lazy("fwmg.ablations", "LinearF2Generator"), {}, "ablation: linear ramp f2 = d"
)
register_method(
    "switch-f2",
    _lazy("fwmg.ablations", "SwitchF2Generator"),
    {},
    "ablation: hard switch from frame 1 to frame 2 at the best d (object-centric replay)",
)
register_method(
    "fwmg-direct",
    _lazy("fwmg.direct", "DirectGenerator"),
    {"n_basis": 10, "spread": 5.0},
    "frame-weighted generation of the whole demo with its K frames (start, source, target), "
    "no segmentation; gripper from the reference demo (beyond the paper)",
)
if dmp_available():
    register_method(
        "dmp",
        _lazy("fwmg.dmp", "DMPMethod"),
        {},
        "Cartesian DMP (movement_primitives) from the new start to the new goal",
    )
