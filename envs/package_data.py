"""Where the data files shipped inside the ``envs`` package are: the MJCF models and the
situation sets.

They are package data (``envs/assets/``, ``envs/situations/``), found through
:mod:`importlib.resources`, so they are there for an editable install in the repository and
for an ordinary ``pip install`` alike. MuJoCo parses files by path and resolves the models'
relative ``<include>``s on disk, so the package must be installed as plain files (what pip
always does); a zipped install is refused with a clear error instead of a parse failure.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from envs.errors import EnvsError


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


ASSETS_DIR = package_dir("assets")
"""``envs/assets``: one folder per model (MJCF, README.md, LICENSE)."""
PANDA_XML = ASSETS_DIR / "panda" / "panda.xml"
"""The robot-only Panda (arm, hand, two finger joints): IK model and the scene's arm template."""
PANDA_SCENE_XML = ASSETS_DIR / "panda" / "scene.xml"
"""One Panda on a floor, with the home keyframe: the stand-alone model test scene."""
SITUATIONS_DIR = package_dir("situations")
"""``envs/situations``: the stored situation sets, ``<task>_<set>.json``."""
