"""Reachability: mink IK of one Panda (robot-only model) to a TCP pose in the world.

The IK runs on ``assets/panda/panda.xml`` alone (arm, hand, two finger joints), so no object
or other arm is part of the problem; a world pose is first expressed in the arm's base frame (both
bases have the world's orientation). Iterated differential IK: ``FrameTask`` on the ``tcp`` site
plus a light ``PostureTask`` (it resolves the redundancy towards the seed), joint limits from
``ConfigurationLimit``, solver daqp. Converged when the TCP is within ``position_tolerance`` and
``orientation_tolerance`` of the target.

Each iteration's QP is ``mink.solve_ik``'s (:meth:`ReachIK.velocity`): the same task residuals
and limit rows (compiled, ``envs.sim.ik_qp.reach_ik_residuals``), the same products by numpy,
handed to daqp as qpsolvers hands them (tests/test_reach_ik.py compares the two bit for bit),
without the generic per-call machinery that cost more than half of an iteration.
"""

from __future__ import annotations

import ctypes
import math
import threading
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.package_data import PANDA_XML
from envs.sim import scene
from envs.sim.ik_qp import products_match_numpy, reach_ik_residuals
from envs.sim.mink_native import LIE
from fwmg.frames import Frame

POSITION_TOLERANCE = 1e-3
"""IK convergence tolerance on the TCP position, m."""
ORIENTATION_TOLERANCE = 1e-2
"""IK convergence tolerance on the TCP orientation, rad."""
STALL_WINDOW = 40
"""Iterations over which the error must shrink by 10 % or the seed is abandoned."""
JOINT_LIMIT_MARGIN = 0.05
"""A solution must stay this far inside every joint range, rad (room for the controller)."""
IK_DAMPING = 1e-3
"""Levenberg-Marquardt damping of every iteration's QP (``mink.solve_ik``'s ``damping``)."""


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
        self.limit = mink.ConfigurationLimit(self.model)
        self.limits = [self.limit]
        # velocity() builds the limit's rows [P; -P] itself: no ball joints may add others.
        P = self.limit.projection_matrix
        G = self.limit.compute_qp_inequalities(self.configuration, dt).G
        rows = None if P is None else np.vstack([P, -P])
        if rows is None or G is None or not np.array_equal(G, rows):
            raise ValueError("ReachIK's joint limits must be boxes on hinge or slide joints.")
        self._limit_rows = rows
        self._limit_lower = np.full(len(rows), -1e30)
        self._limit_sense = np.zeros(len(rows), dtype=ctypes.c_int)
        self._tcp = self.model.site("tcp").id
        nv = self.model.nv
        # The QP's buffers: W and e stack the frame task's 6 rows on the posture task's nv.
        self._W = np.empty((6 + nv, nv))
        self._e = np.empty(6 + nv)
        self._W[6:] = self.posture_task.cost[:, None] * np.eye(nv)  # constant: J = I
        self._jac = np.empty((6, nv))
        self._h = np.empty(len(rows))
        scalar = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        if not (np.all(np.isin(self.model.jnt_type, scalar)) and self.model.nq == nv):
            raise ValueError("ReachIK's model must have hinge and slide joints only.")
        self._limit_dofs = np.asarray(self.limit.indices, dtype=np.intp)
        self._frame_cost = np.array(self.frame_task.cost, dtype=np.float64)
        self._posture_cost = np.array(self.posture_task.cost, dtype=np.float64)
        # reach_ik_residuals' scalars: the frame task's, the posture task's and the limit's gain
        self._scalars = np.array(
            [self.frame_task.gain, self.posture_task.gain, self.limit.gain], dtype=np.float64
        )
        # The compiled terms where their products are numpy's (envs.sim.ik_qp), else mink's path.
        self._compiled = LIE is not None and products_match_numpy(nv)
        self.max_iterations = max_iterations
        self.dt = dt
        self.joint_range = self.model.jnt_range[:7].copy()
        self.finger_q = np.full(2, scene.GRIPPER_OPEN / 4)

    def fk(self, q: ArrayLike) -> Frame:
        """TCP pose in the arm's base frame at arm configuration ``q`` (7,)."""
        return Frame(*self._tcp_pose(q))

    def _tcp_pose(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`fk`'s rotation (3, 3) and position (3,), not checked again as a Frame."""
        q_full = np.concatenate([np.asarray(q, dtype=np.float64), self.finger_q])
        self.configuration.update(q_full)
        T = self.configuration.get_transform_frame_to_world("tcp", "site")
        return T.rotation().as_matrix(), T.translation()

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
        iterations = 0
        checkpoint = np.inf
        while iterations < self.max_iterations:
            err = self._frame_error()
            # |err[:3]| and |err[3:]| as np.linalg.norm computes them: sqrt(x . x)
            position, rotation = err[:3], err[3:]
            position_error = math.sqrt(float(position.dot(position)))
            rotation_error = math.sqrt(float(rotation.dot(rotation)))
            total = position_error + 0.1 * rotation_error
            if (
                position_error < POSITION_TOLERANCE * 0.1
                and rotation_error < ORIENTATION_TOLERANCE * 0.1
            ):
                break
            if iterations % STALL_WINDOW == 0:
                # Stuck against a joint limit or a singularity: give up on this seed.
                if total > 0.9 * checkpoint and total > POSITION_TOLERANCE:
                    break
                checkpoint = total
            iterations += 1
            try:
                v = self.velocity()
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

    def _frame_error(self) -> NDArray[np.float64]:
        """The frame task's error (6,), as its ``compute_error`` computes it."""
        if LIE is None:
            return self.frame_task.compute_error(self.configuration)
        data = self.configuration.data
        frame = LIE.xmat_xpos_to_wxyz_xyz(data.site_xmat[self._tcp], data.site_xpos[self._tcp])
        target = self.frame_task.transform_target_to_world
        assert target is not None  # set by solve
        return LIE.se3_rminus(target.wxyz_xyz, frame)

    def velocity(self) -> NDArray[np.float64]:
        """One iteration's velocity (nv,): ``mink.solve_ik(configuration, [frame_task,
        posture_task], dt, "daqp", damping=IK_DAMPING, limits)``, operation for operation.

        The tasks' weighted residuals (``W_i = cost_i J_i``, ``e_i = -cost_i gain_i error_i``,
        LM terms ``lm_i |e_i|^2``) stack into ``H = W^T W`` plus the damping and the LM terms on
        the diagonal and ``c = -e^T W``; the configuration limit is
        ``[P; -P] dq <= gain [q_max - q; q - q_min]``, handed to daqp as general rows with lower
        bounds -1e30, as qpsolvers hands it.

        Raises:
            mink.NoSolutionFound: daqp found no solution.
        """
        if not self._compiled:  # mink without its compiled kernels, or other products
            return self.mink_velocity()
        # mink.solve_ik's configuration.check_limits(safety_break=False) is left out: it only
        # writes a debug log line when q is outside its range and changes nothing below.
        model, data, tcp = self.model, self.configuration.data, self._tcp
        frame_task, posture_task, limit = self.frame_task, self.posture_task, self.limit
        W, e, jac, nv = self._W, self._e, self._jac, model.nv
        target = frame_task.transform_target_to_world
        assert target is not None and posture_task.target_q is not None  # set by solve
        mujoco.mj_jacSite(model, data, jac[:3], jac[3:], tcp)
        reach_ik_residuals(
            data.site_xmat[tcp],
            data.site_xpos[tcp],
            target.wxyz_xyz,
            jac,
            data.qpos,
            posture_task.target_q,
            self._frame_cost,
            self._posture_cost,
            limit.upper,
            limit.lower,
            self._limit_dofs,
            self._scalars,
            W,
            e,
            self._h,
        )
        frame_mu = frame_task.lm_damping * float(e[:6] @ e[:6])
        posture_mu = posture_task.lm_damping * float(e[6:] @ e[6:])
        # mink's _compute_qp_objective
        H = W.T @ W
        c = -(e @ W)
        H.flat[:: nv + 1] += IK_DAMPING + (0.0 + frame_mu + posture_mu)
        x, _, exitflag, _ = daqp.solve(
            H, c, self._limit_rows, self._h, self._limit_lower, self._limit_sense, primal_start=None
        )
        if exitflag <= 0:
            raise mink.NoSolutionFound("daqp")
        return np.asarray(x) / self.dt

    def mink_velocity(self) -> NDArray[np.float64]:
        """:meth:`velocity` by ``mink.solve_ik`` itself (the reference it is tested against)."""
        return np.asarray(
            mink.solve_ik(
                self.configuration,
                [self.frame_task, self.posture_task],
                self.dt,
                solver="daqp",
                damping=IK_DAMPING,
                limits=self.limits,
            )
        )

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
        A, b = self._tcp_pose(q)
        cos_angle = (np.trace(A.T @ target.A) - 1.0) / 2.0
        angle = float(np.arccos(np.clip(cos_angle, -1.0, 1.0)))
        return float(np.linalg.norm(b - target.b)) + 0.3 * angle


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
