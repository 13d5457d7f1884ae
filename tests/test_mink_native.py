"""mink's private Lie-group kernels (``envs.sim.mink_native``) exist and agree with mink's public API.

The IKs depend on them (``envs.sim.se3_kernels`` is their port, tested against them); if a mink release
drops or changes them, these tests say so before any trial number moves.
"""

from __future__ import annotations

from importlib.metadata import version

import mink
import numpy as np
import pytest

from envs.sim.mink_native import KERNELS, LIE

MINK = version("mink")


def _lie() -> object:
    if LIE is None:
        pytest.fail(
            f"mink {MINK} has no compiled Lie-group kernels (mink.tasks.frame_task._native is "
            "None, or MINK_DISABLE_NATIVE is set): the trial's IK needs them (envs.sim.mink_native); "
            "install the mink version pinned in pyproject.toml."
        )
    return LIE


def _random_se3(rng: np.random.Generator) -> mink.SE3:
    quat = rng.normal(size=4)
    return mink.SE3.from_rotation_and_translation(
        mink.SO3(quat / np.linalg.norm(quat)), rng.normal(size=3)
    )


@pytest.mark.parametrize("name", KERNELS)
def test_kernel_exists(name: str) -> None:
    assert callable(getattr(_lie(), name, None)), (
        f"mink {MINK}'s compiled kernels lack {name!r}, which envs.sim.arm_ik uses "
        "(envs.sim.mink_native); install the mink version pinned in pyproject.toml."
    )


def test_kernels_agree_with_the_public_api() -> None:
    lie = _lie()
    rng = np.random.default_rng(0)
    for _ in range(10):
        a, b = _random_se3(rng), _random_se3(rng)
        xmat = b.rotation().as_matrix().ravel()
        pose = lie.xmat_xpos_to_wxyz_xyz(xmat, b.translation())  # type: ignore[attr-defined]
        np.testing.assert_allclose(
            mink.SE3(wxyz_xyz=pose).as_matrix(), b.as_matrix(), atol=1e-12, err_msg="xmat_xpos"
        )
        adjoint = mink.SE3.from_rotation(b.rotation().inverse()).adjoint()
        np.testing.assert_allclose(
            lie.se3_rotation_adjoint_from_xmat(xmat),  # type: ignore[attr-defined]
            adjoint,
            atol=1e-12,
            err_msg="se3_rotation_adjoint_from_xmat",
        )
        np.testing.assert_allclose(
            lie.se3_rminus(a.wxyz_xyz, b.wxyz_xyz),  # type: ignore[attr-defined]
            a.minus(b),
            atol=1e-10,
            err_msg="se3_rminus",
        )
        product = lie.se3_inverse_multiply(a.wxyz_xyz, b.wxyz_xyz)  # type: ignore[attr-defined]
        np.testing.assert_allclose(
            mink.SE3(wxyz_xyz=product).as_matrix(),
            (a.inverse() @ b).as_matrix(),
            atol=1e-12,
            err_msg="se3_inverse_multiply",
        )
        np.testing.assert_allclose(
            lie.se3_jlog(product),  # type: ignore[attr-defined]
            mink.SE3(wxyz_xyz=product).jlog(),
            atol=1e-10,
            err_msg="se3_jlog",
        )
