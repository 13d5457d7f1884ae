"""Right-arm control: mink differential IK at the control rate, joint impedance at the physics rate.

Two loops (rates in ``ControlConfig``; the defaults are a 100 Hz control tick over the scene's
physics step, e.g. 500 Hz):

* Control tick (``control_dt``): mink solves the differential IK of the right arm's seven joints
  toward the plan's TCP pose. The IK runs on a robot-only model
  (``envs/assets/panda/panda.xml``: the arm, the hand and its two finger joints, nothing else), so
  the objects' free joints and the left arm are not part of the problem at all. Tasks: a ``FrameTask`` on the ``tcp`` site
  (position cost 1, orientation cost ``orientation_cost``) and a ``PostureTask`` toward the
  initial configuration with a small cost (it only resolves the arm's redundancy); limits:
  ``ConfigurationLimit`` and ``VelocityLimit`` (Franka's published joint speed limits times
  ``velocity_scale``); solver daqp. The IK velocity ``v`` is integrated into the desired
  configuration ``q_d <- q_d + v dt`` (open loop on ``q_d``: the IK never sees the measured
  state, so contacts do not feed back into the plan) and ``qd_d = v``. The QP is mink's (the
  tasks' ``compute_qp_objective`` plus Levenberg-Marquardt damping; both limits are boxes on
  ``dq``, handed to daqp as bounds, see ``ArmIK._solve``). A tick whose target equals the
  previous one and whose IK has converged (dwells, settling) is skipped: its solution is
  ``v = 0``. Between two ticks the impedance target moves linearly, ``q_d + v (t - t_k)``.
* Physics step: the joint impedance law ``tau = K (q_d - q) + D (qd_d - qd) + qfrc_bias``,
  clipped to the torque limits (87 N m joints 1-4, 12 N m joints 5-7), for the right arm towards
  ``(q_d, qd_d)`` and for the left arm towards its situation configuration with zero velocity.
  ``qfrc_bias`` (gravity + Coriolis) is the one of the current state: each step is
  ``mj_step1`` (kinematics, bias), the law, then ``mj_step2``.

Gains (``ControlConfig``), per joint 1..7: ``K = (600, 600, 600, 600, 250, 150, 50)`` N m/rad
(the stiffness of Franka's joint impedance example) and ``D = (50, 50, 50, 50, 20, 15, 8)``
N m s/rad, which is near critical damping for the Panda's joint-space inertia in its usual
poses; chosen by the tests in ``tests/test_control.py`` (hold and circle tracking).

IK reachability: the error between the plan's pose and the IK model's TCP at ``q_d`` is tracked;
if it stays above ``ik_position_tolerance`` (or ``ik_orientation_tolerance``) for longer than
``ik_grace_s`` the IK is declared unable to follow the plan (``ik_failed``), as it is when the
QP has no solution (``mink.NoSolutionFound``). The tolerances (5 cm, 0.5 rad) mark a plan the
arm cannot follow at all, not a tracking error: where a joint limit holds the hand a few
centimetres off the plan, the arm goes on as close as it can get, as the paper's
impedance-controlled arms do, and the physical outcome (grasp, collisions, placement) judges
the trial. The IK error is reported either way (``tracking_error['ik_max_m']``).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.mink_native import LIE
from envs.package_data import PANDA_XML

PANDA_VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
"""Franka's published joint speed limits, rad/s."""

PANDA_TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
"""Franka's published joint torque limits, N m."""


@dataclass(frozen=True)
class ControlConfig:
    """Rates, gains and IK weights of the right-arm controller (see the module docstring).

    Attributes:
        control_dt: Control tick (IK) period, s. Rounded to a whole number of physics steps.
        stiffness: (7,) joint stiffness K, N m/rad.
        damping: (7,) joint damping D, N m s/rad.
        torque_limits: (7,) torque clip, N m.
        position_cost: FrameTask position cost.
        orientation_cost: FrameTask orientation cost (per rad, against 1 per metre).
        posture_cost: PostureTask cost (small: it only resolves redundancy).
        ik_damping: Levenberg-Marquardt damping of the IK QP.
        velocity_scale: Fraction of the published joint speed limits used by the IK.
        ik_position_tolerance: IK error (m) above which the arm "cannot follow" the plan.
        ik_orientation_tolerance: IK error (rad) above which the arm "cannot follow" it.
        ik_grace_s: How long the IK may not reach before the trial counts ``ik_failed``, s.
    """

    control_dt: float = 0.01
    stiffness: tuple[float, ...] = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
    damping: tuple[float, ...] = (50.0, 50.0, 50.0, 50.0, 20.0, 15.0, 8.0)
    torque_limits: tuple[float, ...] = tuple(PANDA_TORQUE_LIMITS.tolist())
    position_cost: float = 1.0
    orientation_cost: float = 0.5
    posture_cost: float = 1e-3
    ik_damping: float = 1e-6
    velocity_scale: float = 1.0
    ik_position_tolerance: float = 0.05
    ik_orientation_tolerance: float = 0.5
    ik_grace_s: float = 0.5

    def __post_init__(self) -> None:
        if not (np.isfinite(self.control_dt) and self.control_dt > 0):
            raise ValueError(
                f"control_dt must be a positive number of seconds, got {self.control_dt}."
            )
        for name in ("stiffness", "damping", "torque_limits"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (7,) or np.any(arr < 0) or not np.all(np.isfinite(arr)):
                raise ValueError(
                    f"{name} must be 7 finite non-negative numbers, got {arr.tolist()}."
                )


def _pose_error(
    pos: NDArray[np.float64],
    xmat: NDArray[np.float64],
    target_pos: NDArray[np.float64],
    target_quat: NDArray[np.float64],
) -> tuple[float, float]:
    """Position (m) and rotation angle (rad) between a site pose and a target pose (wxyz)."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, xmat)
    d = target_pos - pos
    dot = min(1.0, abs(float(quat @ target_quat)))
    return math.sqrt(float(d @ d)), 2.0 * math.acos(dot)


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
        position_dofs = _box_dofs(position_limit, self.configuration, nv)
        # +-inf off the limited dofs: gain (q_max - q) = inf there, which no bound is above.
        self._position_upper = np.full(nv, np.inf)
        self._position_lower = np.full(nv, -np.inf)
        self._position_upper[position_dofs] = position_limit.upper[position_dofs]
        self._position_lower[position_dofs] = position_limit.lower[position_dofs]
        self._position_gain = float(position_limit.gain)
        if not 0.0 < self._position_gain <= 1.0:
            raise ValueError(
                f"The configuration limit's gain must be in (0, 1], got {self._position_gain}."
            )
        self._velocity_dofs = _as_index(_box_dofs(velocity_limit, self.configuration, nv))
        self._velocity_max = np.array(velocity_limit.limit, dtype=np.float64)
        self._velocity_bounds: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        if self.posture_task.lm_damping != 0.0:
            raise ValueError("The posture task must have no LM damping.")
        self._posture_cost = np.array(self.posture_task.cost[:nv], dtype=np.float64)
        self._posture_h = self._posture_cost * self._posture_cost
        self._posture_gain = float(self.posture_task.gain)
        self._H = np.empty((nv, nv))
        self._H_diag = self._H.reshape(-1)[:: nv + 1]  # a view
        self._c = np.empty(nv)
        self._upper = np.empty(nv)
        self._lower_box = np.empty(nv)
        self._no_rows = np.zeros((0, nv))
        self._sense = np.zeros(nv, dtype=ctypes.c_int)
        self._arm_qpos_index = _as_index(self.arm_qpos)
        self._arm_dof_index = _as_index(self.arm_dof)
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
        data = self.configuration.data
        self._qpos = data.qpos
        self._tcp_pos, self._tcp_xmat = data.site_xpos[self.tcp_id], data.site_xmat[self.tcp_id]
        self._jac = np.empty((6, nv))
        self._eye = np.eye(nv)
        self._frame_cost = np.array(self.frame_task.cost, dtype=np.float64)
        self._frame_cost_col = self._frame_cost[:, None].copy()

    def reset(self, q_full: NDArray[np.float64]) -> None:
        """Back to the IK model configuration ``q_full`` (nq,), velocity zero."""
        self.configuration.update(q_full)
        self.qd[:] = 0.0
        self._last_target[:] = np.nan
        self._last_error = (np.inf, np.inf)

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

    def _frame_objective(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The frame task's ``compute_qp_objective`` (H (nv, nv), c (nv,)): the same kernels
        and operations in the same order, without its generic per-call look-ups."""
        task = self.frame_task
        if LIE is None or task.transform_target_to_world is None:
            return task.compute_qp_objective(self.configuration)
        target = task.transform_target_to_world.wxyz_xyz
        xmat = self._tcp_xmat
        frame = LIE.xmat_xpos_to_wxyz_xyz(xmat, self._tcp_pos)
        jac = self._jac
        conf = self.configuration
        mujoco.mj_jacSite(conf.model, conf.data, jac[:3], jac[3:], self.tcp_id)
        jac_body = LIE.se3_rotation_adjoint_from_xmat(xmat) @ jac  # (6, nv), TCP frame
        error = LIE.se3_rminus(target, frame)
        jacobian = -LIE.se3_jlog(LIE.se3_inverse_multiply(target, frame)) @ jac_body
        weighted_error = self._frame_cost * (-task.gain * error)
        weighted_jacobian = self._frame_cost_col * jacobian
        mu = task.lm_damping * float(weighted_error @ weighted_error)
        H = weighted_jacobian.T @ weighted_jacobian
        if mu > 0.0:
            H = H + mu * self._eye
        return H, -weighted_error @ weighted_jacobian

    def _qp(
        self, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The IK QP ``min 1/2 dq' H dq + c' dq, lower <= dq <= upper``: (H (nv, nv), c (nv,),
        upper (nv,), lower (nv,)), buffers overwritten by the next call.

        The objective is the sum of the tasks' ``compute_qp_objective`` plus the LM damping on
        the diagonal, as in ``mink.build_ik``; both limits are boxes on ``dq`` (their ``G`` is
        ``[P; -P]`` with ``P`` selecting dofs, checked at construction). The posture task
        (``J = I``) and the limits are evaluated here from their own data, bit for bit what
        their ``compute_qp_objective`` / ``compute_qp_inequalities`` give (``tests``): the
        posture task adds ``diag(w^2)`` to ``H`` and ``w^2 gain (q - q*)`` to ``c``, the
        configuration limit bounds ``dq`` by ``gain (q_max - q)`` and ``gain (q_min - q)``.
        """
        q = self._qpos
        H_frame, c_frame = self._frame_objective()
        H, c = self._H, self._c
        np.copyto(H, H_frame)
        w = self._posture_cost
        q_posture = self.posture_task.target_q
        assert q_posture is not None  # set at construction
        np.subtract(q, q_posture, out=c)  # the posture error q ⊖ q*
        c *= self._posture_gain
        c *= w
        c *= w
        c += c_frame
        self._H_diag += self._posture_h
        self._H_diag += self.config.ik_damping
        upper_v, lower_v = self._velocity_box(dt)
        upper, lower, gain = self._upper, self._lower_box, self._position_gain
        np.subtract(self._position_upper, q, out=upper)
        upper *= gain
        np.minimum(upper, upper_v, out=upper)
        np.subtract(self._position_lower, q, out=lower)
        lower *= gain
        np.maximum(lower, lower_v, out=lower)
        return H, c, upper, lower

    def _solve(self, dt: float) -> NDArray[np.float64]:
        """The QP of ``mink.build_ik`` (``_qp``), solved with daqp: ``dq`` (nv,).

        The box limits are handed to daqp as simple bounds, which is what makes a tick cheap;
        daqp is called directly (qpsolvers' dispatch would cost as much as the solve). A failed
        solve raises mink's ``NoSolutionFound``, as ``mink.solve_ik`` does.
        """
        H, c, upper, lower = self._qp(dt)
        x, _, exitflag, _ = daqp.solve(H, c, self._no_rows, upper, lower, self._sense)
        if exitflag <= 0 or np.count_nonzero(np.isfinite(x)) < len(x):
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
        if changed is None:
            changed = not (
                np.array_equal(target_pos, self._last_target[:3])
                and np.array_equal(target_quat, self._last_target[3:])
            )
        if not changed and self._last_error[0] < 1e-6 and self._last_error[1] < 1e-5:
            # Converged on an unchanged target (dwells, settling): the QP's answer is v = 0.
            self.qd[:] = 0.0
            return self._last_error
        self._last_target[:3], self._last_target[3:] = target_pos, target_quat
        wxyz_xyz = np.empty(7)
        wxyz_xyz[:4], wxyz_xyz[4:] = target_quat, target_pos
        target = mink.SE3(wxyz_xyz=wxyz_xyz)
        if self._base_inv is not None:
            target = self._base_inv @ target
        # What ``set_target`` does, without its defensive copy: ``target`` is a new value.
        self.frame_task.transform_target_to_world = target
        x = self._solve(dt)
        v = x / dt
        self.configuration.integrate_inplace(v, dt)
        self.qd[:] = v[self._arm_dof_index]
        if self._base_inv is None:
            error = _pose_error(self._tcp_pos, self._tcp_xmat, target_pos, target_quat)
        else:
            error = _pose_error(
                self._tcp_pos, self._tcp_xmat, target.translation(), target.rotation().wxyz
            )
        self._last_error = error
        return error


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
    """The robot model with its finger joints removed (welded): an arm-only IK problem."""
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


class JointImpedance:
    """``tau = K (q_d - q) + D (qd_d - qd) + qfrc_bias``, clipped, on a set of scene joints.

    For speed the law runs on one contiguous block of ``qpos`` / ``qvel`` covering all the
    joints (slices, no fancy-index copies); block entries of joints not controlled here have
    zero gains and a zero clip. This needs the joints' qpos and dof addresses to be laid out
    alike (hinge and slide joints: true for the arms, which precede the objects' free joints);
    otherwise index arrays are used.

    Args:
        model: Scene model.
        qpos_adr: (n,) qpos addresses of the joints.
        dof_adr: (n,) dof addresses.
        actuator_ids: (n,) torque actuators driving them.
        stiffness, damping, torque_limits: (n,) gains and clip.

    Attributes:
        q_d, qd_d: Targets, block-sized; joint ``i`` of the constructor's lists is at
            ``slot(i, i + 1)``. They are read in place by ``apply``.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        qpos_adr: ArrayLike,
        dof_adr: ArrayLike,
        actuator_ids: ArrayLike,
        stiffness: ArrayLike,
        damping: ArrayLike,
        torque_limits: ArrayLike,
    ) -> None:
        qpos = np.asarray(qpos_adr, dtype=np.intp).ravel()
        dof = np.asarray(dof_adr, dtype=np.intp).ravel()
        acts = np.asarray(actuator_ids, dtype=np.intp).ravel()
        K, D, L = (
            np.asarray(x, dtype=np.float64).ravel() for x in (stiffness, damping, torque_limits)
        )
        if not (len(qpos) == len(dof) == len(acts) == len(K) == len(D) == len(L)):
            raise ValueError("JointImpedance needs the same number of joints, actuators and gains.")
        q0, d0 = int(qpos.min()), int(dof.min())
        blocked = np.array_equal(qpos - q0, dof - d0)
        if blocked:
            width = int((qpos - q0).max()) + 1
            self.rel: NDArray[np.intp] = qpos - q0
            self.qpos_idx: slice | NDArray[np.intp] = slice(q0, q0 + width)
            self.dof_idx: slice | NDArray[np.intp] = slice(d0, d0 + width)
        else:
            width = len(qpos)
            self.rel = np.arange(width)
            self.qpos_idx, self.dof_idx = qpos, dof
        self.K, self.D, self.limit = np.zeros(width), np.zeros(width), np.zeros(width)
        self.K[self.rel], self.D[self.rel], self.limit[self.rel] = K, D, L
        self.neg_limit = -self.limit
        gear = model.actuator_gear[acts, 0]
        # Unit gears (torque motors) need no division: the product by 1 is exact, and skipped.
        self.inv_gear: NDArray[np.float64] | None = None if np.all(gear == 1.0) else 1.0 / gear
        self.act_idx = _as_index(acts)
        self.q_d = np.zeros(width)
        self.qd_d = np.zeros(width)
        self.tau = np.zeros(width)
        self._err = np.zeros(width)
        self._blocked = blocked
        self._views: tuple[Any, ...] | None = None

    def slot(self, start: int, stop: int) -> slice | NDArray[np.intp]:
        """Index into ``q_d`` / ``qd_d`` of the constructor's joints ``start:stop``."""
        return _as_index(self.rel[start:stop])

    def set_target(self, q_d: ArrayLike, qd_d: ArrayLike) -> None:
        """Targets (n,) of all joints, in the constructor's order."""
        self.q_d[self.rel] = q_d
        self.qd_d[self.rel] = qd_d

    def _bind(self, data: mujoco.MjData) -> tuple[Any, ...]:
        """(data, qpos, qvel, qfrc_bias, ctrl) of the law's joints in ``data``; with the block
        layout these are views, kept for the next calls on the same data (fewer binding calls
        per physics step)."""
        views = (
            data,
            data.qpos[self.qpos_idx],
            data.qvel[self.dof_idx],
            data.qfrc_bias[self.dof_idx],
            data.ctrl,
        )
        if self._blocked:
            self._views = views
        return views

    def apply(self, data: mujoco.MjData) -> None:
        """Writes the clipped torques into ``data.ctrl`` (call between mj_step1 and mj_step2)."""
        views = self._views
        if views is None or views[0] is not data:
            views = self._bind(data)
        _, qpos, qvel, qfrc_bias, ctrl = views
        tau, err = self.tau, self._err
        np.subtract(self.q_d, qpos, out=tau)
        tau *= self.K
        np.subtract(self.qd_d, qvel, out=err)
        err *= self.D
        tau += err
        tau += qfrc_bias
        np.minimum(tau, self.limit, out=tau)
        np.maximum(tau, self.neg_limit, out=tau)
        if self.inv_gear is None:
            ctrl[self.act_idx] = tau[self.rel]
        else:
            ctrl[self.act_idx] = tau[self.rel] * self.inv_gear


def arms_impedance(model: mujoco.MjModel, ids: Any, config: ControlConfig) -> JointImpedance:
    """The joint impedance of both arms of a task scene: the right arm's 7 joints, then the
    left arm's; the caller sets the targets (``set_target``, 14 values).

    Args:
        model: Task scene model.
        ids: ``envs.task_env.SceneIds`` (``right`` / ``left`` with ``qpos``, ``dof``,
            ``actuators``).
        config: Gains and torque limits (the same for both arms).
    """
    K, D, L = (
        np.asarray(x, dtype=np.float64)
        for x in (config.stiffness, config.damping, config.torque_limits)
    )
    return JointImpedance(
        model,
        np.concatenate([ids.right.qpos, ids.left.qpos]),
        np.concatenate([ids.right.dof, ids.left.dof]),
        np.concatenate([ids.right.actuators, ids.left.actuators]),
        np.tile(K, 2),
        np.tile(D, 2),
        np.tile(L, 2),
    )


class ReachMonitor:
    """``ik_failed`` when the IK error stays above the tolerances for longer than the grace."""

    def __init__(self, config: ControlConfig) -> None:
        self.config = config
        self.bad_since: float | None = None

    def update(self, t: float, e_pos: float, e_rot: float) -> str | None:
        """The failure detail at time ``t`` given the IK errors, or None."""
        cfg = self.config
        if e_pos <= cfg.ik_position_tolerance and e_rot <= cfg.ik_orientation_tolerance:
            self.bad_since = None
            return None
        if self.bad_since is None:
            self.bad_since = t
        elif t - self.bad_since > cfg.ik_grace_s:
            return (
                f"the IK could not reach the plan from t = {self.bad_since:.3f} s "
                f"(error {e_pos:.3f} m, {e_rot:.3f} rad)"
            )
        return None


def _as_index(indices: ArrayLike) -> slice | NDArray[np.intp]:
    """A slice when the indices are contiguous and increasing, else an index array."""
    idx = np.asarray(indices, dtype=np.intp).ravel()
    if len(idx) > 0 and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx
