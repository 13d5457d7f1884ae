"""Copy a demo folder keeping only each demo's first frames:
``python -m experiments.drop_frames SRC DST --keep 3``.

For the two-frame method on a task with an obstacle: its demos without frame 3 (the obstacle),
[start, source, target]; a method fitted on them sees a situation's first three frames only
(``experiments.motion.FittedMotion.n_frames``). The index is copied, each entry noting
``frames_kept``.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from fwmg.demo_file import load_demo, read_index, save_demo, write_index


def drop_frames(src: Path, dst: Path, keep: int) -> list[Path]:
    """Write the demos of ``src`` with their first ``keep`` frames into ``dst``; their paths."""
    index = read_index(src)
    dst.mkdir(parents=True, exist_ok=True)
    paths = []
    for entry in index["demos"]:
        record = load_demo(src / entry["file"])
        paths.append(
            save_demo(dst / entry["file"], dataclasses.replace(record, frames=record.frames[:keep]))
        )
    info = {k: v for k, v in index.items() if k not in ("demos", "schema_version")}
    write_index(dst, [{**e, "frames_kept": keep} for e in index["demos"]], **info)
    return paths


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.drop_frames", description=__doc__)
    p.add_argument("src", type=Path)
    p.add_argument("dst", type=Path)
    p.add_argument("--keep", type=int, default=3)
    args = p.parse_args(argv)
    for path in drop_frames(args.src, args.dst, args.keep):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
