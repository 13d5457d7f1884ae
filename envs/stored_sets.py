"""The stored situation sets by name, with their sizes and base seeds: known without MuJoCo.

The sets themselves are JSON files in ``envs/situations/`` (:func:`envs.situation_set`,
:func:`envs.moving_situation_set`); ``python -m envs.make_situation_sets`` regenerates them.
"""

from __future__ import annotations

SITUATION_SETS: dict[str, tuple[int, int]] = {
    "train": (2, 1000),
    "validation": (4, 2000),
    "random20": (20, 3000),
}
"""Set name -> (size, base seed). The seed of a set is ``[base seed, the task's situation
seed]`` (:func:`envs.situation_files.set_seed`)."""

SAMPLED_SETS: dict[str, tuple[int, int]] = {"sampled200": (200, 0)}
"""Sampled sets stored as files: set name -> (count, seed). The file ``<task>_<name>.json`` holds
what ``envs.sample_situations(task, count, numpy.random.default_rng(seed))`` draws (a test
compares its head with the sampler), so the protocol's 200-situation evaluation
(``--situations 200 --seed 0``) reads it instead of sampling (minutes for a task whose draws
are mostly rejected) and every machine evaluates the same situations, whatever its IK's last
bits."""

MOVING_SETS: dict[str, int] = {"random20": 3500}
"""Stored moving sets: the static set of that name with a motion per situation, drawn with the
seed ``[base seed, task's situation seed, situation index]`` (:mod:`envs.moving_sets`)."""
