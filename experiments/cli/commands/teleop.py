"""``fwmg teleop``: demonstrate a task yourself with the keyboard and mouse in the viewer."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from experiments.cli import args as cliargs
from experiments.errors import UsageError

if TYPE_CHECKING:
    from envs.situation import Situation


KEYS_EPILOG = "keys: (the key map and the key script format)"
"""The epilog's placeholder, replaced by the key map when the help is printed (the key map lives
in ``envs``, which loads MuJoCo: not worth it for a parser that may never print it)."""


class _KeyMapHelpFormatter(argparse.RawDescriptionHelpFormatter):
    def add_text(self, text: str | None) -> None:
        if text == KEYS_EPILOG:
            from envs.teleop import KEY_SCRIPT_FORMAT, key_map_text

            text = "keys:\n" + key_map_text() + "\n\n" + KEY_SCRIPT_FORMAT
        super().add_text(text)


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "teleop",
        help="teleoperate the right arm in the viewer and record demos",
        description="Open the MuJoCo viewer on a situation of the task; move the right hand's "
        "target with the keys below (or drag it with the mouse), record, and save demos in the "
        "same file format as `fwmg record` (one .npz per demo plus index.json). Needs a display "
        "(or --headless with --keys).",
        epilog=KEYS_EPILOG,
        formatter_class=_KeyMapHelpFormatter,
    )
    p.add_argument("--task", default="flower_in_vase", help="task name (default flower_in_vase)")
    cliargs.add_out_folder(
        p,
        "demos",
        ", a demos folder: the demos go to FOLDER/<task>/train/ (marked teleop), "
        "which every --demos reads",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the situation sampler")
    p.add_argument(
        "--situation",
        default=None,
        metavar="SET:INDEX",
        help="start in a stored situation, e.g. train:0 (sets: train, validation, random20); "
        "default: sampled from --seed",
    )
    p.add_argument(
        "--keys", default=None, metavar="FILE", help="play this key script (format below)"
    )
    p.add_argument(
        "--headless",
        action="store_true",
        help="no window: play --keys through the same key handling, then exit",
    )
    p.add_argument(
        "--log-events",
        default=None,
        metavar="FILE",
        help="write a JSON-lines trace: one line per handled key with the target pose, "
        "gripper, step size and recording state",
    )
    p.set_defaults(func=run)


def _situation(task: str, text: str | None) -> Situation | None:
    import envs

    if text is None:
        return None
    name, _, index = text.partition(":")
    try:
        situations = envs.situation_set(task, name)
    except envs.EnvsError as exc:
        raise UsageError(f"--situation {text!r}: {exc}") from None
    if not index.isdigit() or int(index) >= len(situations):
        raise UsageError(
            f"--situation {text!r}: expected SET:INDEX with INDEX in 0..{len(situations) - 1}, "
            "e.g. train:0."
        )
    return situations[int(index)]


def run(args: argparse.Namespace) -> int:
    import envs
    from envs.teleop import (
        EventLog,
        KeyScriptError,
        NoDisplayError,
        TeleopController,
        load_key_script,
        run_headless,
        run_viewer,
    )
    from experiments.demos import demo_set_folder

    if args.task not in envs.task_names():
        raise UsageError(f"unknown task {args.task!r}; valid tasks are {envs.task_names()}.")
    if args.headless and args.keys is None:
        raise UsageError("--headless plays a key script: give --keys FILE.")
    try:
        presses = None if args.keys is None else load_key_script(args.keys)
    except KeyScriptError as exc:
        raise UsageError(str(exc)) from None
    situation = _situation(args.task, args.situation)
    folder = demo_set_folder(args.out, args.task, "train")
    log = None if args.log_events is None else EventLog(args.log_events)

    def make() -> TeleopController:
        controller = TeleopController(
            args.task, folder, seed=args.seed, situation=situation, on_event=log
        )
        if presses is not None:
            controller.play(presses)
        return controller

    try:
        controller = run_headless(make(), ()) if args.headless else run_viewer(make)
    except NoDisplayError as exc:
        raise UsageError(str(exc)) from None
    finally:
        if log is not None:
            log({"event": "end"})
            log.close()
    for path in controller.saved:
        print(f"saved {path}")
    return 0
