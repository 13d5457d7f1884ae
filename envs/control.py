"""Right-arm control: mink differential IK at the control rate, joint impedance at the physics rate.

Two loops (rates in ``ControlConfig``; the defaults are a 100 Hz control tick over the scene's
physics step, e.g. 500 Hz):

* Control tick (``control_dt``): mink solves the differential IK of the right arm's seven joints
  toward the plan's TCP pose. The IK runs on a robot-only model (``assets/panda/panda.xml``: the
  arm, the hand and its two finger joints, nothing else), so the objects' free joints and the left
  arm are not part of the problem at all. Tasks: a ``FrameTask`` on the ``tcp`` site
  (position cost 1, orientation cost ``orientation_cost``) and a ``PostureTask`` toward the
  initial configuration with a small cost (it only resolves the arm's redundancy); limits:
  ``ConfigurationLimit`` and ``VelocityLimit`` (Franka's published joint speed limits times
  ``velocity_scale``); solver daqp. The IK velocity ``v`` is integrated into the desired
  configuration ``q_d <- q_d + v dt`` (open loop on ``q_d``: the IK never sees the measured
  state, so contacts do not feed back into the plan) and ``qd_d = v``.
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
QP has no solution (``mink.NoSolutionFound``).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from pathlib import Path

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

PANDA_XML = Path(__file__).resolve().parents[1] / "assets" / "panda" / "panda.xml"
"""The robot-only Panda model the IK runs on."""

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
        ik_position_tolerance: IK error (m) above which the IK is "not reaching" the plan.
        ik_orientation_tolerance: IK error (rad) above which the IK is "not reaching".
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
    ik_position_tolerance: float = 0.01
    ik_orientation_tolerance: float = 0.05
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
        self.limits = [
            mink.ConfigurationLimit(self.model),
            mink.VelocityLimit(self.model, velocities),
        ]
        n_rows = 4 * self.model.nv
        self._lower = np.full(n_rows, -1e30)
        self._sense = np.zeros(n_rows, dtype=ctypes.c_int)
        self._base_inv: mink.SE3 | None = None
        if base_pose is not None:
            pos, quat = base_pose
            base = mink.SE3.from_rotation_and_translation(
                mink.SO3(np.asarray(quat, dtype=np.float64)), np.asarray(pos, dtype=np.float64)
            )
            self._base_inv = base.inverse()
        self.qd = np.zeros(7)

    @property
    def q(self) -> NDArray[np.float64]:
        """(7,) desired arm configuration q_d."""
        return np.asarray(self.configuration.q[self.arm_qpos])

    def tcp_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """TCP position (3,) and xmat (9,) of the IK model at q_d, in the IK model's world."""
        data = self.configuration.data
        return data.site_xpos[self.tcp_id].copy(), data.site_xmat[self.tcp_id].copy()

    def step(
        self, target_pos: NDArray[np.float64], target_quat: NDArray[np.float64], dt: float
    ) -> tuple[float, float]:
        """One IK tick toward the TCP target (scene world, wxyz); integrates q_d.

        Returns:
            (position error m, orientation error rad) between target and the IK TCP after the
            tick.

        Raises:
            mink.NoSolutionFound: When the QP fails.
        """
        target = mink.SE3.from_rotation_and_translation(mink.SO3(target_quat), target_pos)
        if self._base_inv is not None:
            target = self._base_inv @ target
        self.frame_task.set_target(target)
        # mink builds the QP; daqp is called directly (qpsolvers' dispatch would double the
        # cost of a tick). A failed solve is mink's NoSolutionFound, as in mink.solve_ik.
        problem = mink.build_ik(
            self.configuration, self.tasks, dt, damping=self.config.ik_damping, limits=self.limits
        )
        x, _, exitflag, _ = daqp.solve(
            problem.P,
            problem.q,
            problem.G,
            problem.h,
            self._lower[: len(problem.h)],
            self._sense[: len(problem.h)],
        )
        if exitflag <= 0 or not np.all(np.isfinite(x)):
            raise mink.NoSolutionFound("daqp")
        v = x / dt
        self.configuration.integrate_inplace(v, dt)
        self.qd = v[self.arm_dof].copy()
        data = self.configuration.data
        if self._base_inv is None:
            return _pose_error(
                data.site_xpos[self.tcp_id], data.site_xmat[self.tcp_id], target_pos, target_quat
            )
        return _pose_error(
            data.site_xpos[self.tcp_id],
            data.site_xmat[self.tcp_id],
            target.translation(),
            target.rotation().wxyz,
        )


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

    Index arrays are precomputed; when the joints' qpos / dof / actuator addresses are
    contiguous, slices are used (no copies of fancy indexing in the per-step law).

    Args:
        model: Scene model.
        qpos_adr: (n,) qpos addresses of the joints.
        dof_adr: (n,) dof addresses.
        actuator_ids: (n,) torque actuators driving them (gear 1).
        stiffness, damping, torque_limits: (n,) gains and clip.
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
        self.qpos_idx = _as_index(qpos_adr)
        self.dof_idx = _as_index(dof_adr)
        self.act_idx = _as_index(actuator_ids)
        self.K = np.asarray(stiffness, dtype=np.float64)
        self.D = np.asarray(damping, dtype=np.float64)
        self.limit = np.asarray(torque_limits, dtype=np.float64)
        gear = model.actuator_gear[np.asarray(actuator_ids), 0]
        self.inv_gear = 1.0 / gear
        n = len(self.K)
        self.q_d = np.zeros(n)
        self.qd_d = np.zeros(n)
        self.tau = np.zeros(n)

    def set_target(self, q_d: ArrayLike, qd_d: ArrayLike) -> None:
        self.q_d[:] = q_d
        self.qd_d[:] = qd_d

    def apply(self, data: mujoco.MjData) -> None:
        """Writes the clipped torques into ``data.ctrl`` (call between mj_step1 and mj_step2)."""
        tau = self.tau
        np.subtract(self.q_d, data.qpos[self.qpos_idx], out=tau)
        tau *= self.K
        tau += self.D * (self.qd_d - data.qvel[self.dof_idx])
        tau += data.qfrc_bias[self.dof_idx]
        np.clip(tau, -self.limit, self.limit, out=tau)
        data.ctrl[self.act_idx] = tau * self.inv_gear


def _as_index(indices: ArrayLike) -> slice | NDArray[np.intp]:
    """A slice when the indices are contiguous and increasing, else an index array."""
    idx = np.asarray(indices, dtype=np.intp).ravel()
    if len(idx) > 0 and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx
