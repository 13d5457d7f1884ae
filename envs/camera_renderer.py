"""Camera images of a changing scene from one ``mujoco.Renderer`` per image size.

A Gymnasium env builds a new ``MjModel`` at every reset to a new situation (the objects' poses
are part of the scene), but every situation of a task has the same meshes, textures and lights.
Making a renderer costs seconds on software EGL (the GL context, the offscreen buffers, the
shadow map), so :class:`CameraRenderer` makes one per image size, once, and rebinds it to each
new model (a new ``MjvScene``, the same GL context and uploaded assets). Images are rendered
``fast``: no shadows, reflections or multisampling (about 10x cheaper on software EGL, the same
trade ``envs.render.render_trial`` makes for videos), and images of up to :data:`VIDEO_IMAGE_PX` a
side with coarser primitives: the scene is made of capsules, boxes and cylinders, whose
triangles, not pixels, are what software EGL spends its time on at these sizes, and the floor's
grid of quads is coarser (:data:`FAST_PLANE_GRID_M`). Observation-sized images (at most
:data:`SMALL_IMAGE_PX`) get the coarsest primitives (:data:`FAST_TESSELLATION`), video-sized ones
(the paper's 320x240 example videos) a finer step (:data:`VIDEO_TESSELLATION`); larger images
keep MuJoCo's own.
"""

from __future__ import annotations

import copy
import os
import threading

import mujoco
import numpy as np
from numpy.typing import NDArray

FAST_TESSELLATION = (6, 3, 1)
"""``vis.quality`` (numslices, numstacks, numquads) of fast observation-sized images (MuJoCo's
default: 28, 16, 4): 16x fewer triangles; at 84x84 the mean difference is 4 grey levels, along
curved edges (a 6-sided capsule is about 3 pixels a side there)."""

FAST_PLANE_GRID_M = 0.25
"""Grid spacing, m, of planes in fast observation-sized images. MuJoCo draws a plane as a grid of
quads ``size[2]`` apart (for per-vertex lighting); the floor's 5 cm make 14,400 quads, half the
cost of an 84x84 image on software EGL. At 25 cm (576 quads) the mean difference is 0.15 grey
levels at 84x84 (the floor's lighting, `benchmarks/bench_speed.py` times it)."""

SMALL_IMAGE_PX = 128
"""Largest side, px, of an image rendered with :data:`FAST_TESSELLATION`."""

VIDEO_TESSELLATION = (16, 8, 4)
"""``vis.quality`` (numslices, numstacks, numquads) of fast images larger than
:data:`SMALL_IMAGE_PX` and at most :data:`VIDEO_IMAGE_PX` a side: 3.5x fewer triangles than
MuJoCo's default; with :data:`FAST_PLANE_GRID_M` a 320x240 frame of a task scene costs half
(12.9 -> 6.6 ms on software EGL here), and differs by 0.4 grey levels on average (0.7 % of its
pixels by more than 8), along curved silhouettes and on the floor."""

VIDEO_IMAGE_PX = 320
"""Largest side, px, of an image rendered with coarser primitives (larger ones, e.g. a 640x480
``render()``, keep MuJoCo's tessellation and the floor's grid)."""


def ensure_headless_gl() -> None:
    """Use EGL when mujoco was imported before ``MUJOCO_GL`` was set and there is no display."""
    if os.environ.get("DISPLAY"):
        return
    from mujoco.rendering.classic import gl_context

    if getattr(gl_context, "_MUJOCO_GL", "egl") in (
        "",
        "glfw",
        "enable",
        "enabled",
        "on",
        "true",
        "1",
    ):
        from mujoco.egl import GLContext

        gl_context.GLContext = GLContext


def _render_model(model: mujoco.MjModel, size: tuple[int, int], fast: bool) -> mujoco.MjModel:
    """A copy of ``model`` with the visual settings of the images (the physics model keeps its
    own): an offscreen buffer of the image size, and the fast quality settings."""
    render_model = copy.copy(model)
    render_model.vis.global_.offheight = max(size[0], 1)
    render_model.vis.global_.offwidth = max(size[1], 1)
    if fast:
        quality = render_model.vis.quality
        quality.offsamples = 0
        quality.shadowsize = 0
        if max(size) <= VIDEO_IMAGE_PX:
            small = max(size) <= SMALL_IMAGE_PX
            tessellation = FAST_TESSELLATION if small else VIDEO_TESSELLATION
            quality.numslices, quality.numstacks, quality.numquads = tessellation
            planes = render_model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
            grid = render_model.geom_size[planes, 2]
            render_model.geom_size[planes, 2] = np.maximum(grid, FAST_PLANE_GRID_M)
    return render_model


_ASSET_PREFIXES = ("tex_", "mat_", "mesh_", "hfield_", "skin_")
"""Model arrays that ``mjr_makeContext`` uploads or draws from (textures, materials, meshes,
height fields, skins)."""


def _assets(model: mujoco.MjModel) -> tuple[bytes, ...]:
    """What a GL context holds of a model; two models with equal assets can share a renderer.

    Every texture, material, mesh, height-field and skin array; the planes' geoms (the context
    holds each plane's grid, made from its size); the visual settings and the model's extent
    (``stat.extent`` sets the fog, the shadow clip and an infinite plane's extent; the other
    statistics are the physics')."""
    names = sorted(n for n in dir(model) if n.startswith(_ASSET_PREFIXES))
    planes = np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
    arrays = [getattr(model, n) for n in names]
    arrays += [planes, model.geom_size[planes], model.geom_matid[planes]]
    settings = f"{model.vis}|{model.stat.extent!r}".encode()
    return (*(np.ascontiguousarray(a).tobytes() for a in arrays), settings)


class _ReboundRenderer(mujoco.Renderer):
    """A ``mujoco.Renderer`` that can move to another model with the same assets."""

    def rebind(self, model: mujoco.MjModel) -> None:
        # The renderer's model and scene are the only model-bound state besides the GL context
        # (built from the assets, which are equal): test_camera_renderer checks the images are
        # bit-identical to a fresh renderer's.
        self._model = model
        self._scene = mujoco.MjvScene(model=model, maxgeom=self.scene.maxgeom)


class CameraRenderer:
    """RGB images of named cameras; one renderer per image size, reused across models.

    Args:
        fast: no shadows, reflections or multisampling, coarser primitives (see the module).
    """

    def __init__(self, fast: bool = True) -> None:
        self.fast = fast
        self._renderers: dict[tuple[int, int], _ReboundRenderer] = {}
        self._assets: dict[tuple[int, int], tuple[bytes, ...]] = {}
        self._models: dict[tuple[int, int], tuple[mujoco.MjModel, mujoco.MjModel]] = {}
        self.renderers_made = 0
        """How many renderers this object has made (one per image size unless assets change)."""

    def image(
        self, model: mujoco.MjModel, data: mujoco.MjData, camera: str, size: tuple[int, int]
    ) -> NDArray[np.uint8]:
        """(H, W, 3) uint8 image of ``camera`` in ``data`` (of ``model``); ``size`` is (H, W)."""
        renderer = self._renderer(model, size)
        renderer.update_scene(data, camera=camera)
        if self.fast:
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        return np.asarray(renderer.render(), dtype=np.uint8)

    def bound(self, model: mujoco.MjModel, size: tuple[int, int]) -> mujoco.Renderer:
        """The renderer of images of ``size`` (H, W), bound to ``model``; the caller updates its
        scene (``update_scene(data, camera)``, with ``fast``: shadows and reflections off) and
        renders."""
        return self._renderer(model, size)

    def _renderer(self, model: mujoco.MjModel, size: tuple[int, int]) -> _ReboundRenderer:
        bound = self._models.get(size)
        if bound is not None and bound[0] is model:
            return self._renderers[size]
        render_model = _render_model(model, size, self.fast)
        assets = _assets(render_model)
        renderer = self._renderers.get(size)
        if renderer is not None and self._assets[size] == assets:
            renderer.rebind(render_model)
        else:
            if renderer is not None:
                renderer.close()
            ensure_headless_gl()
            renderer = _ReboundRenderer(render_model, height=size[0], width=size[1])
            self._renderers[size] = renderer
            self._assets[size] = assets
            self.renderers_made += 1
        self._models[size] = (model, render_model)
        return renderer

    def close(self) -> None:
        """Free every renderer (and its GL context)."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self._assets.clear()
        self._models.clear()


_THREAD = threading.local()


_INHERITED: list[threading.local] = []
"""The parent's renderers in a forked child: kept, neither used nor freed (freeing a GL context
made in the parent would call EGL on it)."""


def _forget_in_child() -> None:
    # A forked child cannot use its parent's GL contexts: it makes its own.
    global _THREAD
    _INHERITED.append(_THREAD)
    _THREAD = threading.local()


os.register_at_fork(after_in_child=_forget_in_child)


def thread_camera_renderer(fast: bool = True) -> CameraRenderer:
    """This thread's :class:`CameraRenderer` (``fast`` or not), made on first use and kept:
    e.g. every video a pool worker films reuses one GL context per image size (a context costs
    about 0.5 s on software EGL, its first frame included). A GL context is current in one
    thread at a time, so each thread has its own; a forked child starts with none (though
    software EGL cannot render in a child forked after its parent rendered at all, which is why
    fwmg's pools spawn their workers)."""
    renderers: dict[bool, CameraRenderer] | None = getattr(_THREAD, "renderers", None)
    if renderers is None:
        renderers = _THREAD.renderers = {}
    if fast not in renderers:
        renderers[fast] = CameraRenderer(fast)
    return renderers[fast]
