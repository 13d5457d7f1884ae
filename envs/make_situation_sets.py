"""Regenerate the stored situation sets: ``python -m envs.make_situation_sets [SET ...]``
(default: every set), then the moving sets from the static ones."""

from __future__ import annotations

import sys

from envs.moving_sets import generate_moving_sets
from envs.sampling import generate_situation_sets

if __name__ == "__main__":
    for path in generate_situation_sets(names=sys.argv[1:] or None):
        print(path)
    for path in generate_moving_sets():  # from the stored static sets
        print(path)
