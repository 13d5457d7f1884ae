"""cup_pour: the scene and its balls, the pour set in the bowl's frame, the expert's upright
carry, and each way to fail: a spill before the pour, balls poured outside the bowl, a dropped
cup, the cup touching the bowl."""

from __future__ import annotations

import hashlib
import math
from types import SimpleNamespace
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import pytest
from test_scenes import _rollout

import envs
from envs.expert.planner import exit_depth, expert_config
from envs.expert.pour import plan_pour
from envs.sim.contacts import alarm_matrix, geom_categories, pair_table
from envs.sim.geoms import add_geoms
from envs.sim.poses import rot_z
from envs.sim.success import ContactHistory, offending_contact
from envs.tasks import cup_pour as module
from envs.tasks.pouring import balls_in_a_cone, flared_lining
from fwmg import Frame

if TYPE_CHECKING:
    from conftest import ExpertRun

TASK = module.NAME


def _env() -> envs.TaskEnv:
    return envs.make(TASK, envs.situation_set(TASK, "train")[0])


def _ball_qpos(env: envs.TaskEnv, i: int) -> int:
    return int(env.model.joint(f"ball{i}/joint").qposadr[0])


def _put_balls(env: envs.TaskEnv, points: np.ndarray) -> None:
    """Balls 0.. len(points)-1 to the world points (n, 3), at rest; kinematics current."""
    for i, p in enumerate(points):
        a = _ball_qpos(env, i)
        env.data.qpos[a : a + 3] = p
    env.data.qvel[:] = 0.0
    mujoco.mj_forward(env.model, env.data)


def _beside_the_coaster(env: envs.TaskEnv, n: int) -> np.ndarray:
    source = env.frames[0]
    return np.array([source.b + np.array([0.12, 0.03 * k - 0.2, 0.01]) for k in range(n)])


def _in_the_bowl(env: envs.TaskEnv, n: int) -> np.ndarray:
    bowl = env.frames[1]
    r, ring = env.config.ball_radius, 0.02
    local = [
        (ring * math.cos(k), ring * math.sin(k), -env.config.bowl_depth + r + 0.015 * (k // 6))
        for k in range(n)
    ]
    return bowl.to_world(np.array(local))


def test_seed_word_is_a_hash_of_the_name() -> None:
    word = int.from_bytes(hashlib.sha256(TASK.encode()).digest()[:4], "big")
    assert module.SITUATION_SEED == word


def test_balls_rest_in_the_cup_and_the_scene_steps_without_warnings() -> None:
    env = _env()
    m, d, ids, config = env.model, env.data, env.ids, env.config
    balls = module._ball_bodies(m)
    assert len(balls) == module.N_BALLS and 15 <= module.N_BALLS <= 30
    watch = module.spill_monitor(m, d, ids, config)
    qpos = _rollout(env, 0.5)
    assert np.all(np.isfinite(qpos))
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert module.balls_in_cup(config, d, ids, d.xpos[balls]).all()
    assert not module.balls_in_bowl(config, d, ids, d.xpos[balls]).any()
    assert watch(0.5) is None
    # No ball sinks into the inside's floor or its flared wall (no tunnelling at rest).
    local = Frame(d.xmat[ids.object_body].reshape(3, 3), d.xpos[ids.object_body]).to_local(
        d.xpos[balls]
    )
    r, rho, z = config.ball_radius, np.hypot(local[:, 0], local[:, 1]), local[:, 2]
    assert z.min() > config.cup_floor + r - 1e-3
    wall = config.cup_floor_radius + (z - config.cup_floor) * math.tan(config.cup_flare)
    assert ((wall - rho) * math.cos(config.cup_flare)).min() > r - 1e-3
    assert z.max() < config.cup_height  # every centre below the rim: a level, not a heaped cup


def test_a_ball_outside_cup_and_bowl_before_the_pour_is_a_spill() -> None:
    env = _env()
    watch = module.spill_monitor(env.model, env.data, env.ids, env.config)
    assert watch(0.0) is None
    _put_balls(env, _beside_the_coaster(env, 1))
    assert watch(0.01) == "spilled"


def _cup_at_the_pour(env: envs.TaskEnv) -> None:
    source, bowl = env.frames
    cup = source.compose(module.object_in_container(env.config))
    grasp = env.grasp_frame()
    pour = module.pour_cup(bowl, module.upright_cup(bowl, cup, grasp.relative_to(cup)), env.config)
    a = env.ids.object_qpos
    env.data.qpos[a : a + 3] = pour.b
    env.data.qpos[a + 3 : a + 7] = pour.quat_wxyz
    mujoco.mj_forward(env.model, env.data)


def test_once_the_pour_has_started_balls_in_the_air_are_no_spill() -> None:
    env = _env()
    watch = module.spill_monitor(env.model, env.data, env.ids, env.config)
    _cup_at_the_pour(env)
    assert module.pour_started(env.config, env.data, env.ids)
    assert watch(0.0) is None
    _put_balls(env, _beside_the_coaster(env, 3))
    assert watch(0.01) is None


def test_the_final_check_needs_80_percent_in_the_bowl_and_the_cup_held(monkeypatch) -> None:
    env = _env()
    m, d, ids, config = env.model, env.data, env.ids, env.config
    categories = geom_categories(m, ids)
    history = ContactHistory()
    n = module.N_BALLS
    need = math.ceil(module.MIN_POURED * n)
    # Not held (the right hand is open at home): the cup was dropped.
    assert module.final_verdict(m, d, ids, history, config, categories).reason == "dropped"
    monkeypatch.setattr(module, "is_held", lambda *args: True)
    # Poured beside the bowl: all on the table.
    _put_balls(env, _beside_the_coaster(env, n))
    assert module.final_verdict(m, d, ids, history, config, categories).reason == "not_poured"
    # One ball short of 80 % in the bowl, then exactly 80 %.
    _put_balls(
        env, np.concatenate([_in_the_bowl(env, need - 1), _beside_the_coaster(env, n - need + 1)])
    )
    assert module.poured_share(config, m, d, ids) == pytest.approx((need - 1) / n)
    assert module.final_verdict(m, d, ids, history, config, categories).reason == "not_poured"
    _put_balls(env, np.concatenate([_in_the_bowl(env, need), _beside_the_coaster(env, n - need)]))
    verdict = module.final_verdict(m, d, ids, history, config, categories)
    assert verdict.success and verdict.reason is None


def test_the_cup_touching_the_bowl_is_collision_target() -> None:
    env = _env()
    m, d, ids = env.model, env.data, env.ids
    bowl = env.frames[1]
    a = ids.object_qpos
    d.qpos[a : a + 3] = bowl.to_world(np.array([[env.config.bowl_inner_radius, 0.0, -0.04]]))[0]
    d.qpos[a + 3 : a + 7] = bowl.quat_wxyz
    mujoco.mj_forward(m, d)
    alarms = alarm_matrix(geom_categories(m, ids), pair_table(True, False))
    contact = offending_contact(m, d, ids, module.CHECKS, env.config, alarms)
    assert contact is not None and contact.reason == "collision_target"


def test_the_pour_is_set_in_the_bowls_frame() -> None:
    env = _env()
    source, bowl = env.frames
    cup = source.compose(module.object_in_container(env.config))
    tcp_in_cup = env.grasp_frame().relative_to(cup)
    pour = module.pour_cup(bowl, module.upright_cup(bowl, cup, tcp_in_cup), env.config)
    mouth = pour.b + env.config.cup_height * pour.A[:, 2]
    np.testing.assert_allclose(bowl.to_local(mouth[None])[0], module.MOUTH_IN_BOWL, atol=1e-12)
    angle = math.acos(float(np.clip(pour.A[:, 2] @ bowl.A[:, 2], -1.0, 1.0)))
    assert angle == pytest.approx(module.POUR_ANGLE, abs=1e-6)  # the bowl x: IK residual
    assert pour.A[:, 2] @ bowl.A[:, 1] < 0  # mouth towards the bowl's -y
    # Turn the bowl and the cup's start about a vertical axis: the pour turns with them.
    turn = Frame(rot_z(0.4), np.array([0.3, -0.2, 0.0]))
    bowl2, cup2 = turn.compose(bowl), turn.compose(cup)
    pour2 = module.pour_cup(bowl2, module.upright_cup(bowl2, cup2, tcp_in_cup), env.config)
    assert pour2.relative_to(bowl2).allclose(pour.relative_to(bowl), atol=1e-9)


def test_the_expert_carries_the_cup_upright_until_over_the_bowl() -> None:
    env = _env()
    source, bowl = env.frames
    rng = np.random.default_rng(1)
    plan = plan_pour(
        env.tcp_pose(),
        env.grasp_pose(),
        source,
        bowl,
        exit_depth(env),
        expert_config(TASK),
        rng,
        geometry=module.pour_poses,
    )
    p = plan.plan
    assert p.gripper is not None and p.time is not None and math.isinf(plan.events[1])
    assert p.gripper[-1] == 1.0  # nothing released
    cup = source.compose(module.object_in_container(env.config))
    tcp_in_cup = Frame.from_pose(plan.via_points["grasp"], plan.grasp_quat).relative_to(cup)
    pre = plan.via_points["prepour"]
    k_pre = int(np.argmin(np.linalg.norm(p.positions - pre, axis=1)))
    k_grasp = int(np.searchsorted(p.time, plan.events[0]))
    assert k_pre > k_grasp + 100
    tilts = []
    for q in p.orientations[k_grasp : k_pre + 1]:  # held from the grasp on
        axis = Frame.from_pose(np.zeros(3), q).compose(tcp_in_cup.inverse()).A[:, 2]
        tilts.append(math.degrees(math.acos(float(np.clip(axis[2], -1.0, 1.0)))))
    assert max(tilts) < 1.0
    # The pour's via-point is the task's pose in the bowl frame (up to the expert's jitter).
    offset = bowl.to_local(plan.via_points["pour"][None])[0]
    nominal = bowl.to_local(env.place_frame().b[None])[0]
    assert np.linalg.norm(offset - nominal) < 0.05


@pytest.mark.slow
def test_the_expert_pours(expert_run: ExpertRun) -> None:
    run = expert_run(TASK, "train", 0, 0)
    assert run.outcome.success, run.outcome.detail


def test_the_flipped_pour_turns_the_wrist_the_other_way() -> None:
    """``flip``: the tool's approach axis along the bowl's x the other way (the farther turn
    about the vertical), so the same pour of the cup turns the wrist's last joint (about the
    tool's z) the other way."""
    env = _env()
    source, bowl = env.frames
    cup = source.compose(module.object_in_container(env.config))
    grasp = env.grasp_frame()
    tcp_in_cup = grasp.relative_to(cup)
    poses = [
        module.pour_poses(source, bowl, grasp, np.random.default_rng(0), f) for f in (False, True)
    ]
    z_tool = [p.carry[:, 2] for p in poses]
    for z in z_tool:
        assert abs(z @ bowl.A[:, 0]) == pytest.approx(1.0, abs=1e-6)  # along the bowl's x
    assert z_tool[0] @ z_tool[1] == pytest.approx(-1.0, abs=1e-6)
    # The nearer turn first.
    turns = [math.acos(float(np.clip(z @ grasp.A[:, 2], -1.0, 1.0))) for z in z_tool]
    assert turns[0] <= turns[1]
    for p in poses:  # the cup, upright while carried, and at the same tilt at the pour
        cup_carry = p.carry @ tcp_in_cup.A.T
        assert cup_carry[2, 2] == pytest.approx(1.0, abs=1e-6)
        cup_pour = p.pour.A @ tcp_in_cup.A.T
        angle = math.acos(float(np.clip(cup_pour[:, 2] @ bowl.A[:, 2], -1.0, 1.0)))
        assert angle == pytest.approx(module.POUR_ANGLE, abs=module.POUR_ANGLE_NOISE + 1e-9)
    # The tilt from the carry to the pour, about the tool's z: opposite signs.
    signs = []
    for p in poses:
        rel = p.carry.T @ p.pour.A  # the pour in the carried tool frame
        signs.append(np.sign(rel[1, 0] - rel[0, 1]))
    assert signs[0] == -signs[1] != 0


@pytest.mark.slow
def test_a_pour_against_the_wrist_limit_fails_and_the_flipped_one_is_chosen() -> None:
    """A situation whose nearer turn pours against joint 7's limit: the IK cannot follow that
    pour (``ik_failed``, caught by the plan check); the expert takes the flipped pour, and its
    arm follows it. Whether 80 % of the balls then land is not asked here: the same plan pours
    47 % of them under OpenBLAS's Haswell kernel and 100 % under its Sandybridge kernel (the
    IK's last bits move the cup's lip, the balls amplify it); the expert's 95 % test asks it
    over 20 situations."""
    from envs.expert.check import check_plan
    from envs.expert.run import run_expert

    situation = envs.situation_set(TASK, "random20")[2]
    env = envs.make(TASK, situation)
    source, bowl = env.frames
    config = expert_config(TASK)
    results, plans = [], []
    for flip in (False, True):
        env.reset()
        plan = plan_pour(
            env.tcp_pose(), env.grasp_pose(), source, bowl, exit_depth(env), config,
            np.random.default_rng(1), geometry=module.pour_poses, flip=flip,
        )  # fmt: skip
        plans.append(plan)
        results.append(check_plan(env, plan, None))
    assert not results[0].ok and results[0].collision is None  # the IK, not a collision
    run = run_expert(TASK, situation, np.random.default_rng(1))
    assert run.feasible
    pour_axis = [Frame.from_pose(np.zeros(3), p.place_quat).A[:, 2] for p in (*plans, run.plan)]
    assert pour_axis[2] @ pour_axis[1] > 0.99  # the flipped pour's tool axis
    assert pour_axis[2] @ pour_axis[0] < -0.99  # not the nearer turn's
    assert run.outcome.reason not in ("ik_failed", "self_collision"), run.outcome.detail


def test_pour_turns_are_the_bowls_symmetries() -> None:
    from envs.expert.pour import POUR_TURNS, pour_turns
    from envs.tasks.symmetry import AxialSymmetry

    assert pour_turns(module.SYMMETRY.container) == POUR_TURNS  # 16 wall boxes: every quarter
    assert pour_turns(AxialSymmetry(None)) == POUR_TURNS
    assert pour_turns(AxialSymmetry(2)) == (0.0, np.pi)
    assert pour_turns(AxialSymmetry(1)) == (0.0,)


@pytest.mark.slow
def test_where_no_side_pours_the_first_way_the_expert_pours_in_the_turned_bowl_frame(
    monkeypatch: pytest.MonkeyPatch, expert_run: ExpertRun
) -> None:
    """In random20 situation 8 no grasp side, pour side or speed pours towards the bowl's -y
    (the IK cannot follow any: ``ik_failed`` at the tilt); the bowl looks the same turned by
    90 degrees, and there the expert pours."""
    import envs.expert.pour as pour
    from envs.expert.run import run_expert

    situation = envs.situation_set(TASK, "random20")[8]
    with monkeypatch.context() as patch:
        patch.setattr(pour, "POUR_TURNS", (0.0,))
        first_way = run_expert(TASK, situation, np.random.default_rng([0, 8]))
    assert not first_way.feasible and first_way.outcome.reason == "ik_failed"
    assert first_way.checked == 64
    run = expert_run(TASK, "random20", 8, [0, 8])
    assert run.feasible and run.outcome.success, run.outcome.detail
    assert run.checked > 64  # after every candidate of the first way


def _tilted_cup_loses_a_ball(tilt_deg: float) -> bool:
    """The task's cup and balls alone, the cup moved kinematically (a mocap body): settled for
    0.5 s, turned about a horizontal axis to ``tilt_deg`` at 30 degrees/s, held 1 s there.
    Whether a ball left the cup (``cup_pour.balls_in_cup``)."""
    config = module.default_config()
    task = envs.make(TASK, envs.situation_set(TASK, "train")[0]).model.opt
    spec = mujoco.MjSpec()
    spec.option.timestep, spec.option.integrator = task.timestep, task.integrator
    spec.option.cone, spec.option.impratio = task.cone, task.impratio
    rest = Frame(np.eye(3), np.array([0.0, 0.0, 0.3]))
    cup = spec.worldbody.add_body(name="cup", mocap=True, pos=rest.b.tolist())
    add_geoms(cup, "cup/", module.object_geoms(config))
    module.add_loose_bodies(spec.worldbody, config, rest)
    m = spec.compile()
    d = mujoco.MjData(m)
    balls, body = module._ball_bodies(m), m.body("cup").id
    ids = SimpleNamespace(object_body=body)
    rate = math.radians(30.0) * m.opt.timestep
    steps = [0.0] * 250 + [min(k * rate, math.radians(tilt_deg)) for k in range(3000)]
    for angle in steps:
        mujoco.mju_axisAngle2Quat(d.mocap_quat[0], np.array([1.0, 0.0, 0.0]), angle)
        mujoco.mj_step(m, d)
        if not module.balls_in_cup(config, d, ids, d.xpos[balls]).all():
            return True
    return False


def test_the_cup_keeps_its_balls_upright_and_loses_them_tilted_before_the_bowl() -> None:
    """The flared inside: tilted 20 degrees (more than a carry's accelerations tilt the
    balls' gravity) the cup keeps every ball; at 70 degrees, balls roll out, well before the
    cup is tilted as far as it is at the pour; the pour starts at a tilt below both."""
    assert not _tilted_cup_loses_a_ball(20.0)
    assert _tilted_cup_loses_a_ball(70.0)
    assert math.radians(20.0) < module.POUR_START_TILT < math.radians(70.0) < module.POUR_ANGLE


@pytest.mark.parametrize("n", [1, 6, 15, 30])
def test_the_starting_balls_are_apart_and_inside_the_flared_walls(n: int) -> None:
    config = module.default_config()
    r, flare = config.ball_radius, config.cup_flare
    floor, floor_radius = config.cup_floor, config.cup_floor_radius
    c = balls_in_a_cone(n, r, floor, floor_radius, flare)
    assert c.shape == (n, 3)
    apart = np.linalg.norm(c[:, None] - c[None], axis=2) + 1.0 * np.eye(n)
    assert apart.min() >= 2 * r
    rho, z = np.hypot(c[:, 0], c[:, 1]), c[:, 2]
    assert z.min() >= floor + r
    wall = floor_radius + (z - floor) * math.tan(flare)
    assert ((wall - rho) * math.cos(flare)).min() >= r


def test_the_flared_linings_inner_faces_run_from_the_floor_to_the_rim() -> None:
    rim, floor_r, z0, z1, t = 0.028, 0.012, 0.077, 0.1, 0.003
    boxes = flared_lining(rim, floor_r, z0, z1, t, 16, (1.0, 1.0, 1.0, 1.0), 0.01)
    assert len(boxes) == 16 and sum(b.mass for b in boxes) == pytest.approx(0.01)
    for k, box in enumerate(boxes):
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.array(box.quat))
        A, centre = R.reshape(3, 3), np.array(box.pos)
        half_length = box.size[2]
        for end, (rho, z) in ((-1, (floor_r, z0)), (1, (rim, z1))):
            inner = centre - A[:, 0] * t / 2 + end * half_length * A[:, 2]
            azimuth = 2 * math.pi * k / 16
            np.testing.assert_allclose(
                inner, [rho * math.cos(azimuth), rho * math.sin(azimuth), z], atol=1e-12
            )


def test_balls_that_cannot_fit_a_straight_narrow_inside_are_refused() -> None:
    with pytest.raises(ValueError, match="no ball of radius"):
        balls_in_a_cone(3, 0.01, 0.0, 0.005, 0.0)
