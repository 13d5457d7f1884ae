"""Controller: impedance hold, Cartesian tracking, IK failure and limits (MuJoCo, mink)."""

from __future__ import annotations

import json

import mink
import mujoco
import numpy as np
import pytest

import envs
from envs.package_data import PANDA_SCENE_XML
from envs.sampling import SHOULDER
from envs.sim.control import PANDA_VELOCITY_LIMITS, ArmIK, ControlConfig, JointImpedance
from envs.sim.scene import HOME_Q
from envs.sim.trial import TrialConfig


@pytest.fixture(scope="module")
def flower() -> tuple[str, envs.Situation]:
    return "flower_in_vase", envs.situation_set("flower_in_vase", "train")[0]


def _timed_plan(t: np.ndarray, positions: np.ndarray, quat: np.ndarray) -> envs.Plan:
    Q = np.tile(quat, (len(t), 1))
    return envs.Plan(positions, Q, np.zeros(len(t)), time=t)


def test_impedance_holds_home_within_1mm() -> None:
    model = mujoco.MjModel.from_xml_path(str(PANDA_SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    cfg = ControlConfig()
    law = JointImpedance(
        model, range(7), range(7), range(7), cfg.stiffness, cfg.damping, cfg.torque_limits
    )
    law.set_target(HOME_Q, np.zeros(7))
    tcp = model.site("tcp").id
    start = data.site_xpos[tcp].copy()
    drift = 0.0
    for _ in range(round(2.0 / model.opt.timestep)):
        mujoco.mj_step1(model, data)
        law.apply(data)
        mujoco.mj_step2(model, data)
        drift = max(drift, float(np.linalg.norm(data.site_xpos[tcp] - start)))
    assert data.time == pytest.approx(2.0)
    assert drift < 1e-3


def test_torques_are_clipped_to_the_limits() -> None:
    model = mujoco.MjModel.from_xml_path(str(PANDA_SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cfg = ControlConfig()
    law = JointImpedance(
        model, range(7), range(7), range(7), cfg.stiffness, cfg.damping, cfg.torque_limits
    )
    law.set_target(np.full(7, 3.0), np.full(7, -50.0))
    mujoco.mj_step1(model, data)
    law.apply(data)
    assert np.allclose(np.abs(data.ctrl[:7]), cfg.torque_limits)


def test_impedance_follows_the_data_it_is_applied_to() -> None:
    """The law keeps views of the last data's arrays: alternating two datas (and a reset one)
    gives each the torques of a law that never saw the other."""
    model = mujoco.MjModel.from_xml_path(str(PANDA_SCENE_XML))
    cfg = ControlConfig()

    def law() -> JointImpedance:
        out = JointImpedance(
            model, range(7), range(7), range(7), cfg.stiffness, cfg.damping, cfg.torque_limits
        )
        out.set_target(HOME_Q, np.zeros(7))
        return out

    shared = law()
    rng = np.random.default_rng(0)
    datas = [mujoco.MjData(model) for _ in range(2)]
    for data in datas:
        data.qpos[:7] = HOME_Q + rng.normal(scale=0.05, size=7)
    for step in range(6):
        data = datas[step % 2]
        if step == 4:
            mujoco.mj_resetData(model, data)
        mujoco.mj_step1(model, data)
        shared.apply(data)
        got = data.ctrl[:7].copy()
        law().apply(data)
        assert np.array_equal(got, data.ctrl[:7])
        mujoco.mj_step2(model, data)


def test_impedance_torques_are_numpys_formula_bit_for_bit() -> None:
    """The compiled law gives ``clip(K (q_d - q) + D (qd_d - qd) + bias, -L, L) / gear`` as
    numpy evaluates it, to the last bit: inside the clip, on both sides of it, with a geared
    actuator and with a NaN velocity (it propagates, as ``np.minimum`` does)."""
    model = mujoco.MjModel.from_xml_path(str(PANDA_SCENE_XML))
    model.actuator_gear[3, 0] = 2.5
    data = mujoco.MjData(model)
    cfg = ControlConfig()
    law = JointImpedance(
        model, range(7), range(7), range(7), cfg.stiffness, cfg.damping, cfg.torque_limits
    )
    rng = np.random.default_rng(4)
    K, D, L = (np.asarray(x, dtype=float) for x in (cfg.stiffness, cfg.damping, cfg.torque_limits))
    clipped = inside = 0
    for trial in range(200):
        data.qpos[:7] = HOME_Q + rng.normal(scale=0.3, size=7)
        data.qvel[:7] = rng.normal(scale=2.0, size=7)
        if trial == 7:
            data.qvel[2] = np.nan
        q_d, qd_d = HOME_Q + rng.normal(scale=0.3, size=7), rng.normal(size=7)
        law.set_target(q_d, qd_d)
        mujoco.mj_step1(model, data)
        law.apply(data)
        tau = (q_d - data.qpos[:7]) * K
        tau += (qd_d - data.qvel[:7]) * D
        tau += data.qfrc_bias[:7]
        tau = np.maximum(np.minimum(tau, L), -L)
        tau[3] *= 1.0 / 2.5
        assert data.ctrl[:7].tobytes() == tau.tobytes(), trial
        clipped += int(np.count_nonzero(np.abs(tau) == L))
        inside += int(np.count_nonzero(np.abs(tau) < L))
    assert clipped > 100 and inside > 100


@pytest.mark.slow
@pytest.mark.parametrize("radius", [0.05, 0.1])
def test_circle_at_0_2_m_per_s_is_tracked_within_5mm(flower, radius: float) -> None:
    """A circle of 10 cm (and 20 cm) diameter in the y-z plane at the home TCP, 0.2 m/s after a
    0.5 s minimum-jerk ramp of the speed, one lap."""
    task, situation = flower
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    dt, v, ramp = 0.01, 0.2, 0.5
    t = np.arange(0.0, ramp + 2 * np.pi * radius / v + 0.3, dt)
    speed = (
        v
        * np.clip(t / ramp, 0, 1) ** 3
        * (10 - 15 * np.clip(t / ramp, 0, 1) + 6 * np.clip(t / ramp, 0, 1) ** 2)
    )
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * dt)])
    arc = np.minimum(arc, 2 * np.pi * radius)
    phi = arc / radius
    circle = p0 + radius * np.stack([np.zeros_like(phi), np.sin(phi), 1.0 - np.cos(phi)], axis=1)
    outcome = envs.run_trial(task, situation, _timed_plan(t, circle, q0), env=env)
    assert outcome.reason == "grasp_failed"  # the plan never grasps; tracking is what counts
    assert outcome.tracking_error["rms_m"] <= 5e-3
    assert outcome.tracking_error["max_m"] <= 1e-2


def test_unreachable_target_is_ik_failed_without_raising(flower) -> None:
    task, situation = flower
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    t = np.array([0.0, 2.0, 4.0])
    far = np.array([p0, [1.6, 0.0, 0.5], [1.6, 0.0, 0.5]])
    outcome = envs.run_trial(task, situation, _timed_plan(t, far, q0), env=env)
    assert outcome.reason == "ik_failed"
    assert not outcome.success
    assert "could not reach" in (outcome.detail or "")
    json.dumps(outcome.to_dict(), allow_nan=False)


def test_reach_monitor_fails_only_a_plan_the_arm_cannot_follow() -> None:
    """Errors under 5 cm / 0.5 rad are tracking errors; above them for over 0.5 s, ``ik_failed``."""
    from envs.sim.control import ReachMonitor

    config = ControlConfig()
    assert (config.ik_position_tolerance, config.ik_orientation_tolerance) == (0.05, 0.5)
    small = ReachMonitor(config)
    assert all(small.update(0.01 * k, 0.045, 0.45) is None for k in range(500))
    large = ReachMonitor(config)
    details = [large.update(0.01 * k, 0.06, 0.0) for k in range(60)]
    assert details[50] is None and details[-1] is not None
    assert "from t = 0.000 s" in details[-1]
    turned = ReachMonitor(config)
    assert [turned.update(0.01 * k, 0.0, 0.6) for k in range(60)][-1] is not None
    recovered = ReachMonitor(config)
    for k in range(100):  # 0.4 s off, 0.1 s on, repeatedly: never 0.5 s off in a row
        assert recovered.update(0.01 * k, 0.08 if k % 50 < 40 else 0.0, 0.0) is None


def test_target_just_out_of_reach_is_tracked_not_failed(flower) -> None:
    """A plan point a few centimetres beyond the arm's reach (with the hand pointing down) for
    1.5 s: the arm stretches out as far as it can, the IK error (over 1 cm) is reported, and the
    trial is judged on its outcome."""
    task, situation = flower
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    # 0.85 m out from the shoulder, hand down, on the side away from the vases and the left arm.
    edge = SHOULDER + np.array([0.85 * np.cos(0.44), 0.85 * np.sin(0.44), -0.15])
    t = np.array([0.0, 3.0, 4.5, 7.5])
    path = np.array([p0, edge, edge, p0])
    outcome = envs.run_trial(task, situation, _timed_plan(t, path, q0), env=env)
    assert outcome.reason == "grasp_failed"  # the plan never grasps: not ik_failed
    assert 0.01 < outcome.tracking_error["ik_max_m"] < 0.05


def test_qp_failure_is_ik_failed(flower, monkeypatch) -> None:
    task, situation = flower

    def no_solution(self, dt, target=None):
        raise mink.NoSolutionFound("daqp")

    monkeypatch.setattr(ArmIK, "_solve", no_solution)
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    plan = _timed_plan(np.array([0.0, 1.0]), np.array([p0, p0 + np.array([0.0, 0.0, 0.05])]), q0)
    outcome = envs.run_trial(task, situation, plan, env=env)
    assert outcome.reason == "ik_failed"
    assert "no solution" in (outcome.detail or "")


def test_huge_jump_is_clipped_never_nan(flower) -> None:
    task, situation = flower
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    t = np.array([0.0, 0.3, 0.31, 2.0])
    jump = np.array([p0, p0, p0 + np.array([0.0, 0.5, -0.15]), p0 + np.array([0.0, 0.5, -0.15])])
    config = TrialConfig(settle_s=0.2)
    outcome = envs.run_trial(task, situation, _timed_plan(t, jump, q0), config=config, env=env)
    assert outcome.reason in ("ik_failed", "unstable_sim", "grasp_failed")
    log = outcome.log
    for name in log.FIELDS:
        assert np.all(np.isfinite(getattr(log, name))), name
    json.dumps(outcome.to_dict(), allow_nan=False)
    # The IK velocity limit clips the step: q_d moves at most at the joint speed limits; the
    # measured joints overshoot that by the impedance transient only.
    qdot = np.abs(np.diff(log.q, axis=0)) / np.diff(log.time)[:, None]
    assert np.all(qdot.max(axis=0) <= 1.6 * PANDA_VELOCITY_LIMITS)


@pytest.mark.parametrize("kick", [1e5, np.nan])
def test_diverging_simulation_is_unstable_sim_and_stops_cleanly(flower, kick: float) -> None:
    task, situation = flower
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    plan = _timed_plan(np.array([0.0, 1.0]), np.array([p0, p0 + np.array([0.0, 0.1, 0.0])]), q0)

    def blow_up(model, data, t):  # an exploding (or NaN) joint velocity half-way
        if 0.5 <= t < 0.51:
            data.qvel[env.ids.right.dof[1]] = kick

    outcome = envs.run_trial(task, situation, plan, observer=blow_up, env=env)
    assert outcome.reason == "unstable_sim"
    assert 0.5 <= outcome.sim_time_s < 0.6
    for name in outcome.log.FIELDS:
        assert np.all(np.isfinite(getattr(outcome.log, name))), name
    json.dumps(outcome.to_dict(), allow_nan=False)


def test_ik_qp_equals_minks_task_and_limit_terms_bit_for_bit() -> None:
    from arm_ik_reference import reference_qp

    """``ArmIK._qp`` evaluates the posture task and both limits from their own data: the very
    numbers of mink's ``compute_qp_objective`` / ``compute_qp_inequalities``, to the last bit,
    near and beyond the joint limits too."""
    rng = np.random.default_rng(0)
    ik = ArmIK(HOME_Q, ControlConfig())
    conf = ik.configuration
    low, high = ik.model.jnt_range[: ik.model.njnt].T
    for dt in (0.01, 0.002):
        for _ in range(20):
            q = rng.uniform(low - 0.05, high + 0.05)
            conf.update(q)
            pos, xmat = ik.tcp_pose()
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, xmat)
            quat = quat + rng.normal(scale=0.2, size=4)
            quat /= np.linalg.norm(quat)
            target = pos + rng.normal(scale=0.05, size=3)
            ik.frame_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(quat), target))
            H_ref, c_ref, upper_ref, lower_ref = reference_qp(
                conf, ik.tasks, ik.limits, ik.config, dt
            )
            H, c, upper, lower = ik._qp(dt)
            assert H.tobytes() == H_ref.tobytes()  # signs of zero too
            assert c.tobytes() == c_ref.tobytes()
            assert upper.tobytes() == upper_ref.tobytes()
            assert lower.tobytes() == lower_ref.tobytes()


def test_ik_ticks_equal_the_reference_by_minks_public_api(monkeypatch) -> None:
    """Whole IK ticks (QP, daqp, integration, pose error), compiled (``envs.sim.ik_qp``) and
    by mink's own objective (its compiled kernels taken away from ArmIK), equal those of
    ``tests/arm_ik_reference.py`` (mink's public API, numpy), tick for tick and to the last bit:
    along a path that turns, one that dwells (converged ticks) and one that leaves the
    reachable space (the box active)."""
    from arm_ik_reference import ReferenceIK

    from envs.sim import arm_ik

    rng = np.random.default_rng(11)
    start = ArmIK(HOME_Q, ControlConfig())
    p0, xmat = start.tcp_pose()
    q0 = np.empty(4)
    mujoco.mju_mat2Quat(q0, xmat)
    n = 400
    s = np.linspace(0.0, 1.0, n)[:, None]
    positions = p0 + s * np.array([0.15, -0.1, -0.2]) + 0.01 * np.sin(12 * s)
    positions[250:300] = positions[249]  # a dwell, settling
    positions[300:] += s[300:] * np.array([1.5, 0.0, 0.0])  # out of reach
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    quats = [(mink.SO3(q0) @ mink.SO3.exp(0.8 * float(t) * axis)).wxyz for t in s[:, 0]]
    quats[250:300] = [quats[249]] * 50
    positions[:30], quats[:30] = p0, [q0] * 30  # at the start pose: converged ticks

    def ticks(ik) -> tuple[bytes, bytes]:  # type: ignore[no-untyped-def]
        errors, qs = [], []
        for k in range(n):
            errors.append(ik.step(positions[k], np.asarray(quats[k]), 0.01))
            qs.append(ik.q)
        return np.array(errors).tobytes(), np.array(qs).tobytes()

    reference = ticks(ReferenceIK(HOME_Q, ControlConfig()))
    compiled = ArmIK(HOME_Q, ControlConfig())
    assert compiled._compiled  # the machine's BLAS agrees with numpy's (envs.sim.ik_qp)
    assert ticks(compiled) == reference
    monkeypatch.setattr(arm_ik, "LIE", None)
    by_mink = ArmIK(HOME_Q, ControlConfig())
    assert not by_mink._compiled
    assert ticks(by_mink) == reference
    errors = np.frombuffer(reference[0]).reshape(n, 2)
    assert errors[-1, 0] > 0.1  # the end is out of reach: the limits were active
    assert np.count_nonzero(errors[:30, 0] < 1e-6) > 10  # converged ticks at the start


OTHER_BLAS_TICKS = """
import numpy as np, mujoco
from arm_ik_reference import ReferenceIK
from envs.sim.arm_ik import ArmIK
from envs.sim.control_config import ControlConfig
from envs.sim.ik_qp import products_match_numpy
from envs.sim.scene import HOME_Q
ik, ref = ArmIK(HOME_Q, ControlConfig()), ReferenceIK(HOME_Q, ControlConfig())
p0, xmat = ik.tcp_pose()
q0 = np.empty(4)
mujoco.mju_mat2Quat(q0, xmat)
same = True
for k in range(150):
    p = p0 + k / 150 * np.array([0.1, -0.1, -0.15])
    same &= ik.step(p, q0, 0.01) == ref.step(p, q0, 0.01) and ik.q.tobytes() == ref.q.tobytes()
print(products_match_numpy(7), same)
"""


def test_with_blas_kernels_that_round_otherwise_the_ticks_are_still_minks() -> None:
    """OpenBLAS's Nehalem kernels (``OPENBLAS_CORETYPE``) round numba's ``gemm`` and numpy's
    ``syrk`` differently: ArmIK sees it (``products_match_numpy``) and takes mink's path, so
    its ticks still equal the reference's."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    env = {**os.environ, "OPENBLAS_CORETYPE": "Nehalem"}
    env["PYTHONPATH"] = os.pathsep.join([str(here), str(here.parent), env.get("PYTHONPATH", "")])
    run = subprocess.run(
        [sys.executable, "-c", OTHER_BLAS_TICKS], capture_output=True, text=True, env=env
    )
    assert run.returncode == 0, run.stderr
    match, same = run.stdout.split()
    assert (match, same) == ("False", "True")
