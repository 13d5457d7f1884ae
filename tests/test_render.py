"""Rendering writes a playable MP4 and PNG key frames that are real images (headless EGL)."""

from __future__ import annotations

import imageio.v2 as imageio
import imageio_ffmpeg
import numpy as np
import pytest

import envs


@pytest.mark.slow
def test_render_trial_writes_mp4_and_key_frames(tmp_path) -> None:
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    pg, qg = env.grasp_pose()
    plan = envs.Plan(
        np.array([p0, 0.5 * (p0 + pg)]), np.array([q0, qg]), np.zeros(2), time=np.array([0.0, 1.0])
    )
    config = envs.TrialConfig(settle_s=0.2)
    result = envs.render_trial(
        task,
        situation,
        plan,
        tmp_path,
        name="clip",
        fps=10,
        width=160,
        height=120,
        config=config,
        n_key_frames=3,
    )
    assert result.video.is_file() and result.video.stat().st_size > 1000
    assert result.n_frames >= 10
    reader = imageio_ffmpeg.read_frames(str(result.video))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 120)
    assert sum(1 for _ in reader) == result.n_frames
    # t = 0, one frame mid-plan, the end; for both default cameras.
    assert len(result.key_frames) == 3 * len(envs.render.DEFAULT_CAMERAS)
    for path in result.key_frames:
        image = imageio.imread(path)
        assert image.shape == (120, 160, 3)
        assert image.reshape(-1, 3).std(axis=0).max() > 5.0, path
    assert not list(tmp_path.glob(".*tmp*"))


def _short_plan(env: envs.TaskEnv) -> envs.Plan:
    p0, q0 = env.tcp_pose()
    pg, qg = env.grasp_pose()
    return envs.Plan(
        np.array([p0, 0.5 * (p0 + pg)]), np.array([q0, qg]), np.zeros(2), time=np.array([0.0, 0.5])
    )


@pytest.mark.slow
def test_trials_filmed_in_one_thread_share_one_renderer_and_film_what_a_fresh_one_does(
    tmp_path,
) -> None:
    """The second trial filmed in a thread reuses its GL context (rebound to the new scene), and
    its frames are the ones a thread filming it first makes."""
    import threading

    from envs.camera_renderer import thread_camera_renderer

    config = envs.TrialConfig(settle_s=0.1)
    options = {"fps": 10, "width": 64, "height": 48, "config": config, "n_key_frames": 2}

    def film(task: str, name: str) -> envs.RenderResult:
        situation = envs.situation_set(task, "train")[0]
        plan = _short_plan(envs.make(task, situation))
        return envs.render_trial(task, situation, plan, tmp_path, name=name, **options)

    film("flower_in_vase", "first")
    made = thread_camera_renderer().renderers_made
    after = film("cup_pour", "second")  # another scene, the same assets
    assert thread_camera_renderer().renderers_made == made  # no new GL context
    fresh: list[envs.RenderResult] = []
    other = threading.Thread(target=lambda: fresh.append(film("cup_pour", "fresh")))
    other.start()
    other.join()
    assert fresh and after.n_frames == fresh[0].n_frames
    for ours, theirs in zip(after.key_frames, fresh[0].key_frames, strict=True):
        np.testing.assert_array_equal(imageio.imread(ours), imageio.imread(theirs))
    frames = [list(imageio_ffmpeg.read_frames(str(r.video)))[1:] for r in (after, fresh[0])]
    assert frames[0] == frames[1]


def test_unknown_camera_is_reported(tmp_path) -> None:
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    p = np.tile([0.3, 0.0, 0.5], (2, 1))
    plan = envs.Plan(p, np.tile([0.0, 1.0, 0.0, 0.0], (2, 1)), np.zeros(2))
    with pytest.raises(ValueError, match="the scene has"):
        envs.render_trial(task, situation, plan, tmp_path, cameras=("nope",))


def test_the_planned_path_is_drawn_as_lines_where_it_projects() -> None:
    """The overlay's path is at most ``max_segments`` GL lines, and it colours the pixels
    where it passes in front of the camera (a bare frame there has no such orange)."""
    import mujoco

    from envs.camera_renderer import ensure_headless_gl
    from envs.render import PATH_RGBA, draw_path

    env = envs.make("flower_in_vase", envs.situation_set("flower_in_vase", "random20")[0])
    ensure_headless_gl()
    renderer = mujoco.Renderer(env.model, 120, 160)
    start = env.tcp_pose()[0]
    s = np.linspace(0.0, 1.0, 400)[:, None]
    path = start + s * np.array([0.3, 0.3, -0.1])
    images = []
    for overlay in (False, True):
        renderer.update_scene(env.data, camera="front")
        before = renderer.scene.ngeom
        if overlay:
            draw_path(renderer.scene, path, max_segments=40)
            added = renderer.scene.geoms[before : renderer.scene.ngeom]
            assert len(added) == 40
            assert all(g.type == mujoco.mjtGeom.mjGEOM_LINE for g in added)
        images.append(renderer.render().astype(float))
    renderer.close()
    orange = np.asarray(PATH_RGBA[:3]) * 255
    near = [np.linalg.norm(img - orange, axis=-1) < 60 for img in images]
    assert not near[0].any() and near[1].sum() > 20
