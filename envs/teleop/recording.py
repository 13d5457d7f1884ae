"""Teleop recordings: the samples of a session and the demo files they are saved as.

A recording holds, at the control rate, exactly what the expert's demos hold
(``fwmg.demo_file``), with ``metadata["source"] = "teleop"``. Demos are saved as
``{task}_teleop_{k:03d}.npz`` (the next free ``k``) and listed in the folder's ``index.json``.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from envs.expert.recording import append_to_index
from fwmg.demo_file import DemoRecord, read_index, save_demo
from fwmg.errors import DemoFileError
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.situation import Situation

Vec = NDArray[np.float64]


@dataclass
class TeleopSamples:
    """Recorded samples, one list per demo-file array."""

    time: list[float]
    tcp_positions: list[Vec]
    tcp_orientations: list[Vec]
    gripper_command: list[float]
    gripper_width: list[float]
    joint_positions: list[Vec]
    object_poses: list[Vec]

    @classmethod
    def empty(cls) -> TeleopSamples:
        return cls([], [], [], [], [], [], [])

    def __len__(self) -> int:
        return len(self.time)


def teleop_record(
    samples: TeleopSamples,
    frames: list[Frame],
    task: str,
    situation: Situation,
    seed: int,
) -> DemoRecord:
    """The demo record (``source`` ``"teleop"``) of a recording.

    Args:
        samples: The recording.
        frames: The demo's frames: the TCP's frame where the recording started, then the
            scene's.
        task, situation, seed: Recorded in the metadata.

    Raises:
        DemoFileError: With fewer than two samples.
    """
    if len(samples) < 2:
        raise DemoFileError(
            "nothing recorded yet: press R to start recording, move, press R again."
        )
    s = samples
    metadata = {
        "task": task,
        "situation": situation.to_dict(),
        "source": "teleop",
        "seed": seed,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    return DemoRecord(
        time=np.array(s.time),
        tcp_positions=np.array(s.tcp_positions),
        tcp_orientations=np.array(s.tcp_orientations),
        gripper_command=np.array(s.gripper_command),
        gripper_width=np.array(s.gripper_width),
        joint_positions=np.array(s.joint_positions),
        object_poses=np.array(s.object_poses),
        frames=frames,
        metadata=metadata,
    )


def save_teleop_demo(out_dir: Path, task: str, situation: Situation, record: DemoRecord) -> Path:
    """Save ``record`` as the next ``{task}_teleop_{k:03d}.npz`` of ``out_dir`` and add it to
    the folder's ``index.json``; returns its path."""
    try:
        entries = read_index(out_dir)["demos"]
    except DemoFileError:
        entries = []
    prefix = f"{task}_teleop_"
    k = sum(str(e["file"]).startswith(prefix) for e in entries)
    while (out_dir / f"{prefix}{k:03d}.npz").exists():
        k += 1
    name = f"{prefix}{k:03d}.npz"
    path = save_demo(out_dir / name, record)
    entry = {
        "file": name,
        "situation": situation.to_dict(),
        "n_samples": len(record),
        "duration_s": float(record.time[-1] - record.time[0]),
    }
    append_to_index(out_dir, task, "teleop", entry)
    return path
