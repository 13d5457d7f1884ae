"""Task frames: a rotation ``A`` (3, 3) and an origin ``b`` (3,) in the world frame."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from fwmg.errors import InvalidFrameError
from fwmg.quaternion import rotations_from_wxyz, wxyz_from_matrix

ROTATION_TOLERANCE = 1e-6
"""Largest allowed ``|A^T A - I|`` entry and ``|det A - 1|`` for a rotation matrix."""


def _as_rotation(A: ArrayLike) -> NDArray[np.float64]:
    A_arr = np.array(A, dtype=np.float64)
    if A_arr.shape != (3, 3):
        raise InvalidFrameError(f"Frame rotation A must have shape (3, 3), got {A_arr.shape}.")
    if not np.all(np.isfinite(A_arr)):
        raise InvalidFrameError("Frame rotation A contains NaN or inf; it must be finite.")
    orth_err = float(np.max(np.abs(A_arr.T @ A_arr - np.eye(3))))
    if orth_err > ROTATION_TOLERANCE:
        raise InvalidFrameError(
            f"Frame rotation A is not orthonormal (max |A^T A - I| = {orth_err:.3g}, "
            f"tolerance {ROTATION_TOLERANCE:g}); A must be a rotation matrix."
        )
    det = float(np.linalg.det(A_arr))
    if abs(det - 1.0) > ROTATION_TOLERANCE:
        raise InvalidFrameError(
            f"Frame rotation A has determinant {det:.6g}; a rotation has determinant +1 "
            "(a reflection, det -1, is not allowed)."
        )
    return A_arr


def _as_position(b: ArrayLike) -> NDArray[np.float64]:
    b_arr = np.array(b, dtype=np.float64)
    if b_arr.shape != (3,):
        raise InvalidFrameError(f"Frame origin b must have shape (3,), got {b_arr.shape}.")
    if not np.all(np.isfinite(b_arr)):
        raise InvalidFrameError("Frame origin b contains NaN or inf; it must be finite.")
    return b_arr


@dataclass(frozen=True, init=False, eq=False)
class Frame:
    """A task frame ``{A, b}``: maps local coordinates ``p`` to world ``A p + b``.

    Attributes:
        A: Rotation of the frame in the world, shape (3, 3), orthonormal with det +1.
        b: Origin of the frame in the world, shape (3,), metres.
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]

    def __init__(self, A: ArrayLike, b: ArrayLike) -> None:
        A_arr = _as_rotation(A)
        b_arr = _as_position(b)
        A_arr.setflags(write=False)
        b_arr.setflags(write=False)
        object.__setattr__(self, "A", A_arr)
        object.__setattr__(self, "b", b_arr)

    @classmethod
    def identity(cls) -> Frame:
        return cls(np.eye(3), np.zeros(3))

    @classmethod
    def from_pose(cls, position: ArrayLike, quat_wxyz: ArrayLike) -> Frame:
        """Frame from a position (3,) and a unit quaternion (4,) in ``wxyz`` order."""
        q = np.asarray(quat_wxyz, dtype=np.float64)
        if q.shape != (4,):
            raise InvalidFrameError(
                f"Quaternion must have shape (4,) in wxyz order, got {q.shape}."
            )
        norm = float(np.linalg.norm(q))
        if not np.isfinite(norm) or norm < 1e-9:
            raise InvalidFrameError("Quaternion must be finite and non-zero (wxyz order).")
        A = rotations_from_wxyz(q / norm).as_matrix()
        return cls(A, position)

    @classmethod
    def from_matrix(cls, T: ArrayLike) -> Frame:
        """Frame from a homogeneous transform (4, 4)."""
        T_arr = np.asarray(T, dtype=np.float64)
        if T_arr.shape != (4, 4):
            raise InvalidFrameError(
                f"Homogeneous transform must have shape (4, 4), got {T_arr.shape}."
            )
        return cls(T_arr[:3, :3], T_arr[:3, 3])

    def as_matrix(self) -> NDArray[np.float64]:
        """Homogeneous transform (4, 4) from frame coordinates to world."""
        T = np.eye(4)
        T[:3, :3] = self.A
        T[:3, 3] = self.b
        return T

    @property
    def quat_wxyz(self) -> NDArray[np.float64]:
        """Orientation as a unit quaternion (4,), ``wxyz``, with ``w >= 0``."""
        return wxyz_from_matrix(self.A)

    def inverse(self) -> Frame:
        return Frame(self.A.T, -self.A.T @ self.b)

    def compose(self, other: Frame) -> Frame:
        """``self ∘ other``: the frame ``other`` (given in ``self``'s coordinates) in the world."""
        return Frame(self.A @ other.A, self.A @ other.b + self.b)

    def relative_to(self, parent: Frame) -> Frame:
        """This frame expressed in ``parent``'s coordinates: ``parent^-1 ∘ self``."""
        return Frame(parent.A.T @ self.A, parent.A.T @ (self.b - parent.b))

    def to_world(self, points_local: ArrayLike) -> NDArray[np.float64]:
        """Map points (..., 3) from frame coordinates to world: ``A p + b``."""
        p = np.asarray(points_local, dtype=np.float64)
        return np.asarray(p @ self.A.T + self.b)

    def to_local(self, points_world: ArrayLike) -> NDArray[np.float64]:
        """Map points (..., 3) from world to frame coordinates: ``A^T (x - b)``."""
        x = np.asarray(points_world, dtype=np.float64)
        return np.asarray((x - self.b) @ self.A)

    def allclose(self, other: Frame, atol: float = 1e-9) -> bool:
        return bool(
            np.allclose(self.A, other.A, atol=atol) and np.allclose(self.b, other.b, atol=atol)
        )

    def to_dict(self) -> dict[str, Any]:
        return {"A": self.A.tolist(), "b": self.b.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Frame:
        try:
            return cls(data["A"], data["b"])
        except KeyError as exc:
            raise InvalidFrameError(f"Frame dict needs keys 'A' and 'b', missing {exc}.") from None

    def __repr__(self) -> str:
        rv = Rotation.from_matrix(self.A).as_rotvec()
        return f"Frame(b={np.round(self.b, 4).tolist()}, rotvec={np.round(rv, 4).tolist()})"
