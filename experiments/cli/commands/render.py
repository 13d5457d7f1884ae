"""``fwmg render``: write an MP4 of one trial (a method's plan executed in a situation)."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Callable, Iterator
from concurrent.futures import Executor
from pathlib import Path

from experiments.cli import args as cliargs
from experiments.cli import plan_args
from experiments.errors import UsageError

DEFAULT_SIZE = "640x480"
DEFAULT_FPS = 30.0
CAMERA_HELP = "front (default), top, target (scene cameras) or free (MuJoCo's free camera)"


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "render",
        help="write an MP4 of a trial and print its outcome (headless, MUJOCO_GL=egl)",
        description="Fit METHOD on the training demos (--demos, or the protocol's demos recorded "
        "and cached in --demos-cache), generate its plan for situation --index of --situations, "
        "execute it and write the video to --out, with PNG frames next to it (start, two during "
        "the plan, end). Prints the trial's outcome (success, or the failure reason). The "
        "trial runs to its end even after a failure, so that the video shows what happened. "
        "--jobs records missing protocol demos in parallel; with --scheduler the protocol demos "
        "and the trial run on the Dask cluster (the video is written by its worker).",
    )
    p.add_argument("--task", required=True, help="task name")
    cliargs.add_method(p, required=True)
    p.add_argument("--situations", default="random20", help="random20, validation, train or N")
    p.add_argument("--index", type=int, default=0, help="situation index (default 0)")
    p.add_argument("--demos", default=None, help="folder of training demos")
    p.add_argument(
        "--demos-cache", default="results", help="where protocol demos are cached (default results)"
    )
    p.add_argument(
        "--size", default=DEFAULT_SIZE, metavar="WxH", help=f"video size (default {DEFAULT_SIZE})"
    )
    p.add_argument(
        "--fps",
        type=float,
        default=DEFAULT_FPS,
        help=f"frames per simulated second (default {DEFAULT_FPS:g})",
    )
    p.add_argument("--camera", default="front", help=CAMERA_HELP)
    plan_args.add_plan_options(p, replan=True)
    plan_args.add_scenario(p)
    cliargs.add_seed(p)
    cliargs.add_out_file(
        p, ".mp4", "results/videos/trial.mp4", " (its PNG frames are written next to it)"
    )
    cliargs.add_jobs(p)
    p.set_defaults(func=run)


def parse_size(value: str) -> tuple[int, int]:
    """``"640x480"`` as (width, height), both positive."""
    w, sep, h = value.lower().partition("x")
    try:
        width, height = int(w), int(h)
    except ValueError:
        width = height = 0
    if not sep or width <= 0 or height <= 0:
        raise UsageError(f"--size must be WIDTHxHEIGHT in pixels (e.g. 640x480), got {value!r}.")
    return width, height


def trial_spec_from_args(  # type: ignore[no-untyped-def]
    args: argparse.Namespace, executor: Executor | None = None, jobs: int = 1
):
    """The TrialSpec that ``--task/--method/--situations/--index/--demos`` designate; missing
    protocol demos are recorded with ``executor`` or ``jobs`` processes."""
    from experiments.pipeline import evaluation_specs, prepare_demos

    task = cliargs.resolve_task(args.task)
    method = cliargs.resolve_method(args.method)
    params = cliargs.method_params(args)
    cliargs.check_method_params([method], params, task)
    which = cliargs.parse_situations(args.situations)
    plan_args.check_scenario(which, plan_args.scenario(args))
    sets = ("train", "validation") if which == "validation" else ("train",)
    given = Path(args.demos) if args.demos is not None else None
    if given is None or any(s != "train" and not (given / task / s).is_dir() for s in sets):
        cache = cliargs.writable_dir(args.demos_cache, "--demos-cache")
    else:  # every set comes from --demos: the cache is not used, so not created
        cache = Path(args.demos_cache)
    demos = prepare_demos(
        task,
        cache,
        args.seed,
        demos_dir=args.demos,
        sets=sets,
        executor=executor,
        jobs=jobs,
        progress=cliargs.progress_enabled(args),
    )
    specs = evaluation_specs(
        task,
        [method],
        which,
        demos,
        args.seed,
        plan_args.plan_options(args),
        params,
        scenario=plan_args.scenario(args),
    )
    if not 0 <= args.index < len(specs):
        raise UsageError(f"--index must be in 0..{len(specs) - 1} for {which}, got {args.index}.")
    return specs[args.index]


@contextlib.contextmanager
def sim_time_bar(label: str, args: argparse.Namespace) -> Iterator[Callable[[float, float], None]]:
    """A tqdm bar over the trial's simulated seconds (with its ETA), fed by the renderer."""
    from tqdm import tqdm

    bar = tqdm(
        total=1.0,
        desc=label,
        unit="sim s",
        disable=not cliargs.progress_enabled(args),
        dynamic_ncols=True,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]",
    )

    def update(t: float, end: float) -> None:
        bar.total = max(end, t)
        bar.update(t - bar.n)

    try:
        yield update
    finally:
        bar.close()


def run(args: argparse.Namespace) -> int:
    import envs
    from envs.render import camera_names
    from experiments.videos import render_spec

    width, height = parse_size(args.size)
    if args.fps <= 0:
        raise UsageError(f"--fps must be positive, got {args.fps:g}.")
    out = cliargs.writable_file(args.out)
    executor, jobs = cliargs.executor_from_args(args)
    spec = trial_spec_from_args(args, executor, jobs)
    model = envs.make(spec.task, envs.Situation.from_dict(spec.situation_params)).model
    cameras = camera_names(model)
    if args.camera not in cameras:
        raise UsageError(f"unknown --camera {args.camera!r}; valid: {', '.join(cameras)}.")
    limit = (model.vis.global_.offwidth, model.vis.global_.offheight)
    if width > limit[0] or height > limit[1]:
        raise UsageError(
            f"--size {args.size} exceeds the scene's offscreen buffer {limit[0]}x{limit[1]}."
        )
    call = (str(Path(out)), width, height, args.fps, args.camera)
    if executor is None:  # one trial: run it here
        with sim_time_bar(f"render {spec.task} {spec.method}", args) as progress:
            rendered = render_spec(spec, *call, progress=progress)
    else:
        rendered = executor.submit(render_spec, spec, *call).result()
    outcome = "success" if rendered.success else f"failure ({rendered.reason})"
    print(f"{spec.task} {spec.method} {spec.situation_set}[{spec.situation}]: {outcome}")
    print(f"video -> {rendered.video} ({width}x{height}, {args.fps:g} fps, camera {args.camera})")
    return 0
