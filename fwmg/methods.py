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

The protocols are :mod:`fwmg.method_protocol`, the registry and the built-in methods
:mod:`fwmg.method_registry`, and the lookup of any name (import paths, entry points, origins)
:mod:`fwmg.method_plugins`; this module re-exports them.
"""

from __future__ import annotations

from fwmg.method_plugins import (
    PLUGIN_GROUP,
    MethodOrigin,
    get_method_spec,
    is_builtin_method,
    is_import_path,
    load_method_path,
    make_method,
    method_names,
    method_origin,
    plugin_entry_points,
)
from fwmg.method_protocol import Method, ReferenceMethod, check_demonstrations, method_settings
from fwmg.method_registry import (
    METHODS,
    LazyFactory,
    MethodFactory,
    MethodSpec,
    dmp_available,
    register_method,
)

__all__ = [
    "METHODS",
    "PLUGIN_GROUP",
    "LazyFactory",
    "Method",
    "MethodFactory",
    "MethodOrigin",
    "MethodSpec",
    "ReferenceMethod",
    "check_demonstrations",
    "dmp_available",
    "get_method_spec",
    "is_builtin_method",
    "is_import_path",
    "load_method_path",
    "make_method",
    "method_names",
    "method_origin",
    "method_settings",
    "plugin_entry_points",
    "register_method",
]
