"""Camera images: one renderer per image size, rebound to each new scene, bit-identical to a
renderer made for that scene."""

from __future__ import annotations

import copy

import gymnasium
import mujoco
import numpy as np

import envs
from envs.camera_renderer import FAST_PLANE_GRID_M, CameraRenderer


def test_a_rebound_renderer_draws_what_a_fresh_one_draws() -> None:
    train = envs.situation_set("flower_in_vase", "train")
    first, second = (envs.make("flower_in_vase", s) for s in train[:2])
    shared = CameraRenderer()
    shared.image(first.model, first.data, "front", (40, 56))
    rebound = shared.image(second.model, second.data, "front", (40, 56))
    fresh = CameraRenderer()
    made = fresh.image(second.model, second.data, "front", (40, 56))
    assert shared.renderers_made == 1 and fresh.renderers_made == 1
    assert rebound.shape == (40, 56, 3) and rebound.dtype == np.uint8
    np.testing.assert_array_equal(rebound, made)
    # The two situations differ where the objects stand: the rebinding really moved.
    before = shared.image(first.model, first.data, "front", (40, 56))
    assert np.abs(before.astype(int) - rebound).sum() > 0
    shared.close()
    fresh.close()


def test_the_env_makes_one_renderer_per_size_over_resets_and_render() -> None:
    env = gymnasium.make(
        "fwmg/FlowerInVase-v0",
        render_mode="rgb_array",
        obs_cameras=("front", "top"),
        image_size=(24, 32),
        render_size=(24, 32),
    ).unwrapped
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        assert obs["image_front"].shape == obs["image_top"].shape == (24, 32, 3)
        env.step(np.concatenate([obs["tcp_pos"], obs["tcp_quat"], [1.0]]))
        frame = env.render()
        assert frame is not None and frame.shape == (24, 32, 3)
    assert env._cameras.renderers_made == 1
    env.close()


def test_fast_small_images_draw_the_floor_on_a_coarser_grid_that_looks_the_same() -> None:
    scene = envs.make("flower_in_vase", envs.situation_set("flower_in_vase", "train")[0])
    floor = int(np.flatnonzero(scene.model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)[0])
    spacing = float(scene.model.geom_size[floor, 2])
    assert spacing < FAST_PLANE_GRID_M
    cameras = CameraRenderer()
    coarse = cameras.image(scene.model, scene.data, "front", (84, 84)).astype(int)
    drawn = cameras._models[(84, 84)][1]  # the renderer's copy of the model
    assert drawn.geom_size[floor, 2] == FAST_PLANE_GRID_M
    assert scene.model.geom_size[floor, 2] == spacing  # the physics model keeps its own
    # The same image with the floor's own grid: the difference is the floor's lighting only.
    fine_model = copy.copy(drawn)
    fine_model.geom_size[floor, 2] = spacing
    renderer = mujoco.Renderer(fine_model, height=84, width=84)
    renderer.update_scene(scene.data, camera="front")
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    fine = renderer.render().astype(int)
    renderer.close()
    cameras.close()
    assert 0 < np.abs(coarse - fine).mean() < 1.0
    assert np.abs(coarse - fine).max() < 40
