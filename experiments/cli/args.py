"""Shared options and input checks of the ``fwmg`` subcommands.

Every check raises :class:`experiments.errors.UsageError` (exit code 2) with a message that
says what was wrong and what is valid.
"""

from __future__ import annotations

import argparse
import os
import sys
import uuid
from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path

from experiments.cli.method_params import Params, parse_method_params
from experiments.errors import UsageError

DEFAULT_OUT = "results"


def add_seed(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")


OUT_RULE = "--out is a folder where a command writes several files, a file where it writes one"
"""The one rule of ``--out``, said in every ``--help`` that has it."""


def add_out_folder(
    p: argparse.ArgumentParser,
    default: str | None = DEFAULT_OUT,
    what: str = "",
    required: bool = False,
) -> None:
    """``--out FOLDER`` of a command that writes several files."""
    shown = f"; default {default}" if default is not None else ""
    p.add_argument(
        "--out",
        default=default,
        required=required,
        metavar="FOLDER",
        help=f"output folder{what}{shown} ({OUT_RULE})",
    )


def add_out_file(
    p: argparse.ArgumentParser, suffix: str, default: str | None = None, what: str = ""
) -> None:
    """``--out FILE`` of a command that writes one file (``suffix``: its kind, e.g. ``.npz``)."""
    shown = f"; default {default}" if default is not None else ""
    p.add_argument(
        "--out",
        default=default,
        required=default is None,
        metavar="FILE",
        help=f"output {suffix} file{what}{shown} ({OUT_RULE})",
    )


def add_jobs(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="worker processes for trials (default: the number of cores; 1 runs inline)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run trials on a Dask cluster at ADDRESS (needs the 'dask' extra)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


METHOD_PATH_HELP = (
    "a name from `fwmg list`, or package.module:ClassName for a method of your own (importable "
    "here and in the workers: installed, on PYTHONPATH, or in the current folder)"
)


def add_method(
    p: argparse.ArgumentParser,
    several: bool = False,
    default: str | None = None,
    required: bool = False,
    flag: str = "--method",
    aliases: Sequence[str] = (),
) -> None:
    """``--method`` (one, or with ``several`` a comma list or ``all``) and the repeatable
    ``--method-param NAME=VALUE`` passed to the method's constructor."""
    what = "method, comma list of methods, or all" if several else "method"
    shown = f"; default {default}" if default is not None else ""
    p.add_argument(
        flag,
        *aliases,
        dest="method",
        default=default,
        required=required,
        help=f"{what}: {METHOD_PATH_HELP}{shown}",
    )
    p.add_argument(
        "--method-param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="constructor argument of the method, repeatable; VALUE is read as JSON when it is "
        '(12, 4.5, true, null, [1,2], {"a": 1}), else as text',
    )


def method_params(args: argparse.Namespace) -> Params:
    """The typed ``--method-param`` pairs (:mod:`experiments.cli.method_params`)."""
    return parse_method_params(getattr(args, "method_param", None))


def check_method_params(methods: Sequence[str], params: Params, task: str) -> None:
    """Build each method with ``params`` once, so that a parameter it does not take fails here,
    before any trial, instead of as a failed fit in every trial."""
    if not params:
        return
    from experiments.expert_method import EXPERT_METHOD
    from experiments.protocol import make_method

    for m in methods:
        if m == EXPERT_METHOD:
            continue  # the expert takes no parameters
        try:
            make_method(m, task, 0, **dict(params))
        except Exception as exc:
            given = ", ".join(f"{k}={v!r}" for k, v in params)
            raise UsageError(
                f"method {m!r} cannot be built with --method-param {given}: "
                f"{type(exc).__name__}: {exc}"
            ) from None


def task_names() -> list[str]:
    import envs

    return list(envs.task_names())


def method_names() -> list[str]:
    import fwmg

    return list(fwmg.method_names())


def _split(value: str) -> list[str]:
    return [v.strip() for v in value.split(",") if v.strip()]


def _resolve_names(
    value: str | None, default: Sequence[str] | None, valid: list[str], what: str
) -> list[str]:
    """Names from ``N``, ``N1,N2`` or ``all`` among ``valid``; ``what`` names them in errors."""
    if value is None:
        return list(default) if default is not None else valid
    names = valid if value == "all" else _split(value)
    if not names:
        raise UsageError(f"no {what} given; valid {what}s are {', '.join(valid)} (or all).")
    for n in names:
        if n not in valid:
            raise UsageError(
                f"unknown {what} {n!r}; valid {what}s are {', '.join(valid)} (or all)."
            )
    return names


def resolve_tasks(value: str | None, default: Sequence[str] | None = None) -> list[str]:
    """Task names from ``T``, ``T1,T2`` or ``all``; unknown names list the valid ones."""
    return _resolve_names(value, default, task_names(), "task")


def add_current_folder_to_path() -> None:
    """Make a method module in the current folder importable, here and in the spawned workers
    (which copy this ``sys.path``), without letting a project's own ``envs/`` or
    ``experiments/`` there hide fwmg's: the folder that holds fwmg's packages is put first, and
    the current folder goes last, as a fallback."""
    # fwmg, envs and experiments are installed side by side: their parent folder is one
    root = str(Path(__file__).resolve().parents[2])  # <root>/experiments/cli/args.py
    if root in sys.path:
        sys.path.remove(root)
    sys.path.insert(0, root)
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)


def _load_method(name: str) -> str:
    """``name`` after checking that it designates a method (import paths are imported)."""
    import fwmg
    from fwmg.methods import is_import_path

    if is_import_path(name):
        add_current_folder_to_path()
    try:
        fwmg.get_method_spec(name)
    except fwmg.UnknownMethodError as exc:
        raise UsageError(str(exc)) from None
    return name


def resolve_methods(value: str | None, default: Sequence[str] | None = None) -> list[str]:
    """Method names from ``M``, ``M1,M2`` or ``all`` (registered and installed plug-in
    methods); each ``M`` may be an import path ``package.module:ClassName``, or ``expert``
    (the scripted expert re-planned in each situation, ``experiments.expert_method``; not in
    ``all``). Unknown names and paths that cannot be loaded say what was wrong."""
    from experiments.expert_method import EXPERT_METHOD  # its planner loads scipy: not at start-up

    if value is None:
        return list(default) if default is not None else method_names()
    names = method_names() if value == "all" else _split(value)
    if not names:
        raise UsageError(
            f"no method given; valid methods are {', '.join(method_names())} (or all)."
        )
    return [n if n == EXPERT_METHOD else _load_method(n) for n in dict.fromkeys(names)]


def parse_situations(value: str) -> str | int:
    """``random20``, ``validation``, ``train`` or a positive count of sampled situations."""
    from experiments.protocol import SITUATION_SETS

    if value in SITUATION_SETS:
        return value
    try:
        n = int(value)
    except ValueError:
        raise UsageError(
            f"--situations must be one of {', '.join(SITUATION_SETS)} or a positive count, "
            f"got {value!r}."
        ) from None
    if n <= 0:
        raise UsageError(f"--situations count must be positive, got {n}.")
    return n


def positive(value: int | None, option: str, allow_none: bool = True) -> int | None:
    """``value`` if it is a positive integer (or None when allowed)."""
    if value is None and allow_none:
        return None
    if value is None or value <= 0:
        raise UsageError(f"{option} must be a positive integer, got {value}.")
    return value


def writable_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Create ``path`` if needed and check that files can be written in it."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{option} {str(p)!r} is a file, not a folder; give a folder.")
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / f".write-test-{uuid.uuid4().hex}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise UsageError(
            f"{option} {str(p)!r} is not a writable folder: {exc.strerror or exc}."
        ) from None
    return p


def writable_file(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check that ``path`` (a file) can be written: its folder is writable."""
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{option} {str(p)!r} is a folder; give a file name.")
    writable_dir(p.parent if str(p.parent) else ".", option)
    return p


def demo_files(folder: Path, task: str | None = None, set_name: str | None = None) -> list[str]:
    """Demo files of a folder: those its ``index.json`` lists (of ``task`` when given, and of
    ``set_name`` when the task has demos of several sets; ``train`` then means every set but
    ``validation`` and ``pool``, e.g. expert and teleoperated demos together), else its
    ``*.npz`` sorted."""
    from fwmg import DemoFileError
    from fwmg.demo_file import read_index

    if not (folder / "index.json").exists():
        return [str(p) for p in sorted(folder.glob("*.npz"))]
    try:
        index = read_index(folder)
    except DemoFileError as exc:
        raise UsageError(str(exc)) from None
    entries = [
        e
        for e in index["demos"]
        if task is None or e.get("task", index.get("task")) in (None, task)
    ]
    sets = sorted({str(e.get("set", index.get("set"))) for e in entries})
    if len(sets) > 1 and set_name == "train":
        # Training demos: every set but the protocol's held-out ones (e.g. train + teleop).
        held_out = ("validation", "pool")
        return [
            str(folder / e["file"])
            for e in entries
            if e.get("set", index.get("set")) not in held_out
        ]
    if len(sets) > 1:
        if set_name not in sets:
            raise UsageError(
                f"{folder} holds demos of {task or 'its task'} from the sets {', '.join(sets)}; "
                f"give the folder of one set (record them into separate --out folders)."
            )
        entries = [e for e in entries if e.get("set", index.get("set")) == set_name]
    return [str(folder / e["file"]) for e in entries]


def resolve_demo_folder(
    root: str | os.PathLike[str], task: str, set_name: str = "train", minimum: int = 2
) -> list[str]:
    """The validated demo files of ``task`` in a ``--demos`` folder.

    ``root`` is a demos folder in the layout of :mod:`experiments.demos` (the files in
    ``root/<task>/<set_name>``), or one such set folder itself (``index.json`` and ``.npz``
    files). Every file is loaded and validated; a corrupt one is named in the error.
    """
    import fwmg
    from experiments.demos import demo_set_folder

    base = Path(root)
    if not base.is_dir():
        raise UsageError(f"demo folder {str(base)!r} does not exist (--demos).")
    for folder in (demo_set_folder(base, task, set_name), base):
        files = demo_files(folder, task, set_name) if folder.is_dir() else []
        if files:
            break
    else:
        raise UsageError(
            f"no {set_name} demos of {task!r} in {str(base)!r}: a demos folder holds them in "
            f"{task}/{set_name}/ (index.json + .npz files); record some with "
            f"`fwmg record --task {task} --set {set_name} --out {base}`."
        )
    for f in files:
        try:
            record = fwmg.load_demo(f)
        except fwmg.DemoFileError as exc:
            msg = str(exc)
            raise UsageError(msg if f in msg else f"{f}: {msg}") from None
        if record.metadata.get("task") not in (None, task):
            raise UsageError(
                f"{f} is a demo of {record.metadata.get('task')!r}, not of {task!r}; "
                "give a folder of this task's demos."
            )
    if len(files) < minimum:
        raise UsageError(
            f"{str(folder)!r} holds {len(files)} demo(s) of {task!r}; at least {minimum} are needed."
        )
    return files


def executor_from_args(args: argparse.Namespace) -> tuple[Executor | None, int]:
    """The executor and job count the options ask for (an executor only for ``--scheduler``)."""
    from experiments.runner import dask_executor, default_jobs

    jobs = positive(args.jobs, "--jobs") or default_jobs()
    if getattr(args, "scheduler", None):
        return dask_executor(args.scheduler), jobs
    return None, jobs


def progress_enabled(args: argparse.Namespace) -> bool:
    return not getattr(args, "no_progress", False)


def resolve_task(value: str) -> str:
    """Exactly one known task name."""
    valid = task_names()
    if value not in valid:
        raise UsageError(f"unknown task {value!r}; valid tasks are {', '.join(valid)}.")
    return value


def resolve_method(value: str) -> str:
    """Exactly one method: a name from ``fwmg list`` or an import path."""
    if value == "all" or "," in value:
        raise UsageError(f"give one method here, got {value!r}.")
    return _load_method(value)
