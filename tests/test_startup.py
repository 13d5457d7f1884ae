"""The command line answers at once: parsing arguments loads neither MuJoCo, matplotlib, numba
nor the methods, ``fwmg list`` loads no simulation, and ``import fwmg`` and ``import envs`` defer
every name to its first use."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import fwmg

HEAVY = (
    "mujoco",
    "matplotlib",
    "numba",
    "numpy",
    "scipy",
    "envs",
    "gymnasium",
)
"""What a command line that only parses its arguments must not import."""

NOT_IN_A_LISTING = (
    "mujoco",
    "mink",
    "scipy",
    "matplotlib",
    "numba",
    "gymnasium",
    "envs.registry",
    "numpy",
)
"""What ``fwmg list`` and the light names of ``envs`` (task names, Gymnasium ids, set names)
must not import."""

ROOT = Path(__file__).resolve().parents[1]


def _imported_after(code: str, heavy: tuple[str, ...] = HEAVY) -> list[str]:
    probe = f"{code}\nimport sys\nprint(sorted(m for m in {heavy!r} if m in sys.modules))\n"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return list(ast.literal_eval(out.stdout.strip().splitlines()[-1]))


def test_importing_the_command_line_imports_nothing_heavy() -> None:
    assert _imported_after("import experiments.cli.entry_point") == []


@pytest.mark.parametrize(
    "argv",
    [["--version"], ["--help"], ["evaluate", "--jobs", "x"], ["paper", "--help"], ["list", "x"]],
)
def test_parsing_arguments_imports_nothing_heavy(argv: list[str]) -> None:
    code = (
        "import contextlib, io\n"
        "from experiments.cli.entry_point import build_parser\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        "    try:\n"
        f"        build_parser().parse_args({argv!r})\n"
        "    except SystemExit:\n"
        "        pass\n"
    )
    assert _imported_after(code) == []


def test_fwmg_list_loads_neither_simulation_nor_numpy_and_lists_the_registry() -> None:
    code = (
        "import contextlib, io, json, sys\n"
        "from experiments.cli.entry_point import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        "    code = main(['list'])\n"
        f"print(json.dumps([code, out.getvalue(), [m for m in {NOT_IN_A_LISTING!r} if m in sys.modules]]))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    code, listing, imported = json.loads(run.stdout)
    assert code == 0 and imported == []

    import envs
    from envs.moving_sets import MOVING_SETS
    from envs.registry import TASKS
    from envs.stored_sets import SITUATION_SETS

    tasks = "".join(f"  {t:<20} gymnasium.make({envs.gym_id(t)!r})\n" for t in TASKS)
    assert listing.startswith(f"tasks:\n{tasks}methods:\n")
    assert f"situation sets: {', '.join(SITUATION_SETS)} (or N" in listing
    assert f"(moving: {', '.join(MOVING_SETS)} stored" in listing


def test_a_reader_that_stops_reading_gets_no_traceback_and_no_error() -> None:
    """``fwmg list | head``: the pipe's read end is closed before the command writes, so its
    first write fails; the command says nothing and exits 141 (128 + SIGPIPE)."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "experiments.cli", "list"],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    finally:
        os.close(write_end)
    assert done.returncode == 141
    assert done.stderr == ""


def test_an_unknown_task_is_refused_before_the_simulation_loads() -> None:
    code = (
        "import contextlib, io\n"
        "from experiments.cli.entry_point import main\n"
        "err = io.StringIO()\n"
        "with contextlib.redirect_stderr(err):\n"
        "    assert main(['evaluate', '--task', 'nope']) == 2\n"
        "assert \"unknown task 'nope'; valid tasks are\" in err.getvalue(), err.getvalue()\n"
    )
    assert _imported_after(code, NOT_IN_A_LISTING) == []


def test_the_light_names_of_envs_load_neither_simulation_nor_numpy() -> None:
    code = (
        "import envs\n"
        "envs.task_names(), envs.gym_id('flower_in_vase'), envs.GYM_IDS\n"
        "envs.SITUATION_SETS, envs.MOVING_SETS, envs.UnknownTaskError\n"
    )
    assert _imported_after(code, NOT_IN_A_LISTING) == []


def test_the_teleop_help_still_prints_the_key_map() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "experiments.cli", "teleop", "--help"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    assert "key script (--keys FILE)" in out.stdout
    assert "keys: (the key map" not in out.stdout


def test_import_fwmg_is_lazy() -> None:
    assert _imported_after("import fwmg") == []
    assert _imported_after("import fwmg; fwmg.ORIENTATION_RULES; fwmg.FitError") == []


def _type_checking_imports(package: str = "fwmg") -> dict[str, tuple[str, ...]]:
    tree = ast.parse((ROOT / package / "__init__.py").read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If))
    imports: dict[str, tuple[str, ...]] = {}
    for node in block.body:
        assert isinstance(node, ast.ImportFrom) and node.module is not None
        imports[node.module] = imports.get(node.module, ()) + tuple(a.name for a in node.names)
    return imports


def test_the_lazy_names_are_the_type_checked_ones_and_all_resolve() -> None:
    assert _type_checking_imports() == fwmg.EXPORTS
    names = [name for names in fwmg.EXPORTS.values() for name in names]
    assert sorted(names) == sorted(fwmg.__all__)
    for module, module_names in fwmg.EXPORTS.items():
        defining = sys.modules.get(module) or __import__(module, fromlist=["_"])
        for name in module_names:
            assert getattr(fwmg, name) is getattr(defining, name)
    assert set(fwmg.__all__) <= set(dir(fwmg))
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        _ = fwmg.nonexistent  # type: ignore[attr-defined]


def test_the_lazy_names_of_envs_are_the_type_checked_ones_and_all_resolve() -> None:
    import envs

    lazy = {**envs.EXPORTS, **envs.OPTIONAL_EXPORTS}
    assert _type_checking_imports("envs") == lazy
    names = [name for names in envs.EXPORTS.values() for name in names]
    assert len(set(names)) == len(names) and set(names) <= set(envs.__all__)
    for module, module_names in envs.EXPORTS.items():
        defining = __import__(module, fromlist=["_"])
        for name in module_names:
            assert getattr(envs, name) is getattr(defining, name)
    for name in envs.__all__:  # the eager ones too
        assert getattr(envs, name) is not None
    assert set(envs.__all__) | {"dm_env_for", "TaskDmEnv"} <= set(dir(envs))
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        _ = envs.nonexistent  # type: ignore[attr-defined]


def test_the_orientation_rule_names_name_the_rules() -> None:
    from fwmg.orientation import _RULES

    assert tuple(_RULES) == fwmg.ORIENTATION_RULES
