"""The IK of a plan check, kept for the trial of the same plan: the trial's IK is not run twice.

The trial's differential IK is open loop on ``q_d`` (``envs.sim.arm_ik``): its ticks are a pure
function of the robot model, the start configuration, the arm's base pose, the controller
settings, the tick and the commanded poses. The plan check (``envs.sim.plan_check``) runs that
very IK over the plan's poses; the trial that executes the chosen plan then ran it again.
:func:`record` keeps the check's ticks under a digest of all those inputs, and
:func:`replay_for` hands them to an ``ArmIK`` about to follow the same poses (``ArmIK.replay``):
its ticks are then the recorded ones, bit for bit, and it goes on with its own solver where the
record ends (e.g. the trial's settling after the plan). Records live in this process, the
latest :data:`MAX_RECORDS` of them.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from envs.sim.arm_ik import ArmIK

MAX_RECORDS = 64
"""Records kept per process (a trial's check records one per candidate plan)."""


@dataclass(frozen=True, eq=False)
class IKRecord:
    """The first ``n`` ticks of an IK run.

    Attributes:
        q: (n, nq) the IK model's configuration after each tick.
        qd: (n, 7) the arm's desired joint velocity of each tick.
        errors: (n, 2) the (position m, rotation rad) error each tick returned.
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    errors: NDArray[np.float64]

    @property
    def n(self) -> int:
        return int(self.errors.shape[0])


_RECORDS: OrderedDict[bytes, IKRecord] = OrderedDict()
_LOCK = threading.Lock()


def ik_key(
    ik: ArmIK, dt: float, target_pos: NDArray[np.float64], target_quat: NDArray[np.float64]
) -> bytes:
    """Digest of what decides the ticks of ``ik`` (fresh, before its first tick) over the
    poses ``target_pos`` (N, 3), ``target_quat`` (N, 4) at tick ``dt``."""
    h = hashlib.sha256()
    h.update(repr((ik.model_path, ik.tcp_site, ik.config, float(dt))).encode())
    base = None if ik._base_inv is None else ik._base_inv.wxyz_xyz
    for a in (ik._qpos, base, target_pos, target_quat):
        if a is None:
            h.update(b"none")
            continue
        arr = np.ascontiguousarray(a, dtype=np.float64)
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
    return h.digest()


class IKRecorder:
    """Keeps the ticks of one IK run (at most ``capacity``) for :func:`record`."""

    def __init__(self, ik: ArmIK, capacity: int) -> None:
        self.ik = ik
        self.q = np.empty((capacity, ik._qpos.shape[0]))
        self.qd = np.empty((capacity, 7))
        self.errors = np.empty((capacity, 2))
        self.n = 0

    def tick(self, e_pos: float, e_rot: float) -> None:
        """Keep the tick just made (it returned ``(e_pos, e_rot)``), while there is room."""
        k = self.n
        if k < self.errors.shape[0]:
            self.q[k] = self.ik._qpos
            self.qd[k] = self.ik.qd
            self.errors[k] = e_pos, e_rot
            self.n = k + 1

    def record(self, key: bytes) -> None:
        """Store the ticks kept so far under ``key`` (:func:`ik_key` of the run's start)."""
        if self.n:
            n = self.n
            record(key, IKRecord(self.q[:n].copy(), self.qd[:n].copy(), self.errors[:n].copy()))


def record(key: bytes, rec: IKRecord) -> None:
    """Keep ``rec`` under ``key``, dropping the oldest records beyond :data:`MAX_RECORDS`."""
    with _LOCK:
        old = _RECORDS.get(key)
        if old is None or old.n < rec.n:
            _RECORDS[key] = rec
        _RECORDS.move_to_end(key)
        while len(_RECORDS) > MAX_RECORDS:
            _RECORDS.popitem(last=False)


def replay_for(key: bytes) -> IKRecord | None:
    """The record stored under ``key``, or None."""
    with _LOCK:
        return _RECORDS.get(key)


def clear() -> None:
    """Forget every record of this process."""
    with _LOCK:
        _RECORDS.clear()
