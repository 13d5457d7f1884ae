"""A cache on disk of sampled situation sets (``--situations N``), so that a rerun does not
sample them again.

Sampling N situations builds a scene and solves IK for every draw (for 200 situations of
``flower_past_obstacle`` that is minutes); the set is decided by the task, the count, the seed,
the scenario and the code and package versions that sample it, and by nothing else. So a set
is stored under exactly that key and reused only when all of it matches: the folder is named by
:func:`experiments.revision.code_revision` (which covers the code and
:func:`experiments.revision.dependency_versions`), and the file records the whole key and is
checked field by field when read. A set made by other code or other versions is never reused.

The key holds the count itself. Sampling is prefix-stable (the first 5 of 8 situations drawn
from a seed are the 5 drawn alone), but a longer set is not reused for a shorter one nor
extended for a longer one: the rejection sampler's budget of draws grows with the count, so a
prefix can exist where sampling the shorter set alone gives up, and extending a set would need
the generator's state inside the sampler. Serving only exact keys keeps a cached set what a
fresh sample gives, errors included.

Where: ``$FWMG_CACHE_DIR/situations`` when that variable is set, else
``$XDG_CACHE_HOME/fwmg/situations`` (``~/.cache/fwmg/situations`` by default), one folder per
code revision (delete the folders of old revisions freely). A set does not depend on the run
(its ``--out``), so every run, ``fwmg evaluate``, ``fwmg paper`` and ``fwmg generate``, shares
it. Writes are atomic; a file that cannot be read or does not match its key (corrupt,
truncated, edited) is ignored and rewritten; a cache folder that cannot be written only costs
the sampling.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from experiments import revision
from fwmg.atomic_file import write_text_atomic

if TYPE_CHECKING:
    from envs.situation import Situation

CACHE_DIR_VARIABLE = "FWMG_CACHE_DIR"
"""Environment variable naming the cache folder (default ``$XDG_CACHE_HOME/fwmg``)."""
SITUATIONS_FOLDER = "situations"
FORMAT = 1
"""Version of the file layout; a file of another layout is a miss."""


def cache_root() -> Path:
    """The project's cache folder: ``$FWMG_CACHE_DIR``, else ``$XDG_CACHE_HOME/fwmg``, else
    ``~/.cache/fwmg`` (an empty variable counts as unset, as the XDG specification says)."""
    explicit = os.environ.get(CACHE_DIR_VARIABLE)
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "fwmg"


@dataclass(frozen=True)
class SampledSetKey:
    """Everything that decides a sampled situation set's content.

    Attributes:
        task: Registered task name.
        count: Number of situations.
        seed: The run's ``--seed``.
        scenario: ``static`` or ``moving``.
    """

    task: str
    count: int
    seed: int
    scenario: str

    def fields(self) -> dict[str, Any]:
        """The key as the file records it, with the code revision and package versions."""
        return {
            "format": FORMAT,
            "task": self.task,
            "count": self.count,
            "seed": self.seed,
            "scenario": self.scenario,
            "code_revision": revision.code_revision(),
            "versions": revision.dependency_versions(),
        }

    def path(self) -> Path:
        """The file of this set under :func:`cache_root`."""
        name = f"{self.task}-{self.scenario}-seed{self.seed}-n{self.count}.json"
        return cache_root() / SITUATIONS_FOLDER / revision.code_revision() / name


def cached_situations(key: SampledSetKey, sample: Callable[[], list[Situation]]) -> list[Situation]:
    """The set ``key`` from the cache, else ``sample()`` stored under ``key`` and returned."""
    path = key.path()
    found = _read(path, key)
    if found is not None:
        return found
    situations = sample()
    payload = {**key.fields(), "situations": [s.to_dict() for s in situations]}
    try:
        write_text_atomic(path, json.dumps(payload, separators=(",", ":")) + "\n")
    except OSError:
        pass  # an unwritable cache only costs the sampling next time
    return situations


def _read(path: Path, key: SampledSetKey) -> list[Situation] | None:
    """The situations of ``path`` when it is a complete file of ``key``, else None."""
    import envs

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or any(
            data.get(name) != value for name, value in key.fields().items()
        ):
            return None
        situations = [envs.Situation.from_dict(d) for d in data["situations"]]
    except (OSError, ValueError, TypeError, KeyError):  # missing, corrupt or truncated
        return None
    if len(situations) != key.count or any(s.task != key.task for s in situations):
        return None
    return situations
