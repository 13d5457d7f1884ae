"""Replay the "Layout:" commit (issue 27): move modules into subpackages named after their concept.

``python -m tools.layout_moves`` from the repository root, on a clean tree:

1. ``git mv`` every module of :data:`MOVES` (and the models to the top-level ``assets/``),
   creating the subpackages with a docstring ``__init__.py`` (:data:`PACKAGES`);
2. rewrites the dotted module names (``envs.episode`` -> ``envs.sim.episode``) and the file
   paths (``envs/episode.py`` -> ``envs/sim/episode.py``) in every tracked text file outside
   ``results/`` (the stored results keep the names they were made with).

Moves whose source is gone are skipped, so it can be rerun, and it can be run on a branch made
before the layout commit to bring that branch's new code to the new paths before merging. Run it
on code written before that commit only: two old modules became packages of the same name
(``envs.expert``, ``experiments.cli``), so a later bare mention of those packages would be
rewritten as if it named the old module. A few
imports of the form ``from envs import scene`` are rewritten too (:data:`FROM_IMPORT`); anything
the script cannot rewrite shows up as an import error in ``python -m mypy``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PACKAGES: dict[str, str] = {
    "envs/sim": "The simulation: the scene, the controller, an episode, a trial and its outcome.",
    "envs/expert": "The scripted expert: its plan, its settings, its checks and its recorded demos.",
    "envs/wrappers": "The standard interfaces over a task: Gymnasium and dm_env environments.",
    "experiments/cli": "The ``fwmg`` command line: its subcommands, their shared arguments and checks.",
    "fwmg/baselines": "The methods fwmg is compared against: TP-GMM (with augmentation), DMP, ablations.",
}
"""New subpackages and the first line of their ``__init__.py`` docstring."""

SIM = (
    "arm_ik contacts control control_config episode impedance indexing mink_native plan reach "
    "reach_monitor replanning scene success task_env trial trial_outcome"
).split()

MOVES: dict[str, str] = {
    **{f"envs.{m}": f"envs.sim.{m}" for m in SIM},
    "envs.expert": "envs.expert.planner",
    "envs.expert_check": "envs.expert.check",
    "envs.expert_cli": "envs.expert.cli",
    "envs.expert_config": "envs.expert.config",
    "envs.expert_run": "envs.expert.run",
    "envs.recording": "envs.expert.recording",
    "envs.teleop": "envs.teleop",  # envs/teleop.py -> envs/teleop/__init__.py (the facade)
    "envs.teleop_keymap": "envs.teleop.keymap",
    "envs.teleop_keys": "envs.teleop.keys",
    "envs.teleop_recording": "envs.teleop.recording",
    "envs.teleop_run": "envs.teleop.run",
    "envs.teleop_script": "envs.teleop.script",
    "envs.teleop_session": "envs.teleop.session",
    "envs.gym_env": "envs.wrappers.gym_env",
    "envs.dm_env": "envs.wrappers.dm_env",
    "experiments.cli": "experiments.cli.entry_point",
    "experiments.cliargs": "experiments.cli.args",
    "experiments.plan_args": "experiments.cli.plan_args",
    "experiments.method_params": "experiments.cli.method_params",
    "experiments.commands": "experiments.cli.commands",  # a package: its modules follow
    **{
        f"fwmg.{m}": f"fwmg.baselines.{m}"
        for m in "ablations augment dmp gmr tpgmm tpgmm_em".split()
    },
}
"""Old dotted module name -> new one."""

UNCHANGED_REFERENCES = (
    "experiments.cli:main",
    "-m experiments.cli",
    '"-m", "experiments.cli"',
)
"""References to an old name that still hold: ``experiments.cli`` (the package) keeps ``main``
and ``python -m experiments.cli``."""

KEEP = (
    "tools/layout_moves.py",
    "pyproject.toml",
    "envs/package_data.py",
    "experiments/revision.py",
    "tests/test_packaging.py",
)
"""Files not rewritten: this script, and those that name the installed layout (``envs/assets/``)
or the packages (``pyproject.toml``: edit its package list by hand)."""

PATHS: dict[str, str] = {"envs/assets": "assets"}
"""Old folder -> new folder, moved as a whole."""


def _path(module: str, package: bool) -> str:
    base = module.replace(".", "/")
    return f"{base}/__init__.py" if package else f"{base}.py"


def _file_moves() -> list[tuple[str, str]]:
    """(old path, new path) of every file move, in order."""
    moves = [(old, new) for old, new in PATHS.items()]
    for old, new in MOVES.items():
        if old == "experiments.commands":
            moves.append(("experiments/commands", "experiments/cli/commands"))
        elif old == new:  # the module becomes its package's __init__
            moves.append((_path(old, False), _path(new, True)))
        else:
            moves.append((_path(old, False), _path(new, False)))
    return moves


def git(*args: str) -> None:
    subprocess.run(["git", *args], cwd=ROOT, check=True)


def move_files() -> None:
    """``git mv`` each move whose source exists, then the new packages' ``__init__.py``."""
    for old, new in _file_moves():
        src, dst = ROOT / old, ROOT / new
        if not src.exists() or dst.exists():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        git("mv", old, new)
    for package, doc in PACKAGES.items():
        init = ROOT / package / "__init__.py"
        if not init.exists():
            init.parent.mkdir(parents=True, exist_ok=True)
            init.write_text(f'"""{doc}"""\n')
            git("add", str(init.relative_to(ROOT)))


def _replace(text: str, names: dict[str, str]) -> str:
    """``text`` with each old name of ``names`` (a whole word) replaced by its new one; a name
    already in its new form (``envs.expert.planner`` for ``envs.expert``) is left alone."""
    alternation = "|".join(re.escape(n) for n in sorted(names, key=len, reverse=True))
    pattern = re.compile(rf"(?<![\w./])({alternation})(?:(?<=/)|(?![\w]))")
    done = sorted(set(names.values()), key=len, reverse=True)

    def new_name(match: re.Match[str]) -> str:
        old = match.group(1)
        if any(text.startswith(n, match.start()) for n in done if n.startswith(old)):
            return old
        # ``from experiments.cli import args``: the old module is now a package of that name
        inside = {n[len(old) + 1 :].split(".")[0] for n in done if n.startswith(f"{old}.")}
        if inside and re.match(rf" import ({'|'.join(inside)})\b", text[match.end() :]):
            return old
        return names[old]

    return pattern.sub(new_name, text)


FROM_IMPORT = re.compile(r"^( *)from (envs|experiments|fwmg) import ([\w, ]+)$", re.MULTILINE)
"""A one-line ``from PACKAGE import a, b``, whose names may be moved modules."""


def _from_import(match: re.Match[str]) -> str:
    """``from envs import package_data, scene`` -> ``from envs import package_data`` and
    ``from envs.sim import scene``; ``from experiments import cli`` -> ``from experiments.cli
    import entry_point as cli``."""
    indent, package, names = match.group(1), match.group(2), match.group(3)
    by_parent: dict[str, list[str]] = {}
    for name in (n.strip() for n in names.split(",")):
        new = MOVES.get(f"{package}.{name}", f"{package}.{name}")
        parent, leaf = new.rsplit(".", 1)
        by_parent.setdefault(parent, []).append(name if leaf == name else f"{leaf} as {name}")
    return "\n".join(f"{indent}from {p} import {', '.join(n)}" for p, n in by_parent.items())


def rewrite(text: str) -> str:
    """``text`` with the moved modules' dotted names and file paths replaced."""
    protected = {ref: f"\0{i}\0" for i, ref in enumerate(UNCHANGED_REFERENCES)}
    for ref, token in protected.items():
        text = text.replace(ref, token)
    text = _replace(text, {old: new for old, new in MOVES.items() if old != new})
    paths = {
        _path(old, False): _path(new, False)
        for old, new in MOVES.items()
        if old not in ("experiments.commands", "envs.teleop")
    }
    paths["envs/teleop.py"] = "envs/teleop/__init__.py"
    paths.update({f"{old}/": f"{new}/" for old, new in PATHS.items()})
    paths["experiments/commands/"] = "experiments/cli/commands/"
    text = _replace(text, paths)
    text = FROM_IMPORT.sub(_from_import, text)
    for ref, token in protected.items():
        text = text.replace(token, ref)
    return text


def rewrite_files() -> None:
    """Rewrite every tracked text file outside ``results/`` (and this script)."""
    listed = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split()
    for name in listed:
        path = ROOT / name
        if name.startswith("results/") or name in KEEP or not path.is_file():
            continue
        if path.suffix not in (".py", ".md", ".toml", ".cfg", ".sh", "") and name != "Makefile":
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        new = rewrite(text)
        if new != text:
            path.write_text(new)


def main() -> int:
    move_files()
    rewrite_files()
    return 0


if __name__ == "__main__":
    sys.exit(main())
