"""mink's compiled Lie-group kernels, ported to numba operation for operation.

Why: the IK QPs (``envs.sim.ik_qp``) are assembled inside one compiled call per tick, and a
compiled call cannot reach mink's C extension (``mink.lie._lie_ops_c``, see
``envs.sim.mink_native``). These are its C functions line for line: the same expressions,
evaluated in the same order, each operation rounded on its own (no fused multiply-adds, no
reassociation: numba's default, as the x86-64 C extension is compiled without FMA), the same
libm calls. So each returns mink's numbers to the last bit, which ``tests/test_se3_kernels.py``
checks against the C kernels on random poses, small rotations and the branches between.

Poses are ``wxyz_xyz`` (7,) arrays, tangents ``[v; omega]`` (6,), matrices row-major.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

EPS = 1e-10
"""mink's threshold below which an angle takes its series expansion."""


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _quat_rotate(
    out: NDArray[np.float64], v: NDArray[np.float64], at: int, q: NDArray[np.float64]
) -> None:
    """``out`` = ``v[at:at + 3]`` rotated by the quaternion ``q``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    v0, v1, v2 = v[at], v[at + 1], v[at + 2]
    tx = 2.0 * (y * v2 - z * v1)
    ty = 2.0 * (z * v0 - x * v2)
    tz = 2.0 * (x * v1 - y * v0)
    out[0] = v0 + w * tx + (y * tz - z * ty)
    out[1] = v1 + w * ty + (z * tx - x * tz)
    out[2] = v2 + w * tz + (x * ty - y * tx)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _skew3(v0: float, v1: float, v2: float) -> NDArray[np.float64]:
    out = np.empty(9)
    out[0], out[1], out[2] = 0.0, -v2, v1
    out[3], out[4], out[5] = v2, 0.0, -v0
    out[6], out[7], out[8] = -v1, v0, 0.0
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _mat33_mul(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    C = np.empty(9)
    for i in range(3):
        for j in range(3):
            C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j]
    return C


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _mat33_transpose(m: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.empty(9)
    out[0], out[1], out[2] = m[0], m[3], m[6]
    out[3], out[4], out[5] = m[1], m[4], m[7]
    out[6], out[7], out[8] = m[2], m[5], m[8]
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _so3_log(wxyz: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation vector of the quaternion ``wxyz[:4]``."""
    q0, q1, q2, q3 = wxyz[0], wxyz[1], wxyz[2], wxyz[3]
    if q0 < 0.0:
        q0, q1, q2, q3 = -q0, -q1, -q2, -q3
    omega = np.zeros(3)
    norm = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3)
    if norm > 0.0:
        inv = 1.0 / norm
        q1 *= inv
        q2 *= inv
        q3 *= inv
    if norm < EPS:
        return omega
    angle = 2.0 * math.atan2(norm, q0)
    omega[0], omega[1], omega[2] = angle * q1, angle * q2, angle * q3
    return omega


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _so3_ljacinv(w0: float, w1: float, w2: float) -> NDArray[np.float64]:
    theta = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    t2 = theta * theta
    if theta < EPS:
        beta = (1.0 / 12.0) * (1.0 + t2 / 60.0 * (1.0 + t2 / 42.0 * (1.0 + t2 / 40.0)))
    else:
        beta = (1.0 / t2) * (1.0 - (theta * math.sin(theta) / (2.0 * (1.0 - math.cos(theta)))))
    inner = w0 * w0 + w1 * w1 + w2 * w2
    omega = (w0, w1, w2)
    out = np.empty(9)
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = beta * (omega[i] * omega[j] - (inner if i == j else 0.0))
    a0, a1, a2 = -0.5 * w0, -0.5 * w1, -0.5 * w2
    out[1] += -a2
    out[2] += a1
    out[3] += a2
    out[5] += -a0
    out[6] += -a1
    out[7] += a0
    out[0] += 1.0
    out[4] += 1.0
    out[8] += 1.0
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def mat33_to_quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternion (wxyz) of a rotation matrix (9,): Shepperd's method, then normalised."""
    q = np.empty(4)
    tr = R[0] + R[4] + R[8]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        q[0] = 0.25 * s
        q[1] = (R[7] - R[5]) / s
        q[2] = (R[2] - R[6]) / s
        q[3] = (R[3] - R[1]) / s
    elif R[0] > R[4] and R[0] > R[8]:
        s = math.sqrt(1.0 + R[0] - R[4] - R[8]) * 2.0
        q[0] = (R[7] - R[5]) / s
        q[1] = 0.25 * s
        q[2] = (R[1] + R[3]) / s
        q[3] = (R[2] + R[6]) / s
    elif R[4] > R[8]:
        s = math.sqrt(1.0 + R[4] - R[0] - R[8]) * 2.0
        q[0] = (R[2] - R[6]) / s
        q[1] = (R[1] + R[3]) / s
        q[2] = 0.25 * s
        q[3] = (R[5] + R[7]) / s
    else:
        s = math.sqrt(1.0 + R[8] - R[0] - R[4]) * 2.0
        q[0] = (R[3] - R[1]) / s
        q[1] = (R[2] + R[6]) / s
        q[2] = (R[5] + R[7]) / s
        q[3] = 0.25 * s
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n > 0.0:
        inv = 1.0 / n
        q[0] *= inv
        q[1] *= inv
        q[2] *= inv
        q[3] *= inv
    return q


@numba.njit(cache=True, nogil=True, error_model="numpy")
def xmat_xpos_to_wxyz_xyz(
    xmat: NDArray[np.float64], xpos: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The pose (7,) of a MuJoCo frame's ``xmat`` (9,) and ``xpos`` (3,)."""
    out = np.empty(7)
    q = mat33_to_quat(xmat)
    out[0], out[1], out[2], out[3] = q[0], q[1], q[2], q[3]
    out[4], out[5], out[6] = xpos[0], xpos[1], xpos[2]
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def se3_inverse_multiply(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a^-1 @ b`` (7,)."""
    inv_q = np.empty(4)
    inv_q[0], inv_q[1], inv_q[2], inv_q[3] = a[0], -a[1], -a[2], -a[3]
    neg_t = np.empty(3)
    neg_t[0], neg_t[1], neg_t[2] = -a[4], -a[5], -a[6]
    inv_t = np.empty(3)
    _quat_rotate(inv_t, neg_t, 0, inv_q)
    out = np.empty(7)
    p, q = inv_q, b
    out[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    out[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    out[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    out[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]
    rotated = np.empty(3)
    _quat_rotate(rotated, b, 4, inv_q)
    out[4] = rotated[0] + inv_t[0]
    out[5] = rotated[1] + inv_t[1]
    out[6] = rotated[2] + inv_t[2]
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def se3_log(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """The tangent ``[v; omega]`` (6,) of a pose."""
    omega = _so3_log(pose)
    theta = math.sqrt(omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2])
    t2 = theta * theta
    skw = _skew3(omega[0], omega[1], omega[2])
    skw2 = _mat33_mul(skw, skw)
    vinv = np.empty(9)
    if t2 < EPS:
        for i in range(9):
            vinv[i] = -0.5 * skw[i] + skw2[i] / 12.0
    else:
        half = 0.5 * theta
        coeff = (1.0 - 0.5 * theta * math.cos(half) / math.sin(half)) / t2
        for i in range(9):
            vinv[i] = -0.5 * skw[i] + coeff * skw2[i]
    vinv[0] += 1.0
    vinv[4] += 1.0
    vinv[8] += 1.0
    x, y, z = pose[4], pose[5], pose[6]  # the translation
    tangent = np.empty(6)
    tangent[0] = vinv[0] * x + vinv[1] * y + vinv[2] * z
    tangent[1] = vinv[3] * x + vinv[4] * y + vinv[5] * z
    tangent[2] = vinv[6] * x + vinv[7] * y + vinv[8] * z
    tangent[3], tangent[4], tangent[5] = omega[0], omega[1], omega[2]
    return tangent


@numba.njit(cache=True, nogil=True, error_model="numpy")
def se3_rminus(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a ⊖ b = log(b^-1 @ a)`` (6,)."""
    return se3_log(se3_inverse_multiply(b, a))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _get_q(c: NDArray[np.float64]) -> NDArray[np.float64]:
    theta = math.sqrt(c[3] * c[3] + c[4] * c[4] + c[5] * c[5])
    t2 = theta * theta
    A = 0.5
    if t2 < EPS:
        B = (1.0 / 6.0) + (1.0 / 120.0) * t2
        C = -(1.0 / 24.0) + (1.0 / 720.0) * t2
        D = -(1.0 / 60.0)
    else:
        t4 = t2 * t2
        st = math.sin(theta)
        ct = math.cos(theta)
        B = (theta - st) / (t2 * theta)
        C = (1.0 - 0.5 * t2 - ct) / t4
        D = (2.0 * theta - 3.0 * st + theta * ct) / (2.0 * t4 * theta)
    V = _skew3(c[0], c[1], c[2])
    W = _skew3(c[3], c[4], c[5])
    VW = _mat33_mul(V, W)
    WV = _mat33_transpose(VW)
    WVW = _mat33_mul(WV, W)
    VWW = _mat33_mul(VW, W)
    VWW_T = _mat33_transpose(VWW)
    WVWW = _mat33_mul(WVW, W)
    WWVW = _mat33_mul(W, WVW)
    Q = np.empty(9)
    for i in range(9):
        Q[i] = (
            A * V[i]
            + B * (WV[i] + VW[i] + WVW[i])
            - C * (VWW[i] - VWW_T[i] - 3.0 * WVW[i])
            + D * (WVWW[i] + WWVW[i])
        )
    return Q


@numba.njit(cache=True, nogil=True, error_model="numpy")
def se3_jlog(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """The right Jacobian inverse of ``log`` at a pose, (6, 6)."""
    tangent = se3_log(pose)
    neg = np.empty(6)
    for i in range(6):
        neg[i] = -tangent[i]
    jlog = np.zeros((6, 6))
    theta_sq = neg[3] * neg[3] + neg[4] * neg[4] + neg[5] * neg[5]
    if theta_sq < EPS:
        for i in range(6):
            jlog[i, i] = 1.0
        return jlog
    Q = _get_q(neg)
    lji = _so3_ljacinv(neg[3], neg[4], neg[5])
    for i in range(3):
        for j in range(3):
            jlog[i, j] = lji[3 * i + j]
            jlog[i + 3, j + 3] = lji[3 * i + j]
    JQJ = _mat33_mul(lji, _mat33_mul(Q, lji))
    for i in range(3):
        for j in range(3):
            jlog[i, j + 3] = -JQJ[3 * i + j]
    return jlog


@numba.njit(cache=True, nogil=True, error_model="numpy")
def se3_rotation_adjoint_from_xmat(xmat: NDArray[np.float64]) -> NDArray[np.float64]:
    """The adjoint (6, 6) of the rotation ``xmat^T`` (frame-to-world inverse, no translation)."""
    Rt = _mat33_transpose(xmat)
    adj = np.zeros((6, 6))
    for i in range(3):
        for j in range(3):
            adj[i, j] = Rt[3 * i + j]
            adj[i + 3, j + 3] = Rt[3 * i + j]
    return adj
