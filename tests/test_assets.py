"""Layout of assets/ (package data) and the published numbers of our Panda model."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from envs import package_data
from envs.errors import EnvsError
from envs.sim import scene

ASSETS = package_data.ASSETS_DIR
MODEL_DIRS = sorted(p for p in ASSETS.iterdir() if p.is_dir())
XML_FILES = sorted(ASSETS.rglob("*.xml"))

# Gaz et al. (RA-L 2019) link masses, kg.
GAZ_MASSES = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]


def test_there_is_a_model_folder():
    assert MODEL_DIRS, f"no model folder under {ASSETS}"


def test_models_lie_beside_envs_and_situation_sets_inside_it():
    envs_dir = Path(package_data.__file__).resolve().parent
    assert ASSETS.resolve() in (envs_dir / "assets", envs_dir.parent / "assets")
    assert package_data.SITUATIONS_DIR.resolve() == envs_dir / "situations"
    assert package_data.PANDA_XML.is_file() and package_data.PANDA_SCENE_XML.is_file()


def test_missing_package_folder_is_a_clear_error():
    with pytest.raises(EnvsError, match="not found as a folder"):
        package_data.package_dir("no_such_folder")


@pytest.mark.parametrize("folder", MODEL_DIRS, ids=lambda p: p.name)
def test_every_model_folder_has_readme_licence_and_scene(folder: Path):
    assert (folder / "README.md").is_file(), f"{folder} has no README.md"
    assert (folder / "LICENSE").is_file(), f"{folder} has no LICENSE"
    assert list(folder.glob("scene*.xml")), f"{folder} has no scene*.xml"


@pytest.mark.parametrize("path", XML_FILES, ids=lambda p: str(p.relative_to(ASSETS)))
def test_every_xml_compiles_and_steps_without_warnings(path: Path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    for _ in range(50):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    assert all(w.number == 0 for w in data.warning)


@pytest.fixture(scope="module")
def panda() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(package_data.PANDA_XML))


def test_solver_options(panda):
    assert panda.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert panda.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert panda.opt.timestep in (0.001, 0.002)
    assert panda.opt.impratio >= 5


def test_torque_motors_with_published_limits(panda):
    limits = np.array([87, 87, 87, 87, 12, 12, 12], dtype=float)
    for i in range(7):
        act = panda.actuator(f"actuator{i + 1}")
        assert panda.actuator_gaintype[act.id] == mujoco.mjtGain.mjGAIN_FIXED
        assert panda.actuator_biastype[act.id] == mujoco.mjtBias.mjBIAS_NONE
        np.testing.assert_allclose(act.ctrlrange, [-limits[i], limits[i]])
        np.testing.assert_allclose(act.forcerange, [-limits[i], limits[i]])
        assert panda.joint(int(panda.actuator_trnid[act.id, 0])).name == f"joint{i + 1}"


def test_no_gravcomp_and_published_inertials(panda):
    assert np.all(panda.body_gravcomp == 0)
    masses = [panda.body(f"link{i}").mass[0] for i in range(1, 8)]
    np.testing.assert_allclose(masses, GAZ_MASSES)
    # Visual and collision geoms add no mass.
    assert np.all(panda.geom_type != mujoco.mjtGeom.mjGEOM_MESH)


def test_gripper_actuator_and_pads(panda):
    grip = panda.actuator("gripper")
    assert 70 <= grip.forcerange[1] <= 140
    np.testing.assert_allclose(grip.ctrlrange, [scene.GRIPPER_CLOSED, scene.GRIPPER_OPEN])
    for finger in ("finger_joint1", "finger_joint2"):
        np.testing.assert_allclose(panda.joint(finger).range, [0.0, 0.04])
    for pad in ("left_pad", "right_pad"):
        g = panda.geom(pad)
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_BOX
        assert g.condim[0] in (4, 6)
        assert g.friction[0] >= 1.0


def test_home_keyframe(panda):
    key = panda.key("home")
    np.testing.assert_allclose(key.qpos[:7], scene.HOME_Q)


def test_gripper_closes_and_opens_in_free_space():
    model = mujoco.MjModel.from_xml_path(str(package_data.PANDA_SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    fingers = [model.joint(j).qposadr[0] for j in ("finger_joint1", "finger_joint2")]
    grip = model.actuator("gripper").id
    data.ctrl[grip] = scene.GRIPPER_CLOSED
    for _ in range(500):
        data.ctrl[:7] = data.qfrc_bias[:7]
        mujoco.mj_step(model, data)
    assert data.qpos[fingers].sum() < 1e-3
    assert abs(data.qpos[fingers[0]] - data.qpos[fingers[1]]) < 1e-4
    data.ctrl[grip] = scene.GRIPPER_OPEN
    for _ in range(500):
        data.ctrl[:7] = data.qfrc_bias[:7]
        mujoco.mj_step(model, data)
    assert data.qpos[fingers].sum() > 0.075
