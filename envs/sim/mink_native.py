"""mink's compiled Lie-group kernels: the one place ``envs`` reaches into mink's internals.

Why: the trial's IK evaluates the frame task's QP objective at every control tick
(``envs.sim.arm_ik.ArmIK._frame_objective``). It does so with the very kernels and operations,
in the same order, that ``mink.FrameTask.compute_qp_objective`` uses, so the answer is mink's
bit for bit, without mink's generic per-call look-ups, which cost more than the maths. Those
kernels (``mink.tasks.frame_task._native``, i.e. ``mink.lie._lie_ops_c``) are not mink's public
API: ``pyproject.toml`` bounds mink's version, and ``tests/test_mink_native.py`` fails with a
clear message if the installed mink lacks them or they no longer agree with the public
``mink.SE3`` / ``mink.SO3``.

``LIE`` is None when mink runs its Python path (no compiled extension, or
``MINK_DISABLE_NATIVE`` set); the IK then calls ``compute_qp_objective`` itself.
"""

from __future__ import annotations

from typing import Any

import mink.tasks.frame_task

LIE: Any = mink.tasks.frame_task._native
"""mink's compiled Lie-group kernels as its ``FrameTask`` uses them (None: mink's Python path)."""

KERNELS = (
    "xmat_xpos_to_wxyz_xyz",
    "se3_rotation_adjoint_from_xmat",
    "se3_rminus",
    "se3_jlog",
    "se3_inverse_multiply",
)
"""The kernels of ``LIE`` that ``envs.sim.arm_ik`` and ``envs.sim.reach`` call."""
