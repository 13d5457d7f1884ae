"""MuJoCo's builtin textures, generated once per process and handed to each scene as pixels.

The compiler generates a builtin texture (a gradient, a checker) texel by texel every time a
spec is compiled. The scene's 512 x 3072 gradient skybox took about 18 of the 24 ms that a
task scene's compile took (measured here). A scene is compiled for every trial and every
checked situation, and none of these renders. :func:`add_builtin_texture`
asks the compiler for the texture's pixels once per process, with the same parameters: it
compiles a spec that holds only that texture. Every later spec gets those pixels as the
texture's data. The compiled models are the same to the byte (``tests/test_textures.py``
compares the models' MJB files). Only the time spent making the pixels goes away. Each spec
then holds the pixels (4.7 MB for the skybox, so a live ``TaskEnv`` takes about 4 MB more).

A spec that holds pixels cannot be written out as XML: ``MjSpec.to_xml`` refuses it with "no
support for buffer textures". Nothing in fwmg writes a scene's XML. To keep a compiled scene,
use ``mujoco.mj_saveModel`` (MJB).
"""

from __future__ import annotations

import functools
from typing import Any

import mujoco


def _frozen(value: Any) -> Any:
    """A hashable form of a texture setting that ``add_texture`` takes as it is (sequences as
    tuples of floats)."""
    return tuple(float(v) for v in value) if isinstance(value, (list, tuple)) else value


def builtin_pixels(**params: Any) -> tuple[int, int, int, bytes]:
    """(width, height, channels, pixels) that MuJoCo's compiler makes for the builtin texture
    ``spec.add_texture(**params)`` (``params`` without ``name``), made once per process."""
    return _pixels(tuple(sorted((name, _frozen(value)) for name, value in params.items())))


@functools.cache
def _pixels(params: tuple[tuple[str, Any], ...]) -> tuple[int, int, int, bytes]:
    alone = mujoco.MjSpec()
    alone.add_texture(name="texture", **dict(params))
    model = alone.compile()
    return (
        int(model.tex_width[0]),
        int(model.tex_height[0]),
        int(model.tex_nchannel[0]),
        bytes(model.tex_data),
    )


GENERATOR_SETTINGS = frozenset(
    ("builtin", "rgb1", "rgb2", "mark", "markrgb", "random", "width", "height", "nchannel")
)
"""What only generates a builtin texture's pixels; every other setting (``type``,
``colorspace``, ...) is the texture's own and is given to it as well."""


def add_builtin_texture(spec: mujoco.MjSpec, name: str, **params: Any) -> mujoco.MjsTexture:
    """``spec.add_texture(name=name, **params)`` for a builtin texture (``params`` holds its
    ``type``, ``builtin`` and generator settings), given to the spec as the pixels
    :func:`builtin_pixels` made: the same compiled texture, without generating it again."""
    width, height, channels, pixels = builtin_pixels(**params)
    own = {k: v for k, v in params.items() if k not in GENERATOR_SETTINGS}
    texture = spec.add_texture(name=name, width=width, height=height, nchannel=channels, **own)
    texture.data = pixels
    return texture
