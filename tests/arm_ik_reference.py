"""The trial IK's tick by mink's public API alone: the reference ``envs.sim.arm_ik.ArmIK`` is
tested against, tick for tick and to the last bit (``tests/test_control.py``).

The frame and posture tasks' ``compute_qp_objective`` plus the damping, the limits'
``compute_qp_inequalities`` as boxes on ``dq``, daqp, ``Configuration.integrate_inplace`` and
the pose error by numpy; a converged tick on an unchanged target gives ``v = 0``, as ArmIK's.
"""

from __future__ import annotations

import ctypes
import math

import daqp
import mink
import mujoco
import numpy as np

from envs.package_data import PANDA_XML
from envs.sim import arm_ik
from envs.sim.control_config import ControlConfig


def reference_qp(
    conf: mink.Configuration,
    tasks: list[mink.Task],
    limits: list[mink.Limit],
    config: ControlConfig,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(H, c, upper, lower) of the IK QP at ``conf`` from the tasks' ``compute_qp_objective``,
    the damping and the limits' ``compute_qp_inequalities`` (boxes on ``dq``)."""
    nv = conf.model.nv
    H, c = np.zeros((nv, nv)), np.zeros(nv)
    for task in tasks:
        H_t, c_t = task.compute_qp_objective(conf)
        H += H_t
        c += c_t
    H.flat[:: nv + 1] += config.ik_damping
    upper, lower = np.full(nv, 1e30), np.full(nv, -1e30)
    for limit in limits:
        G, h = limit.compute_qp_inequalities(conf, dt)
        nb = len(h) // 2
        dofs = np.argmax(np.abs(G[:nb]), axis=1)
        upper[dofs] = np.minimum(upper[dofs], h[:nb])
        lower[dofs] = np.maximum(lower[dofs], -h[nb:])
    return H, c, upper, lower


class ReferenceIK:
    def __init__(self, q0: np.ndarray, config: ControlConfig) -> None:
        built = arm_ik.ArmIK(q0, config)  # the same model, tasks and limits
        self.config, self.model = config, arm_ik._load_robot_model(PANDA_XML)
        self.configuration = mink.Configuration(self.model, built.configuration.q.copy())
        self.tasks, self.limits = built.tasks, built.limits
        self.frame_task = built.frame_task
        self.arm_dof, self.tcp_id = built.arm_dof, built.tcp_id
        self.last: tuple[np.ndarray, np.ndarray] | None = None
        self.last_error = (math.inf, math.inf)
        self.qd = np.zeros(7)

    @property
    def q(self) -> np.ndarray:
        return self.configuration.q[: len(self.arm_dof)].copy()

    def step(self, pos: np.ndarray, quat: np.ndarray, dt: float) -> tuple[float, float]:
        unchanged = self.last is not None and (
            np.array_equal(pos, self.last[0]) and np.array_equal(quat, self.last[1])
        )
        if unchanged and self.last_error[0] < 1e-6 and self.last_error[1] < 1e-5:
            self.qd[:] = 0.0
            return self.last_error
        self.last = (pos.copy(), quat.copy())
        conf, nv = self.configuration, self.model.nv
        self.frame_task.set_target(mink.SE3(wxyz_xyz=np.concatenate([quat, pos])))
        H, c, upper, lower = reference_qp(conf, self.tasks, self.limits, self.config, dt)
        sense = np.zeros(nv, dtype=ctypes.c_int)
        x, _, exitflag, _ = daqp.solve(H, c, np.zeros((0, nv)), upper, lower, sense)
        assert exitflag > 0
        v = np.asarray(x) / dt
        conf.integrate_inplace(v, dt)
        self.qd[:] = v[self.arm_dof]
        data = conf.data
        tcp_quat = np.empty(4)
        mujoco.mju_mat2Quat(tcp_quat, data.site_xmat[self.tcp_id])
        d = pos - data.site_xpos[self.tcp_id]
        dot = min(1.0, abs(float(tcp_quat @ quat)))
        self.last_error = (math.sqrt(float(d @ d)), 2.0 * math.acos(dot))
        return self.last_error
