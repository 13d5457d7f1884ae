"""Loading the authors' FraMoGen flower demos: frames and positions recovered exactly from a
synthetic folder in their layout, the 4 mm rule, and malformed folders named in the error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from framogen_folder import N_STANDSTILL, expected_demos, left_to_right, write_folder
from scipy.spatial.transform import Rotation

from fwmg import DemoFileError, Frame, load_framogen_demo, load_framogen_flower
from fwmg.framogen import (
    SOURCE_VASE_POSITION,
    TRAINING_DEMOS,
    VALIDATION_DEMOS,
    close_sample_mask,
    demonstration_from_array,
    load_left_to_right,
    vase_in_hand,
)


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("FraMoGen")
    write_folder(root)
    return root


def test_loader_recovers_frames_and_positions(clone: Path) -> None:
    expected = expected_demos()
    demos = load_framogen_flower(clone)
    pairs = list(zip(TRAINING_DEMOS + VALIDATION_DEMOS, demos.training + demos.validation))
    assert len(pairs) == 6
    for k, demo in pairs:
        truth = expected[k - 1]
        assert demo.metadata["file"] == f"static_{k}.npy"
        np.testing.assert_allclose(demo.positions, truth.positions, rtol=0, atol=1e-12)
        for frame, true_frame in zip(demo.frames, truth.frames):
            np.testing.assert_allclose(frame.A, true_frame.A, rtol=0, atol=1e-12)
            np.testing.assert_allclose(frame.b, true_frame.b, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(demo.frames[0].A, np.eye(3))
        np.testing.assert_array_equal(demo.frames[0].b, SOURCE_VASE_POSITION)
    assert load_left_to_right(clone).allclose(left_to_right(), atol=1e-15)


def test_frame2_is_the_hand_pose_composed_with_the_vase_offset() -> None:
    # Hand at p, turned 90 degrees about z, identity left_to_right: the vase sits 3.25 cm
    # along the hand's -x (world -y), its z along the hand's x (world +y); worked by hand.
    p = np.array([0.3, -0.6, 0.2])
    hand = Rotation.from_euler("z", 90, degrees=True)
    data = np.zeros((10, 3))
    data[0:3] = p[:, None]
    data[3:7] = hand.as_quat()[:, None]
    data[7:10] = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.02, 0.0, 0.0]]).T
    demo = demonstration_from_array(data, Frame.identity())
    np.testing.assert_allclose(demo.frames[1].b, p + np.array([0.0, -0.0325, 0.0]), atol=1e-15)
    # euler xyz (0, 90, 0): the vase's z is the hand's x, which is world +y
    np.testing.assert_allclose(demo.frames[1].A[:, 2], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(vase_in_hand().A @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    # a translation in left_to_right moves frame 2, not frame 1 nor the right TCP
    shifted = demonstration_from_array(data, Frame(np.eye(3), [0.0, 1.0, 0.0]))
    np.testing.assert_allclose(shifted.frames[1].b - demo.frames[1].b, [0, 1, 0], atol=1e-15)
    np.testing.assert_array_equal(shifted.positions, demo.positions)
    assert shifted.frames[0].allclose(demo.frames[0], atol=0)


def test_4mm_rule_measures_from_the_previous_sample() -> None:
    x = np.cumsum([0.0, 0.003, 0.003, 0.004, 0.0041, 0.0, 0.01])
    positions = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    # 3 mm then 3 mm: both dropped (6 mm from the last kept one, but 3 mm from the previous
    # sample); exactly 4 mm dropped; 4.1 mm kept; a repeat dropped; the last step kept.
    np.testing.assert_array_equal(
        close_sample_mask(positions), [True, False, False, False, True, False, True]
    )


def test_standstill_samples_are_dropped(clone: Path) -> None:
    raw = np.load(clone / "3D_flower" / "learning_demos" / "static_5.npy")
    demo = load_framogen_demo(clone, 5)
    assert raw.shape[1] == len(demo.positions) + N_STANDSTILL
    assert demo.metadata["n_samples_recorded"] == raw.shape[1]
    steps = np.linalg.norm(np.diff(demo.positions, axis=0), axis=1)
    assert steps.min() > 0.004


def test_authors_14_row_files_are_read(tmp_path: Path, clone: Path) -> None:
    # The authors' loader also reads (14, T): a right-hand quaternion after the position.
    data = np.load(clone / "3D_flower" / "learning_demos" / "static_8.npy")
    with_quat = np.vstack([data, np.tile([[0.0], [0.0], [0.0], [1.0]], data.shape[1])])
    demo = demonstration_from_array(with_quat, left_to_right())
    np.testing.assert_array_equal(demo.positions, load_framogen_demo(clone, 8).positions)


def _copy(clone: Path, root: Path) -> Path:
    import shutil

    shutil.copytree(clone, root / "clone")
    return root / "clone"


def test_missing_files_are_named_with_the_layout(tmp_path: Path, clone: Path) -> None:
    with pytest.raises(DemoFileError, match=r"is not a directory.*static_K\.npy"):
        load_framogen_flower(tmp_path / "nowhere")
    root = _copy(clone, tmp_path)
    (root / "3D_flower" / "learning_demos" / "static_11.npy").unlink()
    with pytest.raises(DemoFileError, match=r"missing .*static_11\.npy; expected layout"):
        load_framogen_flower(root)
    (root / "3D_flower" / "left_to_right.npy").unlink()
    with pytest.raises(DemoFileError, match=r"missing .*left_to_right\.npy"):
        load_framogen_flower(root)


def test_malformed_files_are_named(tmp_path: Path, clone: Path) -> None:
    root = _copy(clone, tmp_path)
    demo_file = root / "3D_flower" / "learning_demos" / "static_5.npy"
    np.save(demo_file, np.zeros((9, 20)))
    with pytest.raises(DemoFileError, match=r"static_5\.npy: expected an array of shape \(10, T\)"):
        load_framogen_flower(root)
    demo_file.write_bytes(b"not a npy file")
    with pytest.raises(DemoFileError, match=r"cannot read .*static_5\.npy"):
        load_framogen_flower(root)
    data = np.load(clone / "3D_flower" / "learning_demos" / "static_8.npy")
    data[3:7] = 0.0
    np.save(demo_file, data)
    with pytest.raises(DemoFileError, match="quaternion"):
        load_framogen_flower(root)
    transform = root / "3D_flower" / "left_to_right.npy"
    np.save(transform, np.eye(3))
    with pytest.raises(DemoFileError, match=r"left_to_right\.npy: .*\(4, 4\)"):
        load_framogen_flower(root)
    bad = np.eye(4)
    bad[3, 0] = 1.0
    np.save(transform, bad)
    with pytest.raises(DemoFileError, match="last row"):
        load_framogen_flower(root)
