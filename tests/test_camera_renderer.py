"""Camera images: one renderer per image size, rebound to each new scene, bit-identical to a
renderer made for that scene."""

from __future__ import annotations

import copy

import gymnasium
import mujoco
import numpy as np
from numpy.typing import NDArray

import envs
from envs.camera_renderer import (
    FAST_PLANE_GRID_M,
    FAST_TESSELLATION,
    VIDEO_TESSELLATION,
    CameraRenderer,
    thread_camera_renderer,
)


def test_a_rebound_renderer_draws_what_a_fresh_one_draws() -> None:
    """Another task's scene (other bodies, the same assets): the renderer moves to it."""
    first = envs.make("flower_in_vase", envs.situation_set("flower_in_vase", "train")[0])
    second = envs.make("cup_pour", envs.situation_set("cup_pour", "train")[0])
    shared = CameraRenderer()
    shared.image(first.model, first.data, "front", (40, 56))
    rebound = shared.image(second.model, second.data, "front", (40, 56))
    fresh = CameraRenderer()
    made = fresh.image(second.model, second.data, "front", (40, 56))
    assert shared.renderers_made == 1 and fresh.renderers_made == 1
    assert rebound.shape == (40, 56, 3) and rebound.dtype == np.uint8
    np.testing.assert_array_equal(rebound, made)
    # The two scenes differ where the objects stand: the rebinding really moved.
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
    fine = _unshadowed_image(fine_model, scene.data, (84, 84))
    cameras.close()
    assert 0 < np.abs(coarse - fine).mean() < 1.0
    assert np.abs(coarse - fine).max() < 40


def _unshadowed_image(
    model: mujoco.MjModel, data: mujoco.MjData, size: tuple[int, int]
) -> NDArray[np.int64]:
    """The front camera's image from a renderer of ``model`` as it is (its own tessellation and
    floor grid), shadows and reflections off as in fast images."""
    renderer = mujoco.Renderer(model, height=size[0], width=size[1])
    renderer.update_scene(data, camera="front")
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    image = renderer.render().astype(np.int64)
    renderer.close()
    return image


def _quality(cameras: CameraRenderer, size: tuple[int, int]) -> tuple[int, int, int]:
    q = cameras._models[size][1].vis.quality
    return (q.numslices, q.numstacks, q.numquads)


def test_video_sized_images_have_finer_primitives_than_observations_and_look_the_same() -> None:
    scene = envs.make("flower_in_vase", envs.situation_set("flower_in_vase", "train")[0])
    cameras = CameraRenderer()
    video = cameras.image(scene.model, scene.data, "front", (240, 320)).astype(int)
    cameras.image(scene.model, scene.data, "front", (84, 84))
    cameras.image(scene.model, scene.data, "front", (241, 321))
    assert _quality(cameras, (84, 84)) == FAST_TESSELLATION
    assert _quality(cameras, (240, 320)) == VIDEO_TESSELLATION
    default = mujoco.MjModel.from_xml_string("<mujoco/>").vis.quality
    assert _quality(cameras, (241, 321)) == (default.numslices, default.numstacks, default.numquads)
    # MuJoCo's own primitives and floor grid, otherwise the same settings.
    fine_model = copy.copy(cameras._models[(241, 321)][1])
    fine_model.vis.global_.offheight, fine_model.vis.global_.offwidth = 240, 320
    reference = _unshadowed_image(fine_model, scene.data, (240, 320))
    cameras.close()
    difference = np.abs(video - reference)
    assert 0 < difference.mean() < 1.0
    assert (difference.max(axis=2) > 8).mean() < 0.02


def test_each_thread_and_each_forked_child_has_its_own_renderers() -> None:
    import multiprocessing
    import threading

    ours = thread_camera_renderer()
    ours.made_in_parent = True  # type: ignore[attr-defined]
    assert thread_camera_renderer() is ours
    assert thread_camera_renderer(fast=False) is not ours
    theirs: list[CameraRenderer] = []
    thread = threading.Thread(target=lambda: theirs.append(thread_camera_renderer()))
    thread.start()
    thread.join()
    assert theirs and theirs[0] is not ours
    with multiprocessing.get_context("fork").Pool(1) as pool:
        assert pool.apply(_child_has_a_new_renderer)
    del ours.made_in_parent  # type: ignore[attr-defined]


def _child_has_a_new_renderer() -> bool:
    return not hasattr(thread_camera_renderer(), "made_in_parent")


def test_a_scene_whose_floor_differs_gets_its_own_context() -> None:
    """The context holds each plane's grid: a scene with a smaller floor is not drawn with the
    last scene's."""
    scene = envs.make("flower_in_vase", envs.situation_set("flower_in_vase", "train")[0])
    small_floor = copy.copy(scene.model)
    floor = int(np.flatnonzero(small_floor.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)[0])
    small_floor.geom_size[floor, :2] = 0.7
    shared = CameraRenderer()
    shared.image(scene.model, scene.data, "front", (240, 320))
    drawn = shared.image(small_floor, scene.data, "front", (240, 320))
    fresh = CameraRenderer()
    expected = fresh.image(small_floor, scene.data, "front", (240, 320))
    assert shared.renderers_made == 2
    np.testing.assert_array_equal(drawn, expected)
    shared.close()
    fresh.close()
