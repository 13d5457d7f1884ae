"""The scene's builtin textures made once per process (envs.sim.textures) and the scene spec
composed once per timestep (envs.sim.scene.build_scene_spec): the same compiled models, to the
byte, as when the compiler generates the textures and the spec is composed for every scene."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import envs
from envs.sim import scene
from envs.sim.textures import add_builtin_texture, builtin_pixels

SKYBOX = {
    "type": mujoco.mjtTexture.mjTEXTURE_SKYBOX,
    "builtin": mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
    "rgb1": [0.3, 0.5, 0.7],
    "rgb2": [0.0, 0.0, 0.0],
    "width": 64,
    "height": 384,
}


def _mjb(model: mujoco.MjModel) -> bytes:
    """``model`` as MuJoCo writes it to an MJB file: every array, the names, and the option,
    visual and statistic structs."""
    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer.tobytes()


def test_a_texture_given_as_its_pixels_compiles_as_the_builtin_one() -> None:
    builtin, given = mujoco.MjSpec(), mujoco.MjSpec()
    builtin.add_texture(name="sky", **SKYBOX)
    add_builtin_texture(given, "sky", **SKYBOX)
    a, b = builtin.compile(), given.compile()
    assert a.ntex == b.ntex == 1 and a.tex_data.size == 64 * 384 * 3
    assert _mjb(a) == _mjb(b)


def test_the_textures_own_settings_are_kept() -> None:
    settings = {**SKYBOX, "colorspace": mujoco.mjtColorSpace.mjCOLORSPACE_SRGB}
    builtin, given = mujoco.MjSpec(), mujoco.MjSpec()
    builtin.add_texture(name="sky", **settings)
    add_builtin_texture(given, "sky", **settings)
    a, b = builtin.compile(), given.compile()
    assert a.tex_colorspace[0] == b.tex_colorspace[0] == mujoco.mjtColorSpace.mjCOLORSPACE_SRGB
    assert _mjb(a) == _mjb(b)


def test_the_pixels_are_made_once_per_parameters() -> None:
    first = builtin_pixels(**SKYBOX)
    assert builtin_pixels(**SKYBOX) is first
    other = builtin_pixels(**{**SKYBOX, "rgb1": [0.3, 0.5, 0.8]})
    assert other is not first and other[3] != first[3]


@pytest.mark.parametrize("task", envs.task_names())
def test_task_scenes_compile_to_the_same_model_as_composed_from_scratch(
    task: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    situation = envs.situation_set(task, "random20")[0]
    now = envs.make(task, situation)
    # The scene as it was composed before: every spec from scratch, the textures generated
    # by the compiler.
    monkeypatch.setattr(scene, "build_scene_spec", scene._scene_spec.__wrapped__)
    monkeypatch.setattr(
        scene,
        "add_builtin_texture",
        lambda spec, name, **params: spec.add_texture(name=name, **params),
    )
    before = envs.make(task, situation)
    assert _mjb(now.model) == _mjb(before.model)
    assert now.model.vis.global_.offwidth == before.model.vis.global_.offwidth == 1280
    for _ in range(100):
        mujoco.mj_step(now.model, now.data)
        mujoco.mj_step(before.model, before.data)
    assert now.data.qpos.tobytes() == before.data.qpos.tobytes()


def test_each_scene_spec_is_its_own_copy() -> None:
    a = scene.build_scene_spec(0.002)
    a.worldbody.add_body(name="extra")
    a.option.timestep = 0.01
    b = scene.build_scene_spec(0.002)
    assert b.body("extra") is None and b.option.timestep == 0.002
    assert scene.build_scene_spec(0.004).option.timestep == 0.004
