"""The registry of methods by name: :class:`MethodSpec` (a factory with default parameters),
:func:`register_method` and fwmg's built-in methods, registered here on import (their modules
are imported only when a method is built, :class:`LazyFactory`)."""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from fwmg.errors import FwmgError

if TYPE_CHECKING:  # the protocol needs numpy and scipy; listing the methods needs neither
    from fwmg.method_protocol import Method

MethodFactory = Callable[..., "Method"]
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


@dataclass(frozen=True)
class LazyFactory:
    """Factory importing ``module.class_name`` on first call (keeps ``import fwmg`` light)."""

    module: str
    class_name: str

    @property
    def import_path(self) -> str:
        return f"{self.module}:{self.class_name}"

    def __call__(self, **params: Any) -> Method:
        cls = getattr(importlib.import_module(self.module), self.class_name)
        return cls(**params)


def _lazy(module: str, class_name: str) -> MethodFactory:
    return LazyFactory(module, class_name)


def dmp_available() -> bool:
    """Whether the optional ``movement_primitives`` (``dmp`` extra) can be found."""
    return all(
        importlib.util.find_spec(m) is not None for m in ("movement_primitives", "pytransform3d")
    )


OPTIONAL_METHODS: dict[str, str] = {"dmp": "dmp"}
"""Methods registered only when their optional extra is installed: name -> the extra."""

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


register_method(
    "fwmg",
    _lazy("fwmg.generator", "FrameWeightedGenerator"),
    {"n_basis": 10, "spread": 5.0},
    "frame-weighted motion generation (the paper's method)",
)
register_method(
    "tpgmm",
    _lazy("fwmg.baselines.tpgmm", "TPGMM"),
    {"n_components": "auto", "reg": "auto"},
    "TP-GMM with GMR (Calinon 2016); K and reg chosen on the training demos "
    "(the paper's: n_components=6, reg=1e-6)",
)
register_method(
    "tpgmm-augmented",
    _lazy("fwmg.baselines.augment", "AugmentedTPGMM"),
    {"n_total": 9, "n_components": "auto", "reg": "auto"},
    "TP-GMM on the demos augmented to n_total by frame-weighted generation, K and reg "
    "chosen on the augmented set; pass situation_sampler(rng) -> [Frame, Frame]",
)
register_method(
    "fixed-f2-0",
    _lazy("fwmg.baselines.ablations", "FixedF2Generator"),
    {"value": 0.0},
    "ablation: f2 = 0, rigid with frame 1",
)
register_method(
    "fixed-f2-1",
    _lazy("fwmg.baselines.ablations", "FixedF2Generator"),
    {"value": 1.0},
    "ablation: f2 = 1, rigid with frame 2",
)
register_method(
    "linear-f2",
    _lazy("fwmg.baselines.ablations", "LinearF2Generator"),
    {},
    "ablation: linear ramp f2 = d",
)
register_method(
    "switch-f2",
    _lazy("fwmg.baselines.ablations", "SwitchF2Generator"),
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
        _lazy("fwmg.baselines.dmp", "DMPMethod"),
        {},
        "Cartesian DMP (movement_primitives) from the new start to the new goal",
    )
