"""The authors' real flower-in-vase demonstrations (github.com/Reichenbar/FraMoGen).

A local clone ``root`` of the authors' repository holds, under ``root/3D_flower/``:

* ``left_to_right.npy``: the 4x4 homogeneous transform from the left arm's base frame to the
  right arm's base frame (``p_right = T p_left``);
* ``learning_demos/static_K.npy`` (K = 1..14): an array (10, T), one column per sample:
  rows 0-2 the left hand's position in the left base frame (m), rows 3-6 its quaternion
  (``xyzw``, scipy's order), rows 7-9 the right arm's TCP position in the right base frame.
  The authors' loader also reads (14, T) and (16, T) files (a right-hand quaternion, and a
  timestamp after each position and quaternion); the right TCP position then starts at row
  ``R / 2`` and is read from there.

The protocol (the authors' ``flower_learning.py``), in the right base frame (fwmg's world):

* frame 1 is the fixed source vase: identity rotation, origin (0.688, 0.092, 0.003) m;
* frame 2 is the target vase held by the left hand: the hand's pose at the first sample,
  mapped by ``left_to_right``, composed with the vase's mounting offset in the hand frame,
  translation (-0.0325, 0, 0) m and rotation euler ``xyz`` (0, 90, 0) degrees;
* the positions are the right TCP's, without the samples that lie at most 4 mm from the
  previous *sample* (the authors' ``remove_similar_points``; unlike
  :func:`fwmg.drop_close_points`, which measures from the previous kept point and keeps the
  last one);
* training demos static_5 and static_8, validation static_11 ... static_14.

The data is the authors', not shipped with fwmg: pass the path of a clone.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from fwmg.errors import DemoFileError, FwmgError
from fwmg.frames import Frame
from fwmg.trajectory import Demonstration

FLOWER_FOLDER = "3D_flower"
DEMO_FOLDER = "learning_demos"
TRANSFORM_FILE = "left_to_right.npy"

SOURCE_VASE_POSITION = (0.688, 0.092, 0.003)
"""Origin (m) of frame 1, the source vase, in the right base frame; its rotation is identity."""

VASE_IN_HAND_POSITION = (-0.0325, 0.0, 0.0)
VASE_IN_HAND_EULER_XYZ_DEG = (0.0, 90.0, 0.0)
"""The target vase's pose in the left hand's frame (extrinsic ``xyz`` euler angles)."""

MIN_STEP = 0.004
"""Metres; a sample at most this far from the previous sample is dropped."""

TRAINING_DEMOS = (5, 8)
VALIDATION_DEMOS = (11, 12, 13, 14)

RIGHT_POSITION_ROW = {10: 7, 14: 7, 16: 8}
"""First row of the right TCP position, by the number of rows of a demo file."""

LAYOUT = (
    f"<DIR>/{FLOWER_FOLDER}/{TRANSFORM_FILE} (4x4 transform, left base -> right base) and "
    f"<DIR>/{FLOWER_FOLDER}/{DEMO_FOLDER}/static_K.npy (K = 1..14, shape (10, T): left hand "
    "position, quaternion xyzw, right TCP position), as in github.com/Reichenbar/FraMoGen"
)
"""The expected layout of a clone, for error messages."""


class FramogenDemos(NamedTuple):
    """The protocol's demonstrations, each with frames [source vase, target vase]."""

    training: list[Demonstration]
    validation: list[Demonstration]


def source_vase_frame() -> Frame:
    """Frame 1: the fixed source vase in the right base frame."""
    return Frame(np.eye(3), SOURCE_VASE_POSITION)


def vase_in_hand() -> Frame:
    """The target vase's frame in the left hand's frame."""
    A = Rotation.from_euler("xyz", VASE_IN_HAND_EULER_XYZ_DEG, degrees=True).as_matrix()
    return Frame(A, VASE_IN_HAND_POSITION)


def transform_frame(matrix: NDArray[np.float64]) -> Frame:
    """A 4x4 homogeneous rigid transform as a Frame.

    Raises:
        FwmgError: not (4, 4), a last row other than (0, 0, 0, 1), or not a rotation.
    """
    T = np.asarray(matrix, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise FwmgError(f"a homogeneous transform must be a finite (4, 4) array, got {T.shape}.")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise FwmgError(f"a homogeneous transform's last row must be (0, 0, 0, 1), got {T[3]}.")
    return Frame(T[:3, :3], T[:3, 3])


def close_sample_mask(
    positions: NDArray[np.float64], min_step: float = MIN_STEP
) -> NDArray[np.bool_]:
    """Samples the authors keep, (T,) bool: the first, and every one more than ``min_step``
    metres from the previous sample (kept or not)."""
    step = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    return np.concatenate([[True], step > min_step])


def demonstration_from_array(
    data: NDArray[np.float64], left_to_right: Frame, name: str = "demo"
) -> Demonstration:
    """One demonstration from an authors' demo array.

    Args:
        data: (R, T) with R in (10, 14, 16): see the module docstring.
        left_to_right: The left base frame in the right base frame.
        name: Used in error messages and stored as ``metadata["file"]``.

    Returns:
        A Demonstration with the right TCP positions (T', 3) after the 4 mm rule, frames
        [source vase, target vase] in the right base frame, ``metadata`` naming the source.

    Raises:
        DemoFileError: a shape or values that do not follow the layout.
    """
    arr = np.asarray(data)
    if arr.ndim != 2 or arr.shape[0] not in RIGHT_POSITION_ROW or arr.shape[1] < 2:
        raise DemoFileError(
            f"{name}: expected an array of shape (10, T) with T >= 2 (or the authors' (14, T) "
            f"/ (16, T)), got shape {arr.shape}; layout: {LAYOUT}."
        )
    if not np.issubdtype(arr.dtype, np.number) or not np.all(np.isfinite(arr)):
        raise DemoFileError(f"{name}: the array must be finite numbers; layout: {LAYOUT}.")
    arr = arr.astype(np.float64)
    row = RIGHT_POSITION_ROW[arr.shape[0]]
    positions = arr[row : row + 3].T  # (T, 3) right TCP, right base frame
    quat_xyzw = arr[3:7, 0]
    if np.linalg.norm(quat_xyzw) < 1e-9:
        raise DemoFileError(f"{name}: the left hand's quaternion (rows 3-6) is zero.")
    hand_in_left = Frame(Rotation.from_quat(quat_xyzw).as_matrix(), arr[0:3, 0])
    target_vase = left_to_right.compose(hand_in_left).compose(vase_in_hand())
    kept = positions[close_sample_mask(positions)]
    try:
        return Demonstration(
            positions=kept,
            frames=[source_vase_frame(), target_vase],
            metadata={"source": "FraMoGen", "file": name, "n_samples_recorded": arr.shape[1]},
        )
    except FwmgError as exc:
        raise DemoFileError(f"{name}: {exc}") from None


def _load_array(path: Path) -> NDArray[np.float64]:
    if not path.is_file():
        raise DemoFileError(f"missing {path}; expected layout: {LAYOUT}.")
    try:
        return np.asarray(np.load(path, allow_pickle=False))
    except (OSError, ValueError) as exc:
        raise DemoFileError(
            f"cannot read {path} as a .npy array ({exc}); layout: {LAYOUT}."
        ) from None


def load_left_to_right(root: str | os.PathLike[str]) -> Frame:
    """The left base frame in the right base frame, from ``root/3D_flower/left_to_right.npy``.

    Raises:
        DemoFileError: missing, unreadable or not a rigid 4x4 transform.
    """
    path = Path(root) / FLOWER_FOLDER / TRANSFORM_FILE
    try:
        return transform_frame(_load_array(path))
    except DemoFileError:
        raise
    except FwmgError as exc:
        raise DemoFileError(f"{path}: {exc}") from None


def load_framogen_demo(root: str | os.PathLike[str], k: int) -> Demonstration:
    """Demo ``static_k`` of a FraMoGen clone ``root`` (see the module docstring).

    Raises:
        DemoFileError: a missing or malformed file; the message names it and the layout.
    """
    path = Path(root) / FLOWER_FOLDER / DEMO_FOLDER / f"static_{k}.npy"
    left_to_right = load_left_to_right(root)
    return demonstration_from_array(_load_array(path), left_to_right, name=path.name)


def load_framogen_flower(root: str | os.PathLike[str]) -> FramogenDemos:
    """The protocol's training (static_5, static_8) and validation (static_11..14) demos.

    Raises:
        DemoFileError: ``root`` is not a clone in the expected layout; the message names the
            first missing or malformed file.
    """
    if not Path(root).is_dir():
        raise DemoFileError(f"{root} is not a directory; expected a clone with {LAYOUT}.")
    return FramogenDemos(
        training=[load_framogen_demo(root, k) for k in TRAINING_DEMOS],
        validation=[load_framogen_demo(root, k) for k in VALIDATION_DEMOS],
    )
