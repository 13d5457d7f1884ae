"""The IKs' QPs, compiled: the trial IK's QP and pose error, one call each per control tick, and
the reachability IK's task residuals and limit bounds, one call per iteration.

``envs.sim.arm_ik.ArmIK`` solves mink's IK QP at every tick of every plan check and trial
(``min 1/2 dq' H dq + c' dq`` over a box). Assembled from numpy calls and mink's kernels, that
was about 30 calls of a few microseconds each, most of a tick's time; here it is one call.
``envs.sim.reach.ReachIK`` (situation sampling) gets its residuals the same way.

The numbers are mink's to the last bit (``tests/test_control.py`` compares them with mink's own
``compute_qp_objective`` / ``compute_qp_inequalities``): the Lie-group kernels are mink's
ported operation for operation (``envs.sim.se3_kernels``), every element-wise step is the one
numpy takes, and the matrix products go through BLAS as numpy's do (numba's ``np.dot``), so
their sums are accumulated in the same order where both link OpenBLAS kernels that agree
(:func:`products_match_numpy`, checked once per process; elsewhere the IKs take mink's path).
NaNs aside: their sign bits may differ from the C kernels'.
"""

from __future__ import annotations

import functools
import math
import sys

import numba
import numpy as np
from numpy.typing import NDArray

from envs.sim import se3_kernels
from envs.sim.kernel_cache import forget_when_changed, kernels_of
from envs.sim.se3_kernels import (
    se3_inverse_multiply,
    se3_jlog,
    se3_rminus,
    se3_rotation_adjoint_from_xmat,
    xmat_xpos_to_wxyz_xyz,
)

# Rows of ArmIK's constant terms, ``terms`` below (each of nv entries).
POSTURE_COST, POSTURE_H, POSITION_UPPER, POSITION_LOWER = 0, 1, 2, 3
N_TERM_ROWS = 4
# Entries of ArmIK's scalars, ``scalars`` below.
FRAME_GAIN, FRAME_LM_DAMPING, POSTURE_GAIN, IK_DAMPING, POSITION_GAIN = 0, 1, 2, 3, 4
N_SCALARS = 5


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _frame_residual(
    xmat: NDArray[np.float64],
    tcp_pos: NDArray[np.float64],
    target: NDArray[np.float64],
    jac: NDArray[np.float64],
    cost: NDArray[np.float64],
    gain: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``mink.FrameTask``'s weighted residual of a site at ``xmat`` (9,), ``tcp_pos`` (3,) with
    the world Jacobian ``jac`` (6, nv) toward ``target`` (wxyz_xyz): ``e = -cost gain error``
    (6,) and ``W = cost J`` (6, nv)."""
    frame = xmat_xpos_to_wxyz_xyz(xmat, tcp_pos)
    error = se3_rminus(target, frame)
    jac_body = np.dot(se3_rotation_adjoint_from_xmat(xmat), jac)
    jacobian = np.dot(-se3_jlog(se3_inverse_multiply(target, frame)), jac_body)
    weighted_error = np.empty(6)
    weighted_jacobian = np.empty((6, jacobian.shape[1]))
    for i in range(6):
        weighted_error[i] = cost[i] * (-gain * error[i])
        for j in range(jacobian.shape[1]):
            weighted_jacobian[i, j] = cost[i] * jacobian[i, j]
    return weighted_error, weighted_jacobian


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _frame_objective(
    xmat: NDArray[np.float64],
    tcp_pos: NDArray[np.float64],
    target: NDArray[np.float64],
    jac: NDArray[np.float64],
    cost: NDArray[np.float64],
    gain: float,
    lm_damping: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``mink.FrameTask.compute_qp_objective`` (:func:`_frame_residual`'s arguments):
    ``H = W^T W + lm |e|^2 I`` (nv, nv) and ``c = -e^T W`` (nv,)."""
    weighted_error, weighted_jacobian = _frame_residual(xmat, tcp_pos, target, jac, cost, gain)
    mu = lm_damping * np.dot(weighted_error, weighted_error)
    H = np.dot(weighted_jacobian.T, weighted_jacobian)
    if mu > 0.0:
        nv = H.shape[0]
        for i in range(nv):
            for j in range(nv):
                H[i, j] = H[i, j] + mu * (1.0 if i == j else 0.0)
    return H, np.dot(-weighted_error, weighted_jacobian)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def add_posture_and_limits(
    H_frame: NDArray[np.float64],
    c_frame: NDArray[np.float64],
    q: NDArray[np.float64],
    q_posture: NDArray[np.float64],
    terms: NDArray[np.float64],
    velocity_upper: NDArray[np.float64],
    velocity_lower: NDArray[np.float64],
    scalars: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """``ArmIK``'s QP from the frame task's objective ``H_frame``, ``c_frame`` into ``out``
    (nv + 3, nv): rows ``:nv`` H, then c, upper, lower (see :func:`arm_ik_qp`)."""
    nv = q.shape[0]
    posture_gain, damping = scalars[POSTURE_GAIN], scalars[IK_DAMPING]
    position_gain = scalars[POSITION_GAIN]
    w, h = terms[POSTURE_COST], terms[POSTURE_H]
    c, upper, lower = out[nv], out[nv + 1], out[nv + 2]
    for i in range(nv):
        for j in range(nv):
            out[i, j] = H_frame[i, j]
        out[i, i] += h[i]
        out[i, i] += damping
        e = q[i] - q_posture[i]
        e *= posture_gain
        e *= w[i]
        e *= w[i]
        c[i] = e + c_frame[i]
        u = (terms[POSITION_UPPER, i] - q[i]) * position_gain
        v = velocity_upper[i]
        upper[i] = u if (u < v or u != u) else v  # np.minimum: NaN propagates
        lo = (terms[POSITION_LOWER, i] - q[i]) * position_gain
        v = velocity_lower[i]
        lower[i] = lo if (lo > v or lo != lo) else v  # np.maximum


@numba.njit(cache=True, nogil=True, error_model="numpy")
def arm_ik_qp(
    xmat: NDArray[np.float64],
    tcp_pos: NDArray[np.float64],
    target: NDArray[np.float64],
    jac: NDArray[np.float64],
    q: NDArray[np.float64],
    q_posture: NDArray[np.float64],
    frame_cost: NDArray[np.float64],
    terms: NDArray[np.float64],
    velocity_upper: NDArray[np.float64],
    velocity_lower: NDArray[np.float64],
    scalars: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """``ArmIK``'s QP into ``out`` (nv + 3, nv): rows ``:nv`` H, then c, upper, lower.

    ``terms`` (N_TERM_ROWS, nv): the posture cost ``w``, ``w^2``, the configuration limit's
    bounds (+-inf off its dofs); ``scalars``: the frame task's gain and LM damping, the
    posture gain, the IK damping, the configuration limit's gain. The objective is the frame
    task's, plus the posture task's ``diag(w^2)`` and ``w^2 gain (q - q*)``, plus the damping
    on the diagonal; the box is ``gain (q_max - q)`` and ``gain (q_min - q)`` capped by the
    velocity limit's ``+-dt v_max``.
    """
    H_frame, c_frame = _frame_objective(
        xmat, tcp_pos, target, jac, frame_cost, scalars[FRAME_GAIN], scalars[FRAME_LM_DAMPING]
    )
    add_posture_and_limits(
        H_frame, c_frame, q, q_posture, terms, velocity_upper, velocity_lower, scalars, out
    )


@numba.njit(cache=True, nogil=True, error_model="numpy")
def pose_error(
    quat: NDArray[np.float64],
    pos: NDArray[np.float64],
    target_pos: NDArray[np.float64],
    target_quat: NDArray[np.float64],
) -> tuple[float, float]:
    """Position (m) and rotation angle (rad) between a pose and a target pose (wxyz)."""
    d = np.empty(3)
    for i in range(3):
        d[i] = target_pos[i] - pos[i]
    dot = abs(np.dot(quat, target_quat))
    return math.sqrt(np.dot(d, d)), 2.0 * math.acos(dot if dot < 1.0 else 1.0)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def same_target(
    target_pos: NDArray[np.float64], target_quat: NDArray[np.float64], last: NDArray[np.float64]
) -> bool:
    """Whether a TCP target equals ``last`` (7,): position, then quaternion (exact equality,
    as ``np.array_equal``)."""
    for i in range(3):
        if not target_pos[i] == last[i]:
            return False
    for i in range(4):
        if not target_quat[i] == last[3 + i]:
            return False
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def velocity_of_step(
    x: NDArray[np.float64],
    dt: float,
    arm_dof: NDArray[np.intp],
    v: NDArray[np.float64],
    qd: NDArray[np.float64],
) -> bool:
    """The QP's step ``x`` as a velocity: ``v = x / dt`` (nv,) and the arm's ``qd = v[arm_dof]``;
    False (and nothing written) if a component of ``x`` is not finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    for i in range(x.shape[0]):
        v[i] = x[i] / dt
    for k in range(arm_dof.shape[0]):
        qd[k] = v[arm_dof[k]]
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def reach_ik_residuals(
    xmat: NDArray[np.float64],
    tcp_pos: NDArray[np.float64],
    target: NDArray[np.float64],
    jac: NDArray[np.float64],
    q: NDArray[np.float64],
    q_posture: NDArray[np.float64],
    frame_cost: NDArray[np.float64],
    posture_cost: NDArray[np.float64],
    limit_upper: NDArray[np.float64],
    limit_lower: NDArray[np.float64],
    limit_dofs: NDArray[np.intp],
    scalars: NDArray[np.float64],
    W: NDArray[np.float64],
    e: NDArray[np.float64],
    h: NDArray[np.float64],
) -> None:
    """The terms of ``mink.solve_ik``'s QP for ``envs.sim.reach.ReachIK`` (scalar joints only,
    so ``q1 ⊖ q2`` is ``q1 - q2``): the frame task's weighted residual into ``W[:6]``,
    ``e[:6]``, the posture task's into ``e[6:]`` (its ``W[6:]``, constant, is the caller's),
    the configuration limit's bounds ``gain [q_max - q; q - q_min]`` into ``h``. ``scalars``:
    the frame task's gain, the posture task's gain, the configuration limit's gain.

    ``H = W^T W`` and ``c = -e^T W`` are the caller's, by numpy: that ``W^T W`` is a ``syrk``
    over 6 + nv rows, which numba's ``gemm`` rounds alike only thanks to the zeros of ``W``.
    """
    nv = q.shape[0]
    frame_gain, posture_gain, limit_gain = scalars[0], scalars[1], scalars[2]
    weighted_error, weighted_jacobian = _frame_residual(
        xmat, tcp_pos, target, jac, frame_cost, frame_gain
    )
    for i in range(6):
        e[i] = weighted_error[i]
        for j in range(nv):
            W[i, j] = weighted_jacobian[i, j]
    for i in range(nv):
        e[6 + i] = posture_cost[i] * (-posture_gain * ((q[i] - q_posture[i]) / 1.0))
    n = limit_dofs.shape[0]
    for k in range(n):
        i = limit_dofs[k]
        h[k] = limit_gain * ((limit_upper[i] - q[i]) / 1.0)
        h[n + k] = limit_gain * ((q[i] - limit_lower[i]) / 1.0)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _blas_products(
    A: NDArray[np.float64], B: NDArray[np.float64], W: NDArray[np.float64], e: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    return np.dot(A, B), np.dot(W.T, W), np.dot(e, W)


@functools.cache
def products_match_numpy(nv: int) -> bool:
    """Whether the compiled kernels' matrix products (numba's ``np.dot``, through scipy's BLAS)
    equal numpy's ``@`` to the last bit on operands shaped as an IK's: a (6, 6) adjoint times a
    (6, nv) Jacobian, ``W.T @ W`` and ``e @ W`` of a frame task's ``W`` (6, nv), and dot
    products of 3, 4, 6 and nv entries; 50 random draws.

    The kernels' bit-identity with mink needs it. It holds with OpenBLAS's Haswell and Zen
    kernels; numpy's ``W.T @ W`` is a ``syrk`` and numba's a ``gemm``, which other kernels may
    round differently. Where it does not hold the IKs take mink's own path (slower, the same
    numbers as mink)."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        A, B = rng.normal(size=(6, 6)), rng.normal(size=(6, nv))
        W, e = rng.normal(size=(6, nv)), rng.normal(size=6)
        AB, WW, eW = _blas_products(A, B, W, e)
        if not (
            (A @ B).tobytes() == AB.tobytes()
            and (W.T @ W).tobytes() == WW.tobytes()
            and (e @ W).tobytes() == eW.tobytes()
        ):
            return False
        for n in (3, 4, 6, nv):
            x, y = rng.normal(size=n), rng.normal(size=n)
            if float(x @ y) != _dot(x, y):
                return False
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _dot(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:
    return np.dot(x, y)


# These kernels have envs.sim.se3_kernels' compiled in; numba would not notice an edit there.
forget_when_changed(kernels_of(sys.modules[__name__]), [se3_kernels.__file__], "ik_qp")
