"""``fwmg view``: replay a demo or a trial in MuJoCo's interactive viewer (needs a display)."""

from __future__ import annotations

import argparse
import os
import time

from experiments.cli import args as cliargs
from experiments.cli import plan_args
from experiments.errors import UsageError


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "view",
        help="replay a demo file or a trial in the interactive viewer",
        description="Replay a recorded demo (`fwmg view FILE.npz`) or a trial (--task, --method, "
        "--situations, --index, as for `fwmg render`) in mujoco.viewer: the logged joint angles "
        "and object pose are played back at their recorded rate. Needs a display; use "
        "`fwmg render` for a headless video. --method also takes package.module:ClassName, with "
        "--method-param NAME=VALUE.",
    )
    p.add_argument("demo_file", nargs="?", default=None, metavar="FILE", help="demo .npz to replay")
    p.add_argument("--demo", default=None, help="the same, as an option")
    p.add_argument("--task", default=None, help="task name (trial replay)")
    cliargs.add_method(p)
    p.add_argument("--situations", default="random20", help="random20, validation, train or N")
    p.add_argument("--index", type=int, default=0, help="situation index (default 0)")
    p.add_argument("--demos", default=None, help="folder of training demos (trial replay)")
    p.add_argument("--demos-cache", default="results", help="protocol demo cache (default results)")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed factor (default 1)")
    p.add_argument(
        "--exit-at-end",
        action="store_true",
        help="close the window when the replay ends (default: keep it open until closed)",
    )
    plan_args.add_plan_options(p)
    cliargs.add_seed(p)
    p.set_defaults(func=run)


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run(args: argparse.Namespace) -> int:
    if args.demo_file is not None:
        if args.demo is not None and args.demo != args.demo_file:
            raise UsageError("give the demo file once: FILE or --demo FILE.")
        args.demo = args.demo_file
    if args.speed <= 0:
        raise UsageError(f"--speed must be positive, got {args.speed}.")
    if args.demo is None and (args.task is None or args.method is None):
        raise UsageError("give a demo FILE, or --task and --method for a trial.")
    record = None
    if args.demo is not None:  # a bad file is named before the display is asked for
        import fwmg

        try:
            record = fwmg.load_demo(args.demo)
        except fwmg.DemoFileError as exc:
            raise UsageError(str(exc)) from None
    if not has_display():
        raise UsageError(
            "fwmg view needs a display (DISPLAY or WAYLAND_DISPLAY is not set); on a headless "
            "machine write a video with `fwmg render` instead."
        )
    import envs

    if record is not None:
        situation = envs.Situation.from_dict(record.metadata["situation"])
        task = record.metadata["task"]
        t, q, obj = record.time, record.joint_positions, record.object_poses
    else:
        from envs.sim.plan import Plan
        from envs.sim.trial import run_trial
        from experiments.cli.commands.render import trial_spec_from_args
        from experiments.protocol import choose_spec_plan
        from experiments.runner import fit_model
        from experiments.trial_pipeline import spec_trial_config

        spec = trial_spec_from_args(args)
        task = spec.task
        situation = envs.Situation.from_dict(spec.situation_params)
        from experiments.protocol import SimPipeline

        motion, error, _ = fit_model(SimPipeline(), spec.fit)
        if error is not None:
            raise UsageError(f"fitting {spec.fit.method} failed: {error}")
        traj = choose_spec_plan(motion, spec).trajectory
        config = spec_trial_config(spec)
        outcome = run_trial(task, situation, Plan.from_trajectory(traj), config=config)
        t, q, obj = outcome.log.time, outcome.log.q, outcome.log.object_pose
        print(f"trial: success={outcome.success} reason={outcome.reason}")
    _replay(envs.make(task, situation), t, q, obj, args.speed, args.exit_at_end)
    return 0


def _replay(env, t, q, obj, speed: float, exit_at_end: bool) -> None:  # type: ignore[no-untyped-def]
    import mujoco

    from envs.viewer import passive_viewer

    ids = env.ids
    with passive_viewer(env.model, env.data) as viewer:
        start = time.perf_counter()
        for k in range(len(t)):
            if not viewer.is_running():
                break
            env.data.qpos[ids.right.qpos] = q[k]
            env.data.qpos[ids.object_qpos : ids.object_qpos + 7] = obj[k]
            mujoco.mj_forward(env.model, env.data)
            viewer.sync()
            wait = (t[k] - t[0]) / speed - (time.perf_counter() - start)
            if wait > 0:
                time.sleep(wait)
        while viewer.is_running() and not exit_at_end:
            time.sleep(0.05)
