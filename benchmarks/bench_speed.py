"""The speed table of issue 29: every row with its goal, each a ratio measured in this run.

Run: ``.venv/bin/python benchmarks/bench_speed.py`` (``make bench`` runs it with the others;
about 3 minutes). Rows:

- ``make run`` and ``make test``: wall times too long to repeat here; the rows show the last
  ``fwmg paper`` timing in ``--out`` (``results/paper_timing.json``) and the last passing
  ``make test`` here (``.make_test.json``, ``tools/test_timing.py``).
- start-up: ``fwmg --version``, ``--help``, ``list`` and an argument error against
  ``python -c "import numpy"``, interleaved, median of 5.
- the Gymnasium step with one 84x84 camera against the same step without, and the image of
  the renderer as it was (MuJoCo's defaults, shadows, 4x multisampling) against today's; a
  320x240 frame of the example videos, MuJoCo's primitives against today's.
- exact DTW 500x500 against dtaidistance's C, and against the base commit's kernel.
- the frame-weighted fit, the base commit's code (:data:`BASE`, from git) against today's,
  on the authors' flower pair with ``--framogen DIR``, else on 2 synthetic demos of 110 points.
- what ``make run``'s J_DTW studies spend most on, :data:`ANALYSIS_BASE`'s code against
  today's: TP-GMM's EM (one cross-validated tuning's worth of fits on 9 demos) and the
  reachability IK that situation sampling runs (the solves of 12 seeded goals).
- the scene that every trial and situation check compiles (``envs.sim.scene``), composed and
  compiled by :data:`ANALYSIS_BASE`'s code against today's, the models' MJB bytes compared.
- the trial IK's tick (``envs.sim.arm_ik``, every tick of every plan check and trial),
  :data:`IK_BASE`'s code against today's over 2000 ticks, the ticks compared bit for bit.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BASE = "b3668d8"
"""The commit the speed work started from (requirements.lock): the "old" code of the fit."""
ANALYSIS_BASE = "4b61403"
"""The commit before the compiled EM and the direct IK QP: the "old" code of those rows."""
IK_BASE = "ee8b077"
"""The commit before the compiled IK tick: the "old" code of the trial IK's row."""


def median_time(fn: Callable[[], object], repeats: int, inner: int = 1) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - start) / inner)
    return statistics.median(times)


def interleaved(
    first: Callable[[], object], second: Callable[[], object], repeats: int
) -> tuple[float, float]:
    """Median times of ``first`` and ``second`` called in turn (a loaded machine's load
    changes more slowly than one call lasts, so both see the same)."""
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for fn, out in ((first, times[0]), (second, times[1])):
            start = time.perf_counter()
            fn()
            out.append(time.perf_counter() - start)
    return statistics.median(times[0]), statistics.median(times[1])


def row(what: str, figure: str, goal: str, met: bool | None) -> None:
    verdict = {True: "met", False: "NOT met", None: "-"}[met]
    print(f"| {what} | {figure} | {goal} | {verdict} |", flush=True)


def bench_make_run(out: Path) -> None:
    timing = out / "paper_timing.json"
    if timing.exists():
        total = float(json.loads(timing.read_text())["total_s"])
        row("`make run` (fwmg paper, last run)", f"{total:.0f} s", "<= 300 s", total <= 300.0)
    else:
        row("`make run` (fwmg paper)", f"no {timing}", "<= 300 s, install excluded", None)
    try:  # tools/test_timing.py's record of the last passing `make test` here
        last = json.loads((ROOT / ".make_test.json").read_text())
        seconds = float(last["seconds"])
    except (OSError, ValueError, KeyError, TypeError):
        row("`make test`", "no passing run recorded here (run `make test`)", "<= 300 s", None)
    else:
        row(
            f"`make test` (last passing run here, install apart, {last['code_revision']})",
            f"{seconds:.0f} s",
            "<= 300 s",
            seconds <= 300.0,
        )


def bench_startup() -> None:
    fwmg = [sys.executable, "-m", "experiments.cli"]
    commands = {
        "numpy": [sys.executable, "-c", "import numpy"],
        "--version": [*fwmg, "--version"],
        "--help": [*fwmg, "--help"],
        "list": [*fwmg, "list"],
        "argument error": [*fwmg, "evaluate", "--jobs", "x"],
    }
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(5):
        for name, cmd in commands.items():
            start = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, capture_output=True, check=False)
            times[name].append(time.perf_counter() - start)
    numpy_s = statistics.median(times["numpy"])
    for name in list(commands)[1:]:
        ratio = statistics.median(times[name]) / numpy_s
        row(f"`fwmg {name}` / `import numpy`", f"{ratio:.2f}x", "<= 2x", ratio <= 2.0)


def bench_camera() -> None:
    import gymnasium
    import mujoco

    import envs  # noqa: F401  (registers the ids)
    from envs.camera_renderer import ensure_headless_gl

    def make(cameras: tuple[str, ...]) -> tuple[Any, Any]:
        env = gymnasium.make("fwmg/FlowerInVase-v0", obs_cameras=cameras, image_size=(84, 84))
        obs, _ = env.reset(seed=0)
        return env, np.concatenate([obs["tcp_pos"], obs["tcp_quat"], [0.0]])  # gripper open

    def step(env: Any, hold: Any) -> float:
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(hold)
        elapsed = time.perf_counter() - start
        if terminated or truncated:  # reset outside the timing
            env.reset(seed=0)
        return elapsed

    # The two envs step in turn, so that both see the same load.
    (env_bare, hold_bare), (env, hold) = make(()), make(("front",))
    pairs = [(step(env_bare, hold_bare), step(env, hold)) for _ in range(40)][3:]
    bare = statistics.median(p[0] for p in pairs)
    with_camera = statistics.median(p[1] for p in pairs)
    ratio = with_camera / bare
    row(
        "Gymnasium step with an 84x84 camera / without",
        f"{ratio:.2f}x ({with_camera * 1e3:.1f} ms / {bare * 1e3:.1f} ms)",
        "<= 1.5x",
        ratio <= 1.5,
    )
    task_env = env.unwrapped.task_env
    ensure_headless_gl()
    old = mujoco.Renderer(task_env.model, height=84, width=84)  # what every observation used

    def old_image() -> None:
        old.update_scene(task_env.data, camera="front")
        old.render()

    def new_image() -> None:
        env.unwrapped._image("front", (84, 84))

    old_image()
    t_old, t_new = median_time(old_image, 5), median_time(new_image, 9, 3)
    old.close()
    row(
        "84x84 camera image, renderer as it was / today's",
        f"{t_old / t_new:.0f}x faster ({t_old * 1e3:.0f} ms -> {t_new * 1e3:.1f} ms)",
        "(the camera's cost)",
        None,
    )
    bench_video_frame(task_env)
    env.close()
    env_bare.close()


def bench_video_frame(task_env: Any) -> None:
    """A 320x240 frame of ``fwmg paper``'s example videos: the renderer each video made before
    (MuJoCo's primitives, fast flags) against today's (coarser primitives, one per thread)."""
    import copy

    import mujoco

    from envs.camera_renderer import thread_camera_renderer

    model = copy.copy(task_env.model)
    model.vis.quality.offsamples = 0
    old = mujoco.Renderer(model, height=240, width=320)
    cameras = thread_camera_renderer()

    def old_frame() -> None:
        old.update_scene(task_env.data, camera="front")
        old.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        old.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        old.render()

    def new_frame() -> None:
        cameras.image(task_env.model, task_env.data, "front", (240, 320))

    old_frame()
    new_frame()
    t_old, t_new = interleaved(old_frame, new_frame, 31)
    old.close()
    row(
        "320x240 video frame, MuJoCo's primitives / today's",
        f"{t_old / t_new:.2f}x faster ({t_old * 1e3:.1f} ms -> {t_new * 1e3:.1f} ms)",
        "(make run's videos)",
        None,
    )


def old_module(
    path: str, name: str, replace: dict[str, str], folder: Path, commit: str = BASE
) -> ModuleType:
    """``path`` at ``commit`` as module ``name`` (imports rewritten by ``replace``)."""
    source = subprocess.run(
        ["git", "show", f"{commit}:{path}"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    for old, new in replace.items():
        source = source.replace(old, new)
    file = folder / f"{name}.py"
    file.write_text(source)
    spec = importlib.util.spec_from_file_location(name, file)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def bench_dtw_and_fit(framogen: Path | None) -> None:
    import fwmg
    from fwmg.dtw import _dtw_distance

    folder = Path(tempfile.mkdtemp(prefix="bench_speed_"))
    try:
        old_dtw = old_module("fwmg/dtw.py", "old_fwmg_dtw", {}, folder)
        old_module("fwmg/transform.py", "old_fwmg_transform", {}, folder)
        old_fit = old_module(
            "fwmg/fit.py",
            "old_fwmg_fit",
            {
                "from fwmg.dtw import": "from old_fwmg_dtw import",
                "from fwmg.transform import": "from old_fwmg_transform import",
            },
            folder,
        )
    except subprocess.CalledProcessError:
        old_dtw = old_fit = None
    rng = np.random.default_rng(1)
    X = np.ascontiguousarray(np.cumsum(rng.normal(size=(500, 3)), axis=0))
    Y = np.ascontiguousarray(np.cumsum(rng.normal(size=(500, 3)), axis=0))
    _dtw_distance(X, Y, -1.0)
    try:
        from dtaidistance import dtw_ndim

        c_time = median_time(lambda: dtw_ndim.distance_fast(X, Y), 15, 10)
    except ImportError:
        c_time = None
    ours = median_time(lambda: _dtw_distance(X, Y, -1.0), 15, 10)
    if c_time is not None:
        row(
            "exact DTW 500x500 / dtaidistance C", f"{ours / c_time:.2f}x", "<= 1.0x", ours <= c_time
        )
    if old_dtw is not None:
        old_dtw._dtw_distance(X, Y, -1.0)
        before = median_time(lambda: old_dtw._dtw_distance(X, Y, -1.0), 15, 10)
        same = old_dtw._dtw_distance(X, Y, -1.0) == _dtw_distance(X, Y, -1.0)
        row(
            f"exact DTW 500x500, {BASE} / today (same bits: {same})",
            f"{before / ours:.2f}x faster",
            "(DTW)",
            None,
        )

    if framogen is not None:
        demos = fwmg.load_framogen_flower(framogen).training
        what = "the authors' flower pair"
    else:
        demos = fwmg.make_synthetic_demos(2, np.random.default_rng(0), n_points=110)
        what = "2 synthetic demos of 110 points"
    new_w, _ = fwmg.fit_relevance_weights(demos)
    if old_fit is None:
        new = median_time(lambda: fwmg.fit_relevance_weights(demos), 5)
        row(f"frame-weighted fit on {what}", f"{new:.3f} s (no git: no old code)", "1.2x", None)
        return
    old_w, _ = old_fit.fit_relevance_weights(demos)
    old, new = interleaved(
        lambda: old_fit.fit_relevance_weights(demos), lambda: fwmg.fit_relevance_weights(demos), 9
    )
    identical = bool(np.array_equal(old_w, new_w))
    row(
        f"frame-weighted fit on {what}, {BASE} / today (same w: {identical})",
        f"{old / new:.2f}x faster ({old:.3f} s -> {new:.3f} s)",
        ">= 1.2x",
        old / new >= 1.2,
    )


def bench_analysis_kernels() -> None:
    from envs.sim import reach
    from fwmg import Frame
    from fwmg.baselines import tpgmm_em
    from fwmg.synthetic import make_synthetic_demos

    folder = Path(tempfile.mkdtemp(prefix="bench_speed_"))
    try:
        old_em = old_module("fwmg/baselines/tpgmm_em.py", "old_tpgmm_em", {}, folder, ANALYSIS_BASE)
        old_reach = old_module("envs/sim/reach.py", "old_reach", {}, folder, ANALYSIS_BASE)
    except subprocess.CalledProcessError:
        row("TP-GMM EM and reach IK against their old code", "no git: no old code", "-", None)
        return
    demos = make_synthetic_demos(9, np.random.default_rng(2), n_points=200)
    grid = [(k, r) for k in (3, 5, 7, 9) for r in (1e-2, 1e-4, 1e-6)]

    def tuning(em: ModuleType) -> list[Any]:
        return [em.fit_em(demos, k, r, "kbins", 0, 200, 1e-4) for k, r in grid]

    same = all(
        np.allclose(a[1], b[1], rtol=1e-9, atol=1e-12) and a[3].n_iter == b[3].n_iter
        for a, b in zip(tuning(old_em), tuning(tpgmm_em), strict=True)
    )
    old, new = interleaved(lambda: tuning(old_em), lambda: tuning(tpgmm_em), 5)
    row(
        f"TP-GMM EM, {len(grid)} fits on 9 demos, {ANALYSIS_BASE} / today (same fits: {same})",
        f"{old / new:.2f}x faster ({old:.2f} s -> {new:.2f} s)",
        "(make run's J_DTW studies)",
        None,
    )
    rng = np.random.default_rng(8)
    goals = []
    for _ in range(12):
        quat = rng.normal(size=4)
        position = [rng.uniform(0.2, 0.7), rng.uniform(-0.4, 0.4), rng.uniform(0.0, 0.6)]
        goals.append(Frame.from_pose(position, quat / np.linalg.norm(quat)))
    iks = {"old": old_reach.ReachIK(), "new": reach.ReachIK()}

    def solves(which: str) -> list[Any]:
        ik = iks[which]
        return [ik.solve_from_seeds(g, reach.seed_grid(g)) for g in goals]

    same = all(np.array_equal(a.q, b.q) for a, b in zip(solves("old"), solves("new"), strict=True))
    old, new = interleaved(lambda: solves("old"), lambda: solves("new"), 5)
    row(
        f"reach IK, 12 seeded goals, {ANALYSIS_BASE} / today (same bits: {same})",
        f"{old / new:.2f}x faster ({old:.2f} s -> {new:.2f} s)",
        "(situation sampling)",
        None,
    )


def bench_scene_compile() -> None:
    from envs.sim import scene

    folder = Path(tempfile.mkdtemp(prefix="bench_speed_"))
    try:
        old_scene = old_module("envs/sim/scene.py", "old_scene", {}, folder, ANALYSIS_BASE)
    except subprocess.CalledProcessError:
        row("scene compile against its old code", "no git: no old code", "-", None)
        return

    def mjb(model: Any) -> bytes:  # every array, the names, the option and visual structs
        import mujoco

        buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
        mujoco.mj_saveModel(model, None, buffer)
        return buffer.tobytes()

    def compiled(module: ModuleType) -> Any:
        return module.build_scene_spec(0.002).compile()

    same = mjb(compiled(old_scene)) == mjb(compiled(scene))
    old, new = interleaved(lambda: compiled(old_scene), lambda: compiled(scene), 15)
    row(
        f"the scene (both arms, no task objects) composed and compiled, {ANALYSIS_BASE} / "
        f"today (same model bytes: {same})",
        f"{old / new:.2f}x faster ({old * 1e3:.1f} ms -> {new * 1e3:.1f} ms)",
        "(every trial and situation check)",
        None,
    )


def bench_trial_ik() -> None:
    import mujoco

    from envs.sim import arm_ik
    from envs.sim.control_config import ControlConfig
    from envs.sim.scene import HOME_Q

    folder = Path(tempfile.mkdtemp(prefix="bench_speed_"))
    try:
        old_ik = old_module("envs/sim/arm_ik.py", "old_arm_ik", {}, folder, IK_BASE)
    except subprocess.CalledProcessError:
        row("trial IK tick against its old code", "no git: no old code", "-", None)
        return
    position, xmat = arm_ik.ArmIK(HOME_Q, ControlConfig()).tcp_pose()
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, xmat)
    n = 2000
    s = np.linspace(0.0, 1.0, n)[:, None]
    path = position + s * np.array([0.15, -0.1, -0.2]) + 0.01 * np.sin(12 * s)

    def ticks(module: ModuleType) -> np.ndarray:
        ik = module.ArmIK(HOME_Q, ControlConfig())
        return np.array([(*ik.step(path[k], quat, 0.01), *ik.q) for k in range(n)])

    same = ticks(old_ik).tobytes() == ticks(arm_ik).tobytes()
    old, new = interleaved(lambda: ticks(old_ik), lambda: ticks(arm_ik), 5)
    row(
        f"trial IK, {n} ticks, {IK_BASE} / today (same ticks: {same})",
        f"{old / new:.2f}x faster ({old / n * 1e6:.0f} us -> {new / n * 1e6:.0f} us a tick)",
        "(every plan check and trial)",
        None,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=ROOT / "results", help="fwmg paper's --out")
    parser.add_argument("--framogen", type=Path, default=None, help="FraMoGen clone (optional)")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    print("| what | figure | goal | |")
    print("|---|---|---|---|")
    bench_make_run(args.out)
    bench_startup()
    bench_camera()
    bench_dtw_and_fit(args.framogen)
    bench_analysis_kernels()
    bench_scene_compile()
    bench_trial_ik()


if __name__ == "__main__":
    main()
