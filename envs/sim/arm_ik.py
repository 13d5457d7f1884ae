"""The trial's differential IK of the right arm: mink on the robot-only Panda, solved with daqp.

At each control tick :class:`ArmIK` solves mink's IK QP toward the plan's TCP pose and
integrates the desired configuration ``q_d`` open loop (the loop, tasks, limits and why are in
``envs.sim.control``'s docstring). The QP's terms are mink's own to the last bit, assembled in
one compiled call (``envs.sim.ik_qp``) without mink's generic per-call machinery; where mink has
no compiled kernels or the machine's BLAS rounds the compiled products otherwise, by mink's own
``compute_qp_objective``. The frame task's ``transform_target_to_world`` is set only on that
path: the compiled one keeps the target in a buffer.
"""

from __future__ import annotations

import copy
import ctypes
import functools
import math
from pathlib import Path

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.package_data import PANDA_XML
from envs.sim.control_config import PANDA_VELOCITY_LIMITS, ControlConfig
from envs.sim.ik_qp import (
    FRAME_GAIN,
    FRAME_LM_DAMPING,
    IK_DAMPING,
    N_SCALARS,
    N_TERM_ROWS,
    POSITION_GAIN,
    POSITION_LOWER,
    POSITION_UPPER,
    POSTURE_COST,
    POSTURE_GAIN,
    POSTURE_H,
    add_posture_and_limits,
    arm_ik_qp,
    pose_error,
    products_match_numpy,
    same_target,
    velocity_of_step,
)
from envs.sim.ik_replay import IKRecord
from envs.sim.indexing import as_index
from envs.sim.mink_native import LIE


class ArmIK:
    """Differential IK of the right arm on the robot-only Panda model.

    The IK model's world frame is the right arm's base frame, which is the scene's world frame
    (``base_pose`` maps IK-world to scene-world if a scene places the arm elsewhere).

    Args:
        q0: (7,) initial arm configuration (the IK's ``q_d`` and its posture target).
        config: Controller configuration.
        model_path: Robot-only MJCF with 7 arm hinge joints, optional finger joints and a
            ``tcp`` site.
        base_pose: (pos (3,), quat wxyz (4,)) of the IK model's world in the scene's world.
    """

    def __init__(
        self,
        q0: ArrayLike,
        config: ControlConfig,
        model_path: Path = PANDA_XML,
        base_pose: tuple[ArrayLike, ArrayLike] | None = None,
        tcp_site: str = "tcp",
    ) -> None:
        self.config = config
        self.model_path = str(model_path)
        self.model = _load_robot_model(model_path)
        arm = [
            j
            for j in range(self.model.njnt)
            if self.model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        ][:7]
        if len(arm) != 7:
            raise ValueError(f"{model_path} must have 7 arm hinge joints, found {len(arm)}.")
        self.arm_qpos = self.model.jnt_qposadr[arm]
        self.arm_dof = self.model.jnt_dofadr[arm]
        self.tcp_site = tcp_site
        self.tcp_id = self.model.site(tcp_site).id
        q_full = self.model.qpos0.copy()
        q_full[self.arm_qpos] = np.asarray(q0, dtype=np.float64)
        self.configuration = mink.Configuration(self.model, q_full)
        self.frame_task = mink.FrameTask(
            tcp_site,
            "site",
            position_cost=config.position_cost,
            orientation_cost=config.orientation_cost,
            lm_damping=1e-6,
        )
        self.posture_task = mink.PostureTask(self.model, cost=config.posture_cost)
        self.posture_task.set_target(q_full)
        self.tasks = [self.frame_task, self.posture_task]
        joint_names = [self.model.joint(j).name for j in arm]
        velocities = dict(
            zip(joint_names, PANDA_VELOCITY_LIMITS * config.velocity_scale, strict=True)
        )
        position_limit = mink.ConfigurationLimit(self.model)
        velocity_limit = mink.VelocityLimit(self.model, velocities)
        self.limits: list[mink.Limit] = [position_limit, velocity_limit]
        scalar = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        if not np.all(np.isin(self.model.jnt_type, scalar)):
            raise ValueError(
                f"{model_path} must have hinge and slide joints only (its finger joints are "
                f"removed), found joint types {sorted(set(self.model.jnt_type.tolist()))}."
            )
        # Scalar joints only: qpos and dof addresses coincide and q1 ⊖ q2 is q1 - q2, so the
        # QP terms below are mink's own, computed without its generic per-call machinery.
        nv = self.model.nv
        position_gain = float(position_limit.gain)
        if not 0.0 < position_gain <= 1.0:
            raise ValueError(
                f"The configuration limit's gain must be in (0, 1], got {position_gain}."
            )
        if self.posture_task.lm_damping != 0.0:
            raise ValueError("The posture task must have no LM damping.")
        # The QP's constant terms (envs.sim.ik_qp's rows): the posture cost w and w^2, the
        # configuration limit's bounds, +-inf off its dofs (gain (q_max - q) = inf there, which
        # no bound is above).
        self._terms = np.empty((N_TERM_ROWS, nv))
        w = self._terms[POSTURE_COST] = np.asarray(self.posture_task.cost[:nv], dtype=np.float64)
        self._terms[POSTURE_H] = w * w
        position_dofs = _box_dofs(position_limit, self.configuration, nv)
        self._terms[POSITION_UPPER], self._terms[POSITION_LOWER] = np.inf, -np.inf
        self._terms[POSITION_UPPER, position_dofs] = position_limit.upper[position_dofs]
        self._terms[POSITION_LOWER, position_dofs] = position_limit.lower[position_dofs]
        self._scalars = np.empty(N_SCALARS)
        self._scalars[FRAME_GAIN] = self.frame_task.gain
        self._scalars[FRAME_LM_DAMPING] = self.frame_task.lm_damping
        self._scalars[POSTURE_GAIN] = self.posture_task.gain
        self._scalars[IK_DAMPING] = config.ik_damping
        self._scalars[POSITION_GAIN] = position_gain
        self._velocity_dofs = as_index(_box_dofs(velocity_limit, self.configuration, nv))
        self._velocity_max = np.array(velocity_limit.limit, dtype=np.float64)
        self._velocity_bounds: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        # The QP's buffers (envs.sim.ik_qp.arm_ik_qp): H, c, upper and lower in one array.
        self._qp_out = np.empty((nv + 3, nv))
        self._H = self._qp_out[:nv]
        self._c, self._upper, self._lower_box = self._qp_out[nv:]
        self._no_rows = np.zeros((0, nv))
        self._sense = np.zeros(nv, dtype=ctypes.c_int)
        self._arm_qpos_index = as_index(self.arm_qpos)
        self._arm_dofs = np.asarray(self.arm_dof, dtype=np.intp)
        self._base_inv: mink.SE3 | None = None
        if base_pose is not None:
            pos, quat = base_pose
            base = mink.SE3.from_rotation_and_translation(
                mink.SO3(np.asarray(quat, dtype=np.float64)), np.asarray(pos, dtype=np.float64)
            )
            if not np.allclose(base.as_matrix(), np.eye(4), atol=1e-12):
                self._base_inv = base.inverse()
        self.qd = np.zeros(7)
        self._last_target = np.full(7, np.nan)
        self._last_error = (np.inf, np.inf)
        # Views into the IK data (its buffers never move): fewer binding calls per tick.
        data = self._data = self.configuration.data
        self._qpos = data.qpos
        self._tcp_pos, self._tcp_xmat = data.site_xpos[self.tcp_id], data.site_xmat[self.tcp_id]
        self._jac = np.empty((6, nv))
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        self._target = np.empty(7)
        self._quat = np.empty(4)
        self._v = np.empty(nv)
        self._frame_cost = np.array(self.frame_task.cost, dtype=np.float64)
        # Compiled QP and pose error where their products are numpy's (envs.sim.ik_qp), else
        # the frame task's objective by mink's own path and the errors by numpy.
        self._compiled = LIE is not None and products_match_numpy(nv)
        self._replay: IKRecord | None = None
        self._replay_k = 0

    def reset(self, q_full: NDArray[np.float64]) -> None:
        """Back to the IK model configuration ``q_full`` (nq,), velocity zero."""
        self._replay = None
        self.configuration.update(q_full)
        self.qd[:] = 0.0
        self._last_target[:] = np.nan
        self._last_error = (np.inf, np.inf)

    def replay(self, record: IKRecord) -> None:
        """Take the next ``record.n`` ticks from ``record`` instead of solving them: a run of
        this same IK from this same state over the same poses (``envs.sim.ik_replay``), so
        the ticks are the ones it would solve; then solve on from the last of them."""
        self._replay, self._replay_k = record, 0

    def _replayed(
        self, target_pos: NDArray[np.float64], target_quat: NDArray[np.float64]
    ) -> tuple[float, float] | None:
        """The next recorded tick (the state it left, its error), or None once the record is
        used up (the IK's kinematics are then brought to its last configuration)."""
        record, k = self._replay, self._replay_k
        assert record is not None
        if k < record.n:
            self._replay_k = k + 1
            self._qpos[:] = record.q[k]
            self.qd[:] = record.qd[k]
            self._last_target[:3], self._last_target[3:] = target_pos, target_quat
            self._last_error = (float(record.errors[k, 0]), float(record.errors[k, 1]))
            return self._last_error
        self._replay = None
        self.configuration.update()
        return None

    def _velocity_box(self, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(upper (nv,), lower (nv,)) of the ``VelocityLimit`` box for ``dt`` (cached per dt),
        1e30 on dofs it does not bound."""
        box = self._velocity_bounds.get(dt)
        if box is None:
            nv = self.model.nv
            upper, lower = np.full(nv, 1e30), np.full(nv, -1e30)
            h = dt * self._velocity_max
            upper[self._velocity_dofs] = np.minimum(upper[self._velocity_dofs], h)
            lower[self._velocity_dofs] = np.maximum(lower[self._velocity_dofs], -h)
            box = self._velocity_bounds[dt] = (upper, lower)
        return box

    def _qp(
        self, dt: float, target: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The IK QP ``min 1/2 dq' H dq + c' dq, lower <= dq <= upper``: (H (nv, nv), c (nv,),
        upper (nv,), lower (nv,)), buffers overwritten by the next call.

        The tasks' ``compute_qp_objective`` plus the damping on the diagonal, as in
        ``mink.build_ik``; both limits are boxes on ``dq`` (``[P; -P]``, checked at
        construction). One compiled call (``envs.sim.ik_qp.arm_ik_qp``), bit for bit what
        mink's ``compute_qp_objective`` / ``compute_qp_inequalities`` give (``tests``).

        ``target``: the TCP target (wxyz_xyz, IK world); None: the frame task's.
        """
        task = self.frame_task
        q_posture = self.posture_task.target_q
        assert q_posture is not None  # set at construction
        upper_v, lower_v = self._velocity_box(dt)
        if not self._compiled:  # the frame task's objective by mink's own path
            H_frame, c_frame = task.compute_qp_objective(self.configuration)
            terms = (self._terms, upper_v, lower_v, self._scalars, self._qp_out)
            add_posture_and_limits(H_frame, c_frame, self._qpos, q_posture, *terms)
        else:
            if target is None:
                assert task.transform_target_to_world is not None
                target = task.transform_target_to_world.wxyz_xyz
            mujoco.mj_jacSite(self.model, self._data, self._jacp, self._jacr, self.tcp_id)
            arm_ik_qp(
                self._tcp_xmat,
                self._tcp_pos,
                target,
                self._jac,
                self._qpos,
                q_posture,
                self._frame_cost,
                self._terms,
                upper_v,
                lower_v,
                self._scalars,
                self._qp_out,
            )
        return self._H, self._c, self._upper, self._lower_box

    def _solve(self, dt: float, target: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """The QP of ``mink.build_ik`` (``_qp``), solved with daqp: ``dq`` (nv,).

        The box limits are handed to daqp as simple bounds, which is what makes a tick cheap;
        daqp is called directly (qpsolvers' dispatch would cost as much as the solve). A failed
        solve raises mink's ``NoSolutionFound``, as ``mink.solve_ik`` does. Also writes
        ``v = dq / dt`` into ``self._v`` and the arm's into ``self.qd`` (``velocity_of_step``).
        """
        H, c, upper, lower = self._qp(dt, target)
        x, _, exitflag, _ = daqp.solve(H, c, self._no_rows, upper, lower, self._sense)
        if exitflag <= 0 or not velocity_of_step(x, dt, self._arm_dofs, self._v, self.qd):
            raise mink.NoSolutionFound("daqp")
        return np.asarray(x)

    @property
    def q(self) -> NDArray[np.float64]:
        """(7,) desired arm configuration q_d."""
        return self._qpos[self._arm_qpos_index].copy()

    def tcp_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """TCP position (3,) and xmat (9,) of the IK model at q_d, in the IK model's world."""
        data = self.configuration.data
        return data.site_xpos[self.tcp_id].copy(), data.site_xmat[self.tcp_id].copy()

    def step(
        self,
        target_pos: NDArray[np.float64],
        target_quat: NDArray[np.float64],
        dt: float,
        changed: bool | None = None,
    ) -> tuple[float, float]:
        """One IK tick toward the TCP target (scene world, wxyz); integrates q_d.

        Args:
            target_pos, target_quat: TCP target.
            dt: Tick, s.
            changed: Whether the target differs from the previous tick's (None: compare).

        Returns:
            (position error m, orientation error rad) between target and the IK TCP after the
            tick.

        Raises:
            mink.NoSolutionFound: When the QP fails.
        """
        if self._replay is not None:
            replayed = self._replayed(target_pos, target_quat)
            if replayed is not None:
                return replayed
        target_pos, target_quat = _as_vector(target_pos), _as_vector(target_quat)
        last = self._last_target
        if changed is None:
            changed = not same_target(target_pos, target_quat, last)
        if not changed and self._last_error[0] < 1e-6 and self._last_error[1] < 1e-5:
            # Converged on an unchanged target (dwells, settling): the QP's answer is v = 0.
            self.qd[:] = 0.0
            return self._last_error
        last[:3], last[3:] = target_pos, target_quat
        target = self._target  # wxyz_xyz, IK world
        target[:4], target[4:] = target_quat, target_pos
        if self._base_inv is not None:
            moved = self._base_inv @ mink.SE3(wxyz_xyz=target.copy())
            target[:] = moved.wxyz_xyz
            target_pos, target_quat = moved.translation(), moved.rotation().wxyz
        if not self._compiled:  # mink's own objective reads the target from the frame task
            self.frame_task.transform_target_to_world = mink.SE3(wxyz_xyz=target.copy())
        self._solve(dt, target)  # v = x / dt and qd = v[arm dofs] written by velocity_of_step
        # mink's ``integrate_inplace`` and ``update``, called directly: the IK model has no
        # equality constraints (removed at load), so ``update`` is kinematics and comPos.
        model, data = self.model, self._data
        mujoco.mj_integratePos(model, self._qpos, self._v, dt)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        quat = self._quat
        mujoco.mju_mat2Quat(quat, self._tcp_xmat)
        if self._compiled:
            error = pose_error(quat, self._tcp_pos, target_pos, target_quat)
        else:  # numpy's dot products
            d = target_pos - self._tcp_pos
            dot = min(1.0, abs(float(quat @ target_quat)))
            error = math.sqrt(float(d @ d)), 2.0 * math.acos(dot)
        self._last_error = error
        return error


def _as_vector(value: ArrayLike) -> NDArray[np.float64]:
    """``value`` as the float64 array the compiled kernels take (no copy when it is one)."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value
    return np.ascontiguousarray(value, dtype=np.float64)


def _box_dofs(limit: mink.Limit, configuration: mink.Configuration, nv: int) -> NDArray[np.intp]:
    """The dofs a limit bounds, checking that its constraint is the box ``[P; -P] dq <= h``."""
    G, _ = limit.compute_qp_inequalities(configuration, 1.0)
    if G is None:
        return np.zeros(0, dtype=np.intp)
    nb = G.shape[0] // 2
    P = G[:nb]
    dofs = np.argmax(np.abs(P), axis=1)
    if not (np.array_equal(G[nb:], -P) and np.array_equal(P, np.eye(nv)[dofs])):
        raise ValueError(f"{type(limit).__name__} is not a box constraint on dq.")
    return np.asarray(dofs, dtype=np.intp)


def _load_robot_model(path: Path) -> mujoco.MjModel:
    """The robot model with its finger joints removed (welded): an arm-only IK problem.

    Compiled once per file and process (every trial and plan check builds an ``ArmIK``; the
    compilation cost more than a check's setup); each ``ArmIK`` gets its own copy (0.3 ms), so
    an edit of one ``ArmIK.model`` changes no other IK and no later trial."""
    return copy.copy(_compiled_robot_model(str(Path(path).resolve())))


@functools.cache
def _compiled_robot_model(path: str) -> mujoco.MjModel:
    if not Path(path).is_file():
        raise FileNotFoundError(f"Robot model {path} does not exist (expected the Panda MJCF).")
    spec = mujoco.MjSpec.from_file(str(path))
    for joint in list(spec.joints):
        if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
            spec.delete(joint)
    for key in list(spec.keys):
        spec.delete(key)
    for eq in list(spec.equalities):
        spec.delete(eq)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for act in list(spec.actuators):
        spec.delete(act)
    return spec.compile()
