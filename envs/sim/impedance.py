"""Joint impedance at the physics rate: ``tau = K (q_d - q) + D (qd_d - qd) + bias``, clipped.

:class:`JointImpedance` is the law on any set of scene joints; :func:`arms_impedance` builds it
for both arms of a task scene from the controller's gains (``envs.sim.control`` has the gains and
why).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.sim.control_config import ControlConfig
from envs.sim.indexing import as_index

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds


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
        # K, D, limit and -limit are the rows of _impedance's one array (views: an edit of
        # them in place reaches the law).
        self._gains = np.zeros((4, width))
        self.K, self.D, self.limit, self.neg_limit = self._gains
        self.K[self.rel], self.D[self.rel], self.limit[self.rel] = K, D, L
        np.negative(self.limit, out=self.neg_limit)
        self.q_d = np.zeros(width)
        self.qd_d = np.zeros(width)
        self.tau = np.zeros(width)
        self._act_ids = acts
        # ctrl = tau / gear as tau * (1 / gear); a unit gear's product is exact (torque motors).
        self._gear_scale = 1.0 / model.actuator_gear[acts, 0]
        self._blocked = blocked
        self._views: tuple[Any, ...] | None = None

    def slot(self, start: int, stop: int) -> slice | NDArray[np.intp]:
        """Index into ``q_d`` / ``qd_d`` of the constructor's joints ``start:stop``."""
        return as_index(self.rel[start:stop])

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
        _impedance(
            qpos,
            qvel,
            qfrc_bias,
            self.q_d,
            self.qd_d,
            self._gains,
            self._act_ids,
            self.rel,
            self._gear_scale,
            self.tau,
            ctrl,
        )


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _impedance(
    qpos: NDArray[np.float64],
    qvel: NDArray[np.float64],
    qfrc_bias: NDArray[np.float64],
    q_d: NDArray[np.float64],
    qd_d: NDArray[np.float64],
    gains: NDArray[np.float64],
    act_ids: NDArray[np.intp],
    rel: NDArray[np.intp],
    gear_scale: NDArray[np.float64],
    tau: NDArray[np.float64],
    ctrl: NDArray[np.float64],
) -> None:
    """``tau = K (q_d - q) + D (qd_d - qd) + bias`` clipped to ``+-limit`` (``gains``: rows K,
    D, limit, -limit), then ``ctrl[act_ids] = tau[rel] * gear_scale``: numpy's operations in
    numpy's order (``np.minimum`` / ``np.maximum`` propagate NaN), one call per physics step."""
    for i in range(tau.shape[0]):
        t = (q_d[i] - qpos[i]) * gains[0, i]
        t = t + (qd_d[i] - qvel[i]) * gains[1, i]
        t = t + qfrc_bias[i]
        bound = gains[2, i]
        t = t if (t < bound or t != t) else bound
        bound = gains[3, i]
        tau[i] = t if (t > bound or t != t) else bound
    for k in range(act_ids.shape[0]):
        ctrl[act_ids[k]] = tau[rel[k]] * gear_scale[k]


def arms_impedance(model: mujoco.MjModel, ids: SceneIds, config: ControlConfig) -> JointImpedance:
    """The joint impedance of both arms of a task scene: the right arm's 7 joints, then the
    left arm's; the caller sets the targets (``set_target``, 14 values).

    Args:
        model: Task scene model.
        ids: ``envs.sim.task_env.SceneIds`` (``right`` / ``left`` with ``qpos``, ``dof``,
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
