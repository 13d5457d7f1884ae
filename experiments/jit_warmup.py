"""Compile every numba kernel once, at install: ``python -m experiments.jit_warmup``.

fwmg's and envs' kernels are compiled on first use and cached next to their modules
(``cache=True``), so a fresh checkout pays the compilation (about 30 s) in its first command,
and in every process that starts before the cache is written (each test worker, each pool
worker). ``make install`` runs this module after installing, so that the first command and
``make test`` / ``make run`` start from a written cache; a changed kernel is recompiled on its
next use, as numba checks each cached kernel against its source file (and
``envs.sim.kernel_cache`` the modules a kernel calls into).

Each kernel is compiled by the code path that calls it, on small inputs of the types a trial,
a fit and the J_DTW studies pass (``tests/test_jit_warmup.py`` checks that a real trial and
fits compile nothing more).
"""

from __future__ import annotations

import time
from types import ModuleType

import numpy as np

KERNEL_MODULES = (
    "fwmg.dtw",
    "fwmg.baselines.tpgmm_em",
    "envs.sim.se3_kernels",
    "envs.sim.ik_qp",
    "envs.sim.impedance",
)
"""The modules holding numba kernels."""


def kernel_modules() -> list[ModuleType]:
    """The imported :data:`KERNEL_MODULES`."""
    import importlib

    return [importlib.import_module(name) for name in KERNEL_MODULES]


def compiled_signatures() -> dict[str, int]:
    """``{module.kernel: number of compiled specialisations}`` of every numba kernel."""
    from envs.sim.kernel_cache import kernels_of

    return {
        f"{module.__name__}.{kernel.__name__}": len(kernel.signatures)
        for module in kernel_modules()
        for kernel in kernels_of(module)
    }


def _fwmg_kernels() -> None:
    import fwmg

    rng = np.random.default_rng(0)
    writable = rng.normal(size=(5, 3))
    readonly = writable.copy()
    readonly.flags.writeable = False  # as a Demonstration's arrays are
    for X in (writable, readonly):
        for Y in (writable, readonly):
            fwmg.dtw_distance(X, Y)
            fwmg.dtw_distance(X, Y, band=2)
            fwmg.dtw_distance_and_gradient(X, Y)
            fwmg.dtw_path(X, Y)
    demos = fwmg.make_synthetic_demos(3, rng, n_points=30)
    fwmg.FrameWeightedGenerator(max_iter=2).fit(demos).generate(demos[0].frames)
    fwmg.TPGMM(n_components=2, reg=1e-4).fit(demos).generate(demos[0].frames)


def _envs_kernels() -> None:
    import mujoco

    from envs.package_data import PANDA_SCENE_XML
    from envs.sim.arm_ik import ArmIK
    from envs.sim.control_config import ControlConfig
    from envs.sim.impedance import JointImpedance
    from envs.sim.reach import ReachIK
    from envs.sim.scene import HOME_Q
    from fwmg.frames import Frame

    config = ControlConfig()
    ik = ArmIK(HOME_Q, config)
    position, xmat = ik.tcp_pose()
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, xmat)
    ik.step(position + 0.01, quat, 0.01)
    ik.step(position + 0.01, quat, 0.01)  # an unchanged target
    ReachIK(max_iterations=5).solve(Frame(xmat.reshape(3, 3), position + 0.05), HOME_Q)
    model = mujoco.MjModel.from_xml_path(str(PANDA_SCENE_XML))
    data = mujoco.MjData(model)
    arm = range(7)
    JointImpedance(
        model, arm, arm, arm, config.stiffness, config.damping, config.torque_limits
    ).apply(data)


def warm_up() -> tuple[int, float]:
    """Compile the kernels; returns (number of specialisations compiled now, seconds)."""
    start = time.perf_counter()
    before = sum(compiled_signatures().values())
    _fwmg_kernels()
    _envs_kernels()
    return sum(compiled_signatures().values()) - before, time.perf_counter() - start


def main() -> None:
    compiled, seconds = warm_up()
    print(
        f"numba kernels ready ({compiled} specialisations compiled or read from the cache) in {seconds:.1f} s"
    )


if __name__ == "__main__":
    main()
