"""Rotations and frames of the scene: a situation's container frames (frame 1 on the table,
frame 2 in the left hand), the side grasp's approach azimuth and the minimal rotation.

Container frame ``C`` (frame 1 for the source, frame 2 for the target): origin at the centre of
the container's opening (vase mouth) or tip (holder rod), z axis along the container's axis
pointing out of the opening / up the rod.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.frames import Frame


def rot_z(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def quat_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def frame_from(rotation: ArrayLike, position: ArrayLike) -> Frame:
    return Frame(np.asarray(rotation, dtype=np.float64), np.asarray(position, dtype=np.float64))


def source_frame(x: float, y: float, yaw: float, opening_height: float) -> Frame:
    """Frame 1 in the world: the container stands on the table at (x, y), rotated by yaw."""
    return frame_from(rot_z(yaw), [x, y, opening_height])


def target_frame(position: ArrayLike, tilt: float, yaw: float) -> Frame:
    """Frame 2 in the world: ``A = Rz(yaw) Rx(-tilt)``, so at yaw 0 the axis leans to +y."""
    return frame_from(rot_z(yaw) @ rot_x(-tilt), position)


def grasp_approach_yaw(
    source: Frame, target: Frame, grasp_point: ArrayLike, yaw_step: float
) -> float:
    """Approach azimuth (rad, in the source frame, a multiple of ``yaw_step``, the task's
    ``GRASP_YAW_STEP``) of the side grasp for carrying the object from ``source`` to ``target``.

    The approach (TCP z) lies along the axis the object is tilted about on the way,
    ``z_s x z_t``, on the side facing away from the right arm's base. The object then turns in
    the plane of the fingers, where the pads hold it by their normal force; about any other axis
    gravity twists a long object against the pads' friction. It also keeps the right hand on
    the far side of the container from the left hand, which grips the target from the side the
    container leans away from.
    """
    z_s, z_t = source.A[:, 2], target.A[:, 2]
    tilt_axis = np.cross(z_s, z_t)
    p = np.asarray(grasp_point, dtype=np.float64)
    outward = np.array([p[0], p[1], 0.0])
    if np.linalg.norm(tilt_axis) < 1e-9:
        wanted = outward
    else:
        wanted = tilt_axis if tilt_axis @ outward >= 0 else -tilt_axis
    local = source.A.T @ wanted
    yaw = math.atan2(local[1], local[0])
    return float(round(yaw / yaw_step) * yaw_step)


def minimal_rotation(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The smallest rotation (3, 3) taking unit vector ``a`` onto unit vector ``b`` (Rodrigues)."""
    a_u = np.asarray(a, dtype=np.float64) / np.linalg.norm(a)
    b_u = np.asarray(b, dtype=np.float64) / np.linalg.norm(b)
    v = np.cross(a_u, b_u)
    c = float(a_u @ b_u)
    if c < -1.0 + 1e-12:
        raise ValueError("minimal_rotation is undefined for opposite vectors.")
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)
