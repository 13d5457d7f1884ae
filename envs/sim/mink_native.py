"""mink's compiled Lie-group kernels: the one place ``envs`` reaches into mink's internals.

Why: the IKs' QPs are mink's bit for bit. Their compiled path (``envs.sim.ik_qp``) runs a
numba port of these kernels (``envs.sim.se3_kernels``), tested against them; the reachability
IK's convergence test calls them directly (``envs.sim.reach.ReachIK._frame_error``). They
(``mink.tasks.frame_task._native``, i.e. ``mink.lie._lie_ops_c``) are not mink's public API:
``pyproject.toml`` bounds mink's version, and ``tests/test_mink_native.py`` fails with a clear
message if the installed mink lacks them or they no longer agree with the public ``mink.SE3``
/ ``mink.SO3``.

``LIE`` is None when mink runs its Python path (no compiled extension, or
``MINK_DISABLE_NATIVE`` set); the IKs then take mink's own path (``compute_qp_objective``,
``mink.solve_ik``), whose numbers the port would not match.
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
"""The kernels of ``LIE`` that ``envs.sim.se3_kernels`` ports and ``envs.sim.reach`` calls."""
