"""Methods by any name: the registry's, an import path ``package.module:ClassName`` or an
installed package's entry point (:data:`PLUGIN_GROUP`); building them (:func:`make_method`)
and where their code comes from (:func:`method_origin`)."""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.metadata
import inspect
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fwmg.errors import MethodImportError, UnknownMethodError
from fwmg.method_registry import METHODS, OPTIONAL_METHODS, LazyFactory, MethodSpec

if TYPE_CHECKING:  # the protocol needs numpy and scipy; listing the methods needs neither
    from fwmg.method_protocol import Method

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
    if name in OPTIONAL_METHODS:
        extra = OPTIONAL_METHODS[name]
        raise UnknownMethodError(
            f"method {name!r} needs the optional {extra!r} extra, which is not installed here: "
            f"pip install 'fwmg[{extra}]' (or pip install -e '.[{extra}]' in a checkout)."
        )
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


@functools.lru_cache(maxsize=4)
def _packages_distributions(path: tuple[tuple[str, int], ...]) -> Mapping[str, list[str]]:
    """``importlib.metadata.packages_distributions()`` for the import path ``path`` (it reads
    every installed distribution's file list: about 0.3 s here, once per state of the path,
    not once per method)."""
    del path  # the cache key: another path, or a package installed since, finds others
    return importlib.metadata.packages_distributions()


def _import_path_state() -> tuple[tuple[str, int], ...]:
    """``sys.path`` with each folder's modification time: installing a distribution adds its
    ``.dist-info`` folder (or a ``.pth`` file) to one of them, as ``importlib.metadata``'s own
    cache of folder listings notices."""
    state = []
    for entry in sys.path:
        try:
            state.append((entry, os.stat(entry or ".").st_mtime_ns))
        except OSError:
            state.append((entry, -1))
    return tuple(state)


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
    dists = _packages_distributions(_import_path_state()).get(top, [])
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
