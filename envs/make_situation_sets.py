"""Regenerate the stored situation sets: ``python -m envs.make_situation_sets``."""

from __future__ import annotations

from envs.sampling import generate_situation_sets

if __name__ == "__main__":
    for path in generate_situation_sets():
        print(path)
