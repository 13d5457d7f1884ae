"""What a trial did: its log at the control rate (:class:`TrialLog`) and its outcome
(:class:`TrialOutcome`), built from an episode's raw rows (:func:`log_from_rows`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs.sim.contacts import ContactEvent
from envs.sim.failure_stage import row_stage
from fwmg.quaternion import WXYZ_FROM_XYZW, continuous, normalise

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds


def _floats(a: NDArray[np.float64]) -> list[Any]:
    return np.asarray(a, dtype=np.float64).tolist()


@dataclass(frozen=True, eq=False)
class TrialLog:
    """The executed trial at the control rate (K rows).

    Attributes:
        time: (K,) s.
        tcp_pos: (K, 3) right TCP position, world.
        tcp_quat: (K, 4) right TCP orientation, wxyz.
        gripper_cmd: (K,) gripper command, 0 open / 1 closed.
        gripper_width: (K,) opening between the right pads (finger joint sum), m.
        q: (K, 7) right arm joint positions, rad.
        object_pose: (K, 7) carried object position and wxyz quaternion, world.
        target_pos: (K, 3) commanded TCP position (plan, then retreat), world.
        target_quat: (K, 4) commanded TCP orientation, wxyz.
    """

    time: NDArray[np.float64]
    tcp_pos: NDArray[np.float64]
    tcp_quat: NDArray[np.float64]
    gripper_cmd: NDArray[np.float64]
    gripper_width: NDArray[np.float64]
    q: NDArray[np.float64]
    object_pose: NDArray[np.float64]
    target_pos: NDArray[np.float64]
    target_quat: NDArray[np.float64]

    FIELDS = (
        "time",
        "tcp_pos",
        "tcp_quat",
        "gripper_cmd",
        "gripper_width",
        "q",
        "object_pose",
        "target_pos",
        "target_quat",
    )

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def get(self, name: str, default: Any = None) -> Any:
        return getattr(self, name, default) if name in self.FIELDS else default

    def to_dict(self) -> dict[str, list[Any]]:
        return {name: _floats(getattr(self, name)) for name in self.FIELDS}


@dataclass(frozen=True, eq=False)
class TrialOutcome:
    """What a trial did.

    Attributes:
        task: Task name.
        success: Whether the success predicate held.
        reason: None on success, else one of ``envs.sim.success.FAILURE_REASONS``.
        contact: The first offending contact (or None).
        log: The executed trajectory at the control rate.
        tracking_error: Summary of the TCP error against the commanded pose over the plan
            (``rms_m``, ``max_m``, ``rms_rad``, ``max_rad``) and of the IK's own error, the
            distance between the plan's pose and the IK solution's, over the control ticks
            (``ik_max_m``, ``ik_max_rad``, 95th percentiles ``ik_p95_m``, ``ik_p95_rad``).
        wall_time_s: Wall-clock duration of the trial (simulation only, the scene build
            excluded: ``build_time_s``).
        sim_time_s: Simulated duration.
        plan_duration_s: Duration of the timed plan.
        events: Grasp / lift-off / release / loss times (``ContactHistory.to_dict``).
        detail: A sentence on why the trial failed (or None).
        build_time_s: Wall time to build the scene and the controller.
        stage: (in :meth:`to_dict`) the stage of the first failure
            (``envs.sim.failure_stage``), None on success.
        replan: With online re-generation (``envs.sim.replanning``), its rate, number of replans,
            latency and largest plan change; None for an open-loop trial.
    """

    task: str
    success: bool
    reason: str | None
    contact: ContactEvent | None
    log: TrialLog
    tracking_error: dict[str, float]
    wall_time_s: float
    sim_time_s: float
    plan_duration_s: float
    events: dict[str, Any]
    detail: str | None = None
    build_time_s: float = 0.0
    replan: dict[str, Any] | None = None

    def to_dict(self, include_log: bool = True) -> dict[str, Any]:
        """JSON-safe dict (no NaN: the log holds finite rows only)."""
        out: dict[str, Any] = {
            "task": self.task,
            "success": self.success,
            "reason": self.reason,
            "contact": None if self.contact is None else self.contact.to_dict(),
            "tracking_error": dict(self.tracking_error),
            "wall_time_s": self.wall_time_s,
            "sim_time_s": self.sim_time_s,
            "plan_duration_s": self.plan_duration_s,
            "events": self.events,
            "detail": self.detail,
            "build_time_s": self.build_time_s,
        }
        out["stage"] = row_stage(out)
        if self.replan is not None:  # open-loop outcomes keep their dicts
            out["replan"] = dict(self.replan)
        if include_log:
            out["log"] = self.log.to_dict()
        return out

    def same_result(self, other: TrialOutcome) -> bool:
        """Identical outcome and log (wall times aside): the determinism check."""
        a, b = self.to_dict(), other.to_dict()
        for d in (a, b):
            d.pop("wall_time_s")
            d.pop("build_time_s")
            for timing in ("latency_median_ms", "latency_p99_ms"):
                d.get("replan", {}).pop(timing, None)
        return a == b


@dataclass(frozen=True, eq=False)
class EpisodeRows:
    """Raw per-tick copies of the first ``rows`` ticks (the state at the start of each tick).

    Attributes:
        time: (K,) simulation time, s.
        qpos: (K, nq) full ``qpos``.
        tcp_pos: (K, 3) right TCP position, world.
        tcp_mat: (K, 9) right TCP rotation matrix, row-major.
        gripper_cmd: (K,) gripper command of the tick, 0 open / 1 closed.
        target_pos: (K, 3) commanded TCP position (NaN for joint commands).
        target_quat: (K, 4) commanded TCP orientation, wxyz (NaN for joint commands).
    """

    time: NDArray[np.float64]
    qpos: NDArray[np.float64]
    tcp_pos: NDArray[np.float64]
    tcp_mat: NDArray[np.float64]
    gripper_cmd: NDArray[np.float64]
    target_pos: NDArray[np.float64]
    target_quat: NDArray[np.float64]


def log_from_rows(rows: EpisodeRows, ids: SceneIds) -> TrialLog:
    """The ``TrialLog`` of an episode's raw rows."""
    quat = Rotation.from_matrix(rows.tcp_mat.reshape(-1, 3, 3)).as_quat()
    quat = continuous(normalise(quat[:, WXYZ_FROM_XYZW]), positive_first=False)
    qpos = rows.qpos
    oq = ids.object_qpos
    return TrialLog(
        time=rows.time.copy(),
        tcp_pos=rows.tcp_pos.copy(),
        tcp_quat=quat,
        gripper_cmd=rows.gripper_cmd.copy(),
        gripper_width=qpos[:, ids.right.finger_qpos].sum(axis=1),
        q=qpos[:, ids.right.qpos].copy(),
        object_pose=qpos[:, oq : oq + 7].copy(),
        target_pos=rows.target_pos.copy(),
        target_quat=rows.target_quat.copy(),
    )
