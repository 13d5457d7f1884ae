"""Reachability: mink IK of one Panda (robot-only model) to a TCP pose in the world.

The IK runs on ``assets/panda/panda.xml`` alone (arm, hand, two finger joints), so no object
or other arm is part of the problem; a world pose is first expressed in the arm's base frame (both
bases have the world's orientation). Iterated differential IK: ``FrameTask`` on the ``tcp`` site
plus a light ``PostureTask`` (it resolves the redundancy towards the seed), joint limits from
``ConfigurationLimit``, solver daqp. Converged when the TCP is within ``position_tolerance`` and
``orientation_tolerance`` of the target.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.package_data import PANDA_XML
from envs.sim import scene
from fwmg.frames import Frame

POSITION_TOLERANCE = 1e-3
"""IK convergence tolerance on the TCP position, m."""
ORIENTATION_TOLERANCE = 1e-2
"""IK convergence tolerance on the TCP orientation, rad."""
STALL_WINDOW = 40
"""Iterations over which the error must shrink by 10 % or the seed is abandoned."""
JOINT_LIMIT_MARGIN = 0.05
"""A solution must stay this far inside every joint range, rad (room for the controller)."""


@dataclass(frozen=True)
class IKResult:
    """Outcome of :meth:`ReachIK.solve`: the configuration (7,), whether it converged, errors."""

    q: NDArray[np.float64]
    converged: bool
    position_error: float
    orientation_error: float
    iterations: int


class ReachIK:
    """Position + orientation IK of one Panda's TCP (see the module docstring)."""

    def __init__(self, max_iterations: int = 400, dt: float = 0.05) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(PANDA_XML))
        self.configuration = mink.Configuration(self.model)
        self.frame_task = mink.FrameTask(
            "tcp", "site", position_cost=1.0, orientation_cost=0.5, lm_damping=1e-3
        )
        self.posture_task = mink.PostureTask(self.model, cost=1e-3)
        # Keep the solution JOINT_LIMIT_MARGIN inside the arm's ranges (the fingers keep theirs).
        self.model.jnt_range[:7, 0] += JOINT_LIMIT_MARGIN
        self.model.jnt_range[:7, 1] -= JOINT_LIMIT_MARGIN
        self.limits = [mink.ConfigurationLimit(self.model)]
        self.max_iterations = max_iterations
        self.dt = dt
        self.joint_range = self.model.jnt_range[:7].copy()
        self.finger_q = np.full(2, scene.GRIPPER_OPEN / 4)

    def fk(self, q: ArrayLike) -> Frame:
        """TCP pose in the arm's base frame at arm configuration ``q`` (7,)."""
        q_full = np.concatenate([np.asarray(q, dtype=np.float64), self.finger_q])
        self.configuration.update(q_full)
        T = self.configuration.get_transform_frame_to_world("tcp", "site")
        return Frame(T.rotation().as_matrix(), T.translation())

    def solve(
        self, target_in_base: Frame, q_seed: ArrayLike, posture: ArrayLike | None = None
    ) -> IKResult:
        """Solve for the TCP at ``target_in_base`` (a pose in the arm's base frame), starting at
        ``q_seed`` (7,); the posture task pulls towards ``posture`` (7,), default the seed."""
        q_full = np.concatenate(
            [
                np.clip(q_seed, self.joint_range[:, 0], self.joint_range[:, 1]),
                self.finger_q,
            ]
        )
        self.configuration.update(q_full)
        if posture is None:
            self.posture_task.set_target(q_full)
        else:
            self.posture_task.set_target(
                np.concatenate([np.asarray(posture, float), self.finger_q])
            )
        self.frame_task.set_target(
            mink.SE3.from_rotation_and_translation(
                mink.SO3(target_in_base.quat_wxyz), target_in_base.b
            )
        )
        tasks = [self.frame_task, self.posture_task]
        iterations = 0
        checkpoint = np.inf
        while iterations < self.max_iterations:
            err = self.frame_task.compute_error(self.configuration)
            total = float(np.linalg.norm(err[:3]) + 0.1 * np.linalg.norm(err[3:]))
            if (
                np.linalg.norm(err[:3]) < POSITION_TOLERANCE * 0.1
                and np.linalg.norm(err[3:]) < ORIENTATION_TOLERANCE * 0.1
            ):
                break
            if iterations % STALL_WINDOW == 0:
                # Stuck against a joint limit or a singularity: give up on this seed.
                if total > 0.9 * checkpoint and total > POSITION_TOLERANCE:
                    break
                checkpoint = total
            iterations += 1
            try:
                v = mink.solve_ik(
                    self.configuration,
                    tasks,
                    self.dt,
                    solver="daqp",
                    damping=1e-3,
                    limits=self.limits,
                )
            except mink.NoSolutionFound:
                break
            self.configuration.integrate_inplace(v, self.dt)
        q = self.configuration.q[:7].copy()
        err = self.frame_task.compute_error(self.configuration)
        pos_err, rot_err = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
        inside = bool(
            np.all(q >= self.joint_range[:, 0] - 1e-6)
            and np.all(q <= self.joint_range[:, 1] + 1e-6)
        )
        converged = pos_err < POSITION_TOLERANCE and rot_err < ORIENTATION_TOLERANCE and inside
        return IKResult(q, converged, pos_err, rot_err, iterations)

    def solve_from_seeds(
        self, target_in_base: Frame, seeds: NDArray[np.float64], n_tries: int = 10
    ) -> IKResult:
        """Try the ``n_tries`` seeds (k, 7) whose TCP is closest to the target; the first
        converged result, else the one with the smallest position error."""
        ranked = sorted(range(len(seeds)), key=lambda i: self._seed_cost(seeds[i], target_in_base))
        best: IKResult | None = None
        for i in ranked[:n_tries]:
            result = self.solve(target_in_base, seeds[i])
            if result.converged:
                return result
            if best is None or result.position_error < best.position_error:
                best = result
        assert best is not None
        return best

    def _seed_cost(self, q: NDArray[np.float64], target: Frame) -> float:
        pose = self.fk(q)
        cos_angle = (np.trace(pose.A.T @ target.A) - 1.0) / 2.0
        angle = float(np.arccos(np.clip(cos_angle, -1.0, 1.0)))
        return float(np.linalg.norm(pose.b - target.b)) + 0.3 * angle


_SHARED = threading.local()


def shared_ik() -> ReachIK:
    """One :class:`ReachIK` per thread (building the mink configuration costs ~10 ms).

    Per thread, not per process: its MjData must never be used by two threads at once (the
    experiment pipeline samples situations of several tasks from concurrent threads, and a
    shared MjData there corrupts MuJoCo's constraint allocation).
    """
    ik: ReachIK | None = getattr(_SHARED, "ik", None)
    if ik is None:
        ik = _SHARED.ik = ReachIK()
    return ik


def seed_grid(target_in_base: Frame) -> NDArray[np.float64]:
    """Seed configurations (k, 7): joint 1 turned towards the target, a grid over the rest."""
    q1 = float(np.arctan2(target_in_base.b[1], target_in_base.b[0]))
    seeds = [
        [q1, q2, 0.0, q4, 0.0, q6, q7]
        for q2 in (-0.2, 0.4, 0.9)
        for q4 in (-1.2, -2.0, -2.6)
        for q6 in (0.6, 1.6, 2.6)
        for q7 in (-2.2, -0.8, 0.8, 2.2)
    ]
    return np.clip(np.array(seeds), -2.8, 2.8)


def world_to_base(pose_world: Frame, base_pos: ArrayLike) -> Frame:
    """A world pose in the frame of an arm base at ``base_pos`` (world orientation)."""
    return Frame(pose_world.A, pose_world.b - np.asarray(base_pos, dtype=np.float64))
