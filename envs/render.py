"""Headless rendering of trials: an MP4 (imageio-ffmpeg) and PNG key frames from scene cameras.

Rendering is offscreen with ``MUJOCO_GL=egl`` (set as the default here and in ``envs``; GLFW
has no display and OSMesa is not installed). ``render_trial`` runs ``envs.run_trial`` with an
observer that renders every ``1 / fps`` s of simulated time, so the video shows exactly the
trial that is judged. With ``overlay=True`` the planned TCP path (a polyline) and the task
frames (frame 1, frame 2, and the TCP, as RGB = xyz arrows) are drawn as extra geoms added to
the renderer's scene after ``update_scene`` (``mjv_initGeom`` / ``mjv_connector``).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import imageio.v2 as imageio
import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.camera_renderer import thread_camera_renderer
from envs.registry import get_task
from envs.sim.plan import Plan
from envs.sim.replanning import Replanner
from envs.sim.task_env import make
from envs.sim.trial import TrialConfig, run_trial
from envs.sim.trial_outcome import TrialOutcome
from envs.target_motion import second_situation
from envs.validation import situation_frames
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.situation import Situation

DEFAULT_CAMERAS = ("front", "target")
"""Scene cameras used by default: the MP4 uses the first, key frames use all."""

FREE_CAMERA = "free"
"""Name of MuJoCo's free camera (the viewer's default view), besides the scene's cameras."""


def camera_names(model: mujoco.MjModel) -> list[str]:
    """The cameras ``render_trial`` can film with: the scene's, then :data:`FREE_CAMERA`."""
    return [*(model.camera(i).name for i in range(model.ncam)), FREE_CAMERA]


PATH_RGBA = (1.0, 0.55, 0.0, 0.9)
AXIS_RGBA = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.1, 1.0), (0.1, 0.3, 0.95, 1.0))


@dataclass(frozen=True)
class RenderResult:
    """What ``render_trial`` wrote, and the trial's outcome.

    Attributes:
        outcome: The trial outcome.
        video: Path of the MP4.
        key_frames: Paths of the PNG key frames.
        n_frames: Frames in the video.
    """

    outcome: TrialOutcome
    video: Path
    key_frames: list[Path]
    n_frames: int


def _add_geom(
    scene: mujoco.MjvScene,
    kind: int,
    size: Sequence[float] | NDArray[np.float64],
    pos: NDArray[np.float64],
    mat: NDArray[np.float64],
    rgba: Sequence[float],
) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom,
        kind,
        np.asarray(size, dtype=np.float64),
        np.asarray(pos, dtype=np.float64),
        np.asarray(mat, dtype=np.float64).ravel(),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1
    return geom


_ZERO3 = np.zeros(3)
_IDENTITY9 = np.eye(3).ravel()


def _add_segment(
    scene: mujoco.MjvScene,
    kind: int,
    width: float,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    rgba: Sequence[float],
) -> None:
    geom = _add_geom(scene, kind, _ZERO3, _ZERO3, _IDENTITY9, rgba)
    if geom is not None:
        mujoco.mjv_connector(geom, kind, width, np.asarray(a, float), np.asarray(b, float))


def draw_frame(
    scene: mujoco.MjvScene,
    origin: NDArray[np.float64],
    R: NDArray[np.float64],
    length: float = 0.08,
) -> None:
    """Three arrows (x red, y green, z blue) of a frame (origin (3,), rotation (3, 3))."""
    for axis in range(3):
        _add_segment(
            scene,
            mujoco.mjtGeom.mjGEOM_ARROW,
            0.004,
            origin,
            origin + length * R[:, axis],
            AXIS_RGBA[axis],
        )


PATH_LINE_PX = 2.0
"""Width of the planned path's polyline, pixels."""


def path_segments(
    points: NDArray[np.float64], max_segments: int = 150
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """The (start, end) points of the polyline :func:`draw_path` draws for ``points``."""
    if len(points) < 2:
        return []
    idx = np.unique(np.linspace(0, len(points) - 1, min(len(points), max_segments + 1)).astype(int))
    return [
        (a, b) for a, b in zip(points[idx[:-1]], points[idx[1:]]) if np.linalg.norm(b - a) > 1e-6
    ]


def draw_path(
    scene: mujoco.MjvScene,
    points: NDArray[np.float64],
    max_segments: int = 150,
    segments: list[tuple[NDArray[np.float64], NDArray[np.float64]]] | None = None,
) -> None:
    """The planned TCP path (N, 3) as a polyline of GL lines (subsampled); ``segments``: its
    :func:`path_segments`, when the caller keeps them from frame to frame.

    Lines, not thin capsules: a capsule is about a thousand triangles at MuJoCo's default
    tessellation, and 150 of them tripled the cost of a 320x240 frame on software EGL."""
    if segments is None:
        segments = path_segments(points, max_segments)
    for a, b in segments:
        _add_segment(scene, mujoco.mjtGeom.mjGEOM_LINE, PATH_LINE_PX, a, b, PATH_RGBA)


class _Recorder:
    """Observer that renders video frames and key frames during a trial."""

    def __init__(
        self,
        model: mujoco.MjModel,
        cameras: Sequence[str],
        width: int,
        height: int,
        fps: float,
        writer: Any,
        key_times: Sequence[float],
        out_dir: Path,
        stem: str,
        overlay_path: NDArray[np.float64] | None,
        frame_sites: Sequence[int],
        tcp_site: int,
        fast: bool,
        progress: Callable[[float], None] | None = None,
    ) -> None:
        self.progress = progress
        self.model = model
        self.size = (height, width)
        self.cameras_renderer = thread_camera_renderer(fast)  # kept for the next trial filmed
        self.flags = (
            {mujoco.mjtRndFlag.mjRND_SHADOW: 0, mujoco.mjtRndFlag.mjRND_REFLECTION: 0}
            if fast
            else {}
        )
        self.cameras = list(cameras)
        self.fps = fps
        self.writer = writer
        self.next_video_t = 0.0
        self.key_times = sorted(key_times)
        self.out_dir = out_dir
        self.stem = stem
        self.overlay_path = overlay_path
        self.frame_sites = list(frame_sites)
        self.tcp_site = tcp_site
        self.key_frames: list[Path] = []
        self.n_frames = 0
        self.fixed_frames: list[Frame] = []  # e.g. where a moving target will end
        self._segments_of: NDArray[np.float64] | None = None  # the path of ``_segments``
        self._segments: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []

    def image(self, data: mujoco.MjData, camera: str) -> NDArray[np.uint8]:
        renderer = self.cameras_renderer.bound(self.model, self.size)
        renderer.update_scene(data, camera=-1 if camera == FREE_CAMERA else camera)
        for flag, value in self.flags.items():
            renderer.scene.flags[flag] = value
        if self.overlay_path is not None:
            scene = renderer.scene
            if self._segments_of is not self.overlay_path:  # the path changed (re-generated)
                self._segments_of = self.overlay_path
                self._segments = path_segments(self.overlay_path)
            draw_path(scene, self.overlay_path, segments=self._segments)
            for site in [*self.frame_sites, self.tcp_site]:
                draw_frame(scene, data.site_xpos[site], data.site_xmat[site].reshape(3, 3))
            for pose in self.fixed_frames:
                draw_frame(scene, pose.b, pose.A)
        return np.asarray(renderer.render())

    def key_frame(self, data: mujoco.MjData, label: str) -> None:
        for camera in self.cameras:
            path = self.out_dir / f"{self.stem}_{label}_{camera}.png"
            imageio.imwrite(path, self.image(data, camera))
            self.key_frames.append(path)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        if t + 1e-9 >= self.next_video_t:
            self.writer.append_data(self.image(data, self.cameras[0]))
            self.n_frames += 1
            self.next_video_t += 1.0 / self.fps
            if self.progress is not None:
                self.progress(t)
        while self.key_times and t + 1e-9 >= self.key_times[0]:
            self.key_frame(data, f"t{self.key_times.pop(0):07.3f}")


def render_trial(
    task: str,
    situation: Situation,
    plan: Plan | Any,
    out_dir: str | Path,
    name: str = "trial",
    cameras: Sequence[str] = DEFAULT_CAMERAS,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    overlay: bool = True,
    config: TrialConfig | None = None,
    n_key_frames: int = 4,
    fast: bool = True,
    replanner: Replanner | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> RenderResult:
    """Run a trial and film it: ``<out_dir>/<name>.mp4`` plus PNG key frames.

    Key frames (every camera): at t = 0, at ``n_key_frames - 2`` evenly spaced times of the
    plan, and at the end of the trial (``<name>_end_<camera>.png``). The trial runs to its end
    even after a failure (``stop_on_failure=False``) so that the video shows what happened; the
    outcome still reports the first failure.

    Args:
        task, situation, plan: As for ``envs.run_trial``.
        out_dir: Directory for the files (created).
        name: File stem.
        cameras: Camera names (:func:`camera_names`); the first films the MP4.
        fps: Video frame rate (simulated time).
        width, height: Image size, pixels (at most the model's offscreen buffer).
        overlay: Draw the planned path (the latest re-generated one with ``replanner``), the
            task frames and, for a moving target, frame 2 at its second pose.
        config: Trial settings.
        n_key_frames: Number of key frames per camera (>= 2).
        fast: No shadows, reflections or multisampling (software EGL renders ~10x faster), and
            coarser primitives at video sizes (``envs.camera_renderer``); the GL context is
            kept for the next trial this thread films.
        replanner: Online re-generation (``envs.sim.replanning``), as for ``envs.run_trial``.
        progress: Called at each video frame with (simulated time, expected end of the trial:
            the timed plan and the settling hold), both s.

    Returns:
        The outcome and the written paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    config = replace(config or TrialConfig(), stop_on_failure=False)
    plan_obj = plan if isinstance(plan, Plan) else Plan.from_trajectory(plan)
    env = make(task, situation)
    names = camera_names(env.model)
    missing = [c for c in cameras if c not in names]
    if missing or not cameras:
        raise ValueError(f"Unknown camera(s) {missing or list(cameras)}; the scene has {names}.")
    timed = plan_obj.timed(config.timing)
    n_inner = max(0, n_key_frames - 2)
    key_times = [0.0, *np.linspace(0.0, timed.duration, n_inner + 2)[1:-1].tolist()]
    path_points = timed.positions if overlay else None
    expected_end = timed.duration + config.settle_s
    video = out / f"{name}.mp4"
    tmp = out / f".{name}.tmp.mp4"
    writer = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8)
    recorder = _Recorder(
        env.model,
        cameras,
        width,
        height,
        fps,
        writer,
        key_times,
        out,
        name,
        path_points,
        (env.ids.source_site, env.ids.target_site),
        env.ids.right.tcp_site,
        fast,
        None if progress is None else lambda t: progress(t, expected_end),
    )
    if overlay and situation.motion is not None:
        recorder.fixed_frames.append(
            situation_frames(get_task(task), second_situation(situation))[1]
        )
    if replanner is not None and overlay:
        # Draw the latest re-generated plan, not the first one.
        first_generate = replanner.generate

        def generate(frame2: Any) -> Any:
            plan = first_generate(frame2)
            recorder.overlay_path = np.asarray(plan.positions)
            return plan

        replanner = replace(replanner, generate=generate)
    try:
        recorder.key_frame(env.data, "t000.000")
        recorder.key_times = [t for t in recorder.key_times if t > 0.0]
        recorder(env.model, env.data, 0.0)
        outcome = run_trial(
            task,
            situation,
            plan_obj,
            config=config,
            observer=recorder,
            env=env,
            replanner=replanner,
        )
        recorder.key_frame(env.data, "end")
    finally:
        writer.close()
    os.replace(tmp, video)
    return RenderResult(outcome, video, recorder.key_frames, recorder.n_frames)
