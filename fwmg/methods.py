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

Two more ways reach a method without registering it in the same process, so that a command
line and the worker processes it spawns find it too:

- an import path ``"package.module:ClassName"`` as the name (:func:`load_method_path`): the
  module is imported on first use, in whichever process builds the method;
- an entry point of the group :data:`PLUGIN_GROUP` (``fwmg.methods``) in an installed
  package's metadata, e.g. in its ``pyproject.toml``::

      [project.entry-points."fwmg.methods"]
      replay = "my_package.replay:Replay"

  whose name then appears in :func:`method_names` next to the built-in ones.

:func:`method_origin` says where a method comes from (import path, distribution version), for
result rows and model files.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from fwmg.errors import (
    FitError,
    FwmgError,
    InvalidDemonstrationError,
    MethodImportError,
    UnknownMethodError,
)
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


@runtime_checkable
class ReferenceMethod(Protocol):
    """A method that transforms one of its training demos (the frame-weighted family): the
    candidate references can be ranked, and ``generate`` takes the one to use.

    :class:`fwmg.Segmented` passes a per-segment reference only to methods of this protocol.
    """

    def fit(self, demos: Sequence[Demonstration]) -> Self: ...

    def reference_distances(self, frames: Sequence[Frame]) -> np.ndarray:
        """A distance (M,) from ``frames`` to each training demo's situation (nearer first)."""
        ...

    def select_reference(self, frames: Sequence[Frame]) -> int:
        """The index of the demo ``generate`` uses by default for ``frames``."""
        ...

    def generate(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        reference: int | None = None,
    ) -> Trajectory:
        """The motion for ``frames`` from demo ``reference`` (None: :meth:`select_reference`)."""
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


PLUGIN_GROUP = "fwmg.methods"
"""Entry-point group of methods in installed packages (name -> ``module:Class``)."""

_LOADED: dict[str, MethodSpec] = {}
"""Specs of import paths and entry points already loaded in this process."""


def is_import_path(name: str) -> bool:
    """Whether ``name`` is an import path ``package.module:ClassName`` rather than a name."""
    return ":" in name


def plugin_entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """The installed packages' :data:`PLUGIN_GROUP` entry points by name, sorted by name;
    names that a built-in method already has are left out (the built-in one wins)."""
    found = importlib.metadata.entry_points(group=PLUGIN_GROUP)
    return {ep.name: ep for ep in sorted(found, key=lambda e: e.name) if ep.name not in METHODS}


def method_names() -> list[str]:
    """Method names: the registered ones in registration order, then the installed packages'
    entry points (:data:`PLUGIN_GROUP`) by name."""
    return [*METHODS, *plugin_entry_points()]


def _first_line(obj: Any) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _spec_of(name: str, target: Any, where: str) -> MethodSpec:
    """A MethodSpec for ``target`` (a MethodSpec, or a factory such as a class) loaded from
    ``where``; a class must have ``fit`` and ``generate``."""
    if isinstance(target, MethodSpec):
        return MethodSpec(name, target.factory, target.defaults, target.description)
    if not callable(target):
        raise MethodImportError(
            f"{where} is a {type(target).__name__}, not a method class or factory; give a "
            "class with fit(demos) and generate(frames, rng=None)."
        )
    if inspect.isclass(target):
        missing = [m for m in ("fit", "generate") if not callable(getattr(target, m, None))]
        if missing:
            raise MethodImportError(
                f"{where}: class {target.__name__} has no {' and no '.join(missing)} method; a "
                "method needs fit(demos) -> self and generate(frames, rng=None) -> Trajectory."
            )
    return MethodSpec(name, target, {}, _first_line(target))


def _method_classes_text(module: Any) -> str:
    names = sorted(
        n
        for n, v in vars(module).items()
        if inspect.isclass(v)
        and not n.startswith("_")
        and isinstance(v, type)
        and callable(getattr(v, "fit", None))
        and callable(getattr(v, "generate", None))
    )
    if not names:
        return "it has no class with fit and generate"
    return f"classes with fit and generate there: {', '.join(names)}"


def load_method_path(path: str) -> MethodSpec:
    """The method at import path ``"package.module:ClassName"`` (attribute may be dotted).

    Imports the module on first use in this process and caches the spec. The object may be a
    class with ``fit`` and ``generate``, any factory returning a method, or a
    :class:`MethodSpec`.

    Raises:
        MethodImportError: malformed path, the module cannot be imported, it has no such
            attribute, or the attribute is not a method.
    """
    if path in _LOADED:
        return _LOADED[path]
    module_name, _, attr = path.partition(":")
    if not module_name or not attr or ":" in attr:
        raise MethodImportError(
            f"method import path {path!r} is malformed; write package.module:ClassName."
        )
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise MethodImportError(
            f"method {path!r}: cannot import module {module_name!r} ({type(exc).__name__}: "
            f"{exc}); it must be installed or on PYTHONPATH (also where the workers run)."
        ) from None
    target: Any = module
    for part in attr.split("."):
        try:
            target = getattr(target, part)
        except AttributeError:
            raise MethodImportError(
                f"method {path!r}: module {module_name!r} has no attribute {attr!r}; "
                f"{_method_classes_text(module)}."
            ) from None
    spec = _spec_of(path, target, f"method {path!r}")
    _LOADED[path] = spec
    return spec


def _load_entry_point(ep: importlib.metadata.EntryPoint) -> MethodSpec:
    if ep.name in _LOADED:
        return _LOADED[ep.name]
    where = f"method {ep.name!r} (entry point {ep.value!r} of {PLUGIN_GROUP!r})"
    try:
        target = ep.load()
    except (ImportError, AttributeError) as exc:
        raise MethodImportError(f"{where} cannot be loaded: {type(exc).__name__}: {exc}.") from None
    spec = _spec_of(ep.name, target, where)
    _LOADED[ep.name] = spec
    return spec


def get_method_spec(name: str) -> MethodSpec:
    """The spec of ``name``: a registered name, an installed entry point, or an import path.

    Raises:
        UnknownMethodError: ``name`` is none of these; the message lists the valid names.
        MethodImportError: an import path or entry point that cannot be loaded.
    """
    if isinstance(name, str) and name in METHODS:
        return METHODS[name]
    if isinstance(name, str) and is_import_path(name):
        return load_method_path(name)
    plugins = plugin_entry_points() if isinstance(name, str) else {}
    if name in plugins:
        return _load_entry_point(plugins[name])
    raise UnknownMethodError(
        f"unknown method {name!r}; valid methods are {', '.join(method_names())}, or an import "
        "path package.module:ClassName of your own."
    )


def make_method(name: str, **overrides: Any) -> Method:
    """Build the method ``name`` (see :func:`get_method_spec`) with its defaults updated by
    ``overrides``."""
    return get_method_spec(name)(**overrides)


@dataclass(frozen=True)
class MethodOrigin:
    """Where a method's code comes from, recorded with results so they can be traced.

    Attributes:
        import_path: ``module:qualname`` of its factory.
        distribution: the installed distribution that holds the module ("" if none).
        version: that distribution's version, else the module's ``__version__`` ("" if none).
        code_sha256: digest of the factory's module source, so that editing a method of your
            own changes the identity of its trials ("" when the source cannot be read).
    """

    import_path: str
    distribution: str
    version: str
    code_sha256: str

    def to_dict(self) -> dict[str, str]:
        return {
            "import_path": self.import_path,
            "distribution": self.distribution,
            "version": self.version,
            "code_sha256": self.code_sha256,
        }


@functools.cache
def method_origin(name: str) -> MethodOrigin:
    """The :class:`MethodOrigin` of method ``name`` (cached per process)."""
    factory = get_method_spec(name).factory
    if isinstance(factory, LazyFactory):
        module_name, import_path = factory.module, factory.import_path
    else:
        module_name = factory.__module__
        import_path = f"{module_name}:{getattr(factory, '__qualname__', type(factory).__name__)}"
    top = module_name.split(".")[0]
    dists = importlib.metadata.packages_distributions().get(top, [])
    distribution, version = (dists[0], "") if dists else ("", "")
    if distribution:
        try:
            version = importlib.metadata.version(distribution)
        except importlib.metadata.PackageNotFoundError:
            version = ""
    module = importlib.import_module(module_name)
    version = version or str(getattr(module, "__version__", ""))
    try:
        code = hashlib.sha256(inspect.getsource(module).encode()).hexdigest()
    except (OSError, TypeError):
        code = ""
    return MethodOrigin(import_path, distribution, version, code)


def is_builtin_method(name: str) -> bool:
    """Whether ``name`` is one of fwmg's own methods (whose code the code revision covers)."""
    factory = METHODS[name].factory if name in METHODS else None
    return isinstance(factory, LazyFactory) and factory.module.startswith("fwmg.")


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
