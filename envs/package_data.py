"""Where the data files of ``envs`` are: the MJCF models and the situation sets.

The models are written in the top-level ``assets/`` of the repository (the project's layout) and
the build ships them in the wheel as ``envs/assets/`` (``pyproject.toml``: the package
``envs.assets`` is the folder ``assets``). The situation sets are package data of ``envs``
(``envs/situations/``). Both are found on disk: in the installed package first, then, for the
source tree (an editable install, or the repository on ``sys.path``), in ``assets/`` beside the
``envs`` folder. MuJoCo parses files by path and resolves the models' relative ``<include>``s
on disk, so the package must be installed as plain files (what pip always does); a zipped
install is refused with a clear error instead of a parse failure.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from envs.errors import EnvsError

SOURCE_ASSETS = Path(__file__).resolve().parents[1] / "assets"
"""The models' folder in the source tree: ``assets/`` beside the ``envs`` folder."""


def package_dir(name: str) -> Path:
    """The folder ``name`` inside the installed ``envs`` package, as a real path on disk.

    Raises:
        EnvsError: the package is not installed as files on disk, or has no such folder.
    """
    folder = files("envs") / name
    if not isinstance(folder, Path) or not folder.is_dir():
        raise EnvsError(
            f"envs package data {name!r} not found as a folder on disk (got {folder!s}); "
            "install fwmg with pip (not zipped) so that envs/assets and envs/situations exist"
        )
    return folder


def assets_dir() -> Path:
    """The models' folder: ``envs/assets`` of an installed wheel, else the source tree's
    top-level ``assets/``.

    Raises:
        EnvsError: neither exists as a folder on disk.
    """
    try:
        return package_dir("assets")
    except EnvsError:
        if SOURCE_ASSETS.is_dir():
            return SOURCE_ASSETS
        raise


ASSETS_DIR = assets_dir()
"""One folder per model (MJCF, README.md, LICENSE): ``assets/`` of the repository, installed as
``envs/assets``."""
PANDA_XML = ASSETS_DIR / "panda" / "panda.xml"
"""The robot-only Panda (arm, hand, two finger joints): IK model and the scene's arm template."""
PANDA_SCENE_XML = ASSETS_DIR / "panda" / "scene.xml"
"""One Panda on a floor, with the home keyframe: the stand-alone model test scene."""
SITUATIONS_DIR = package_dir("situations")
"""``envs/situations``: the stored situation sets, ``<task>_<set>.json``."""
