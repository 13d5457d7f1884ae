"""Success predicates and contact classification on hand-placed object poses."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import envs
from envs.sim import contacts, success
from envs.sim.contacts import alarm_matrix, pair_table
from envs.sim.control import ControlConfig, arms_impedance
from envs.sim.success import ContactHistory, judge, offending_contact
from envs.tasks import flower_in_vase, roller_on_holder
from fwmg.frames import Frame

GRASPED = {"grasp_time": 1.0, "lift_off_time": 2.0}


def _env(task: str) -> envs.TaskEnv:
    return envs.make(task, envs.situation_set(task, "train")[0])


def _place(env: envs.TaskEnv, pose_world: Frame) -> None:
    a = env.ids.object_qpos
    env.data.qpos[a : a + 3] = pose_world.b
    env.data.qpos[a + 3 : a + 7] = pose_world.quat_wxyz
    env.data.qvel[:] = 0.0
    mujoco.mj_forward(env.model, env.data)


def _in_container(env: envs.TaskEnv, which: int, local: Frame) -> Frame:
    return env.current_frames()[which].compose(local)


def _settle(env: envs.TaskEnv, seconds: float) -> None:
    """Physics with both arms held where they are (gripper open)."""
    m, d, ids = env.model, env.data, env.ids
    law = arms_impedance(m, ids, ControlConfig())
    law.set_target(np.concatenate([d.qpos[ids.right.qpos], d.qpos[ids.left.qpos]]), np.zeros(14))
    for _ in range(round(seconds / m.opt.timestep)):
        mujoco.mj_step1(m, d)
        law.apply(d)
        mujoco.mj_step2(m, d)
    mujoco.mj_forward(m, d)


def _alarms(env: envs.TaskEnv, lifted: bool, released: bool) -> np.ndarray:
    cats = contacts.geom_categories(env.model, env.ids)
    return alarm_matrix(cats, pair_table(lifted, released))


def _offending(task: str, env: envs.TaskEnv, lifted: bool, released: bool):
    return offending_contact(
        env.model,
        env.data,
        env.ids,
        envs.get_task(task).checks,
        env.config,
        _alarms(env, lifted, released),
    )


def _verdict_after_release(task: str, env: envs.TaskEnv) -> success.Verdict:
    """The task's verdict on the current state after a grasp, a lift-off and a release at 3 s."""
    return judge(
        envs.get_task(task).checks,
        env.model,
        env.data,
        env.ids,
        ContactHistory(**GRASPED, release_time=3.0),
        env.config,
    )


# Flower in vase -------------------------------------------------------------------------------


def test_flower_cavity_predicate_on_points() -> None:
    cfg = envs.get_task("flower_in_vase").config
    floor = -cfg.vase_height + cfg.vase_bottom
    assert flower_in_vase.flower_in_cavity(cfg, np.array([0.0, 0.0, floor]))
    assert flower_in_vase.flower_in_cavity(cfg, np.array([0.02, 0.0, -0.05]))
    assert not flower_in_vase.flower_in_cavity(cfg, np.array([0.0, 0.0, 0.002]))  # at the rim
    assert not flower_in_vase.flower_in_cavity(cfg, np.array([0.033, 0.0, -0.002]))  # on the rim
    assert not flower_in_vase.flower_in_cavity(
        cfg, np.array([0.05, 0.0, -0.05])
    )  # outside the wall
    assert flower_in_vase.flower_out_of_vase(cfg, np.array([0.0, 0.0, 0.01]))
    assert not flower_in_vase.flower_out_of_vase(cfg, np.array([0.0, 0.0, -0.01]))


def test_flower_placed_in_target_is_success() -> None:
    task = "flower_in_vase"
    env = _env(task)
    rest = envs.get_task(task).object_in_container(env.config)
    _place(env, _in_container(env, 1, rest.compose(Frame(np.eye(3), [0.0, 0.0, 0.003]))))
    _settle(env, 1.0)
    history = ContactHistory(**GRASPED, release_time=3.0)
    assert judge(
        envs.get_task(task).checks, env.model, env.data, env.ids, history, env.config
    ) == success.Verdict(True, None)
    assert flower_in_vase.success(env.model, env.data, env.ids, history, env.config).success
    # The same state with an incomplete history fails for the right reason.
    for kwargs, reason in [
        ({}, "grasp_failed"),
        ({"grasp_time": 1.0}, "grasp_failed"),
        ({**GRASPED}, "not_placed"),
        ({**GRASPED, "lost_time": 2.5, "release_time": 3.0}, "dropped"),
    ]:
        verdict = judge(
            envs.get_task(task).checks,
            env.model,
            env.data,
            env.ids,
            ContactHistory(**kwargs),
            env.config,
        )
        assert verdict == success.Verdict(False, reason), kwargs


@pytest.mark.parametrize(
    "where",
    [
        "rim",  # the stem's foot resting on the rim, flower tilted outward
        "outside",  # standing on the table next to the source vase
    ],
)
def test_flower_not_in_cavity_is_not_placed(where: str) -> None:
    task = "flower_in_vase"
    env = _env(task)
    cfg = env.config
    if where == "rim":
        r_mid = cfg.vase_outer_radius - cfg.vase_wall / 2
        local = Frame(np.eye(3), [r_mid, 0.0, 0.001])
        pose = _in_container(env, 1, local)
    else:
        source = env.current_frames()[0]
        pose = Frame(np.eye(3), source.b + np.array([0.0, 0.15, -cfg.vase_height + 0.001]))
    _place(env, pose)
    assert _verdict_after_release(task, env) == success.Verdict(False, "not_placed")


def test_flower_touching_the_target_wall_on_the_way_is_collision_target() -> None:
    task = "flower_in_vase"
    env = _env(task)
    cfg = env.config
    # Foot pushed into the outer wall from outside, 5 cm below the rim: not inside the cavity.
    local = Frame(np.eye(3), [cfg.vase_outer_radius + 0.006, 0.0, -0.05])
    _place(env, _in_container(env, 1, local))
    contact = _offending(task, env, lifted=True, released=False)
    assert contact is not None and contact.reason == "collision_target"
    assert "target/" in contact.geom1 + contact.geom2 and "object/" in contact.geom1 + contact.geom2
    assert contact.normal_force >= 0.0
    # After release the same contact is resting contact.
    assert _offending(task, env, lifted=True, released=True) is None


def test_flower_on_the_inner_wall_inside_the_cavity_is_allowed() -> None:
    task = "flower_in_vase"
    env = _env(task)
    cfg = env.config
    # Stem weight pressed against the inner wall, foot well inside the cavity.
    x = cfg.vase_inner_radius - cfg.weight_half_size + 0.0008
    local = Frame(np.eye(3), [x, 0.0, -0.08])
    _place(env, _in_container(env, 1, local))
    cats = contacts.geom_categories(env.model, env.ids)
    assert contacts.touching_pairs(env.model, env.data, cats, contacts.OBJECT, contacts.TARGET)
    assert _offending(task, env, lifted=True, released=False) is None


def test_flower_touching_the_source_after_lift_off_is_collision_source() -> None:
    task = "flower_in_vase"
    env = _env(task)
    _settle(env, 0.3)
    # At rest in the source: resting contact before lift-off, collision after it.
    assert _offending(task, env, lifted=False, released=False) is None
    contact = _offending(task, env, lifted=True, released=False)
    assert contact is not None and contact.reason == "collision_source"


# Roller on holder -----------------------------------------------------------------------------


def test_roller_threaded_on_target_is_success() -> None:
    task = "roller_on_holder"
    env = _env(task)
    rest = envs.get_task(task).object_in_container(env.config)
    _place(env, _in_container(env, 1, rest.compose(Frame(np.eye(3), [0.0, 0.0, 0.003]))))
    _settle(env, 1.0)
    history = ContactHistory(**GRASPED, release_time=3.0)
    verdict = roller_on_holder.success(env.model, env.data, env.ids, history, env.config)
    assert verdict == success.Verdict(True, None)


def test_roller_on_the_rod_tip_is_collision_target_then_not_placed() -> None:
    task = "roller_on_holder"
    env = _env(task)
    cfg = env.config
    # Roller axis 2 cm off the rod axis, lower end 2 mm into the rod tip: not threaded.
    local = Frame(np.eye(3), [0.02, 0.0, cfg.roller_length / 2 - 0.002])
    _place(env, _in_container(env, 1, local))
    end = roller_on_holder.roller_lower_end(env.data, env.ids, env.ids.target_site, cfg)
    assert not roller_on_holder.roller_threaded(cfg, end)
    contact = _offending(task, env, lifted=True, released=False)
    assert contact is not None and contact.reason == "collision_target"
    assert _verdict_after_release(task, env) == success.Verdict(False, "not_placed")


def test_roller_beside_the_holder_is_not_placed() -> None:
    task = "roller_on_holder"
    env = _env(task)
    source = env.current_frames()[0]
    cfg = env.config
    pose = Frame(
        np.eye(3), source.b + np.array([0.0, 0.2, -cfg.opening_height + cfg.roller_length / 2])
    )
    _place(env, pose)
    assert _verdict_after_release(task, env) == success.Verdict(False, "not_placed")


def test_alarm_screen_agrees_with_the_alarm_matrix_on_every_contact_set() -> None:
    """The memoised screen gives the direct lookup's answer on each contact set, for each
    phase's matrix, and forgets a replaced matrix."""
    task = "flower_in_vase"
    env = _env(task)
    cfg = env.config
    local = Frame(np.eye(3), [cfg.vase_outer_radius + 0.006, 0.0, -0.05])
    _place(env, _in_container(env, 1, local))  # the object pushed into the target's outer wall
    m, d = env.model, env.data
    phases = [
        _alarms(env, lifted, released) for lifted in (False, True) for released in (False, True)
    ]
    screen = contacts.AlarmScreen(phases[0], max_memo=3)
    answers = set()
    for step in range(400):
        alarms = phases[(step // 50) % len(phases)]
        if alarms is not screen.alarms:
            screen.set_alarms(alarms)
        mujoco.mj_step(m, d)
        g = d.contact.geom
        expected = d.ncon > 0 and bool(alarms[g[:, 0], g[:, 1]].any())
        assert screen.any_alarm(d) == expected
        assert screen.any_alarm(d) == expected  # the memoised answer
        answers.add(expected)
    assert answers == {False, True}


# Self-collision -------------------------------------------------------------------------------

FOLDED_INTO_BASE = np.array([0.0, 0.1, 0.0, -3.0, 0.0, 1.586, 0.785])
"""Right-arm joint angles (rad, within the limits) that fold the hand into the link0 column."""


def test_wrist_folded_into_the_base_is_self_collision() -> None:
    env = _env("flower_in_vase")
    env.data.qpos[env.ids.right.qpos] = FOLDED_INTO_BASE
    mujoco.mj_forward(env.model, env.data)
    event = _offending("flower_in_vase", env, lifted=False, released=False)
    assert event is not None and event.reason == "self_collision"
    assert {event.body1, event.body2} == {"right/link0", "right/hand"}


@pytest.mark.parametrize("task", envs.task_names())
def test_no_arm_touches_itself_at_rest_in_any_stored_situation(task: str) -> None:
    """Links joined by a joint never collide (parent filter, link0-link1 exclude) and the
    wrist's primitives clear each other: no self-contact at the start of any stored trial."""
    for name in ("train", "validation", "random20"):
        for situation in envs.situation_set(task, name):
            env = envs.make(task, situation)
            mujoco.mj_forward(env.model, env.data)
            own = [
                (
                    env.model.body(env.model.geom_bodyid[g1]).name,
                    env.model.body(env.model.geom_bodyid[g2]).name,
                )
                for g1, g2 in env.data.contact.geom[: env.data.ncon]
            ]
            own = [p for p in own if p[0].split("/")[0] == p[1].split("/")[0] != "world"]
            assert own == [], (name, own)


def test_link5_and_link7_clear_each_other_at_every_joint6_angle_of_the_working_range() -> None:
    """Link5's joint-6 housing is round about joint 6, so link7's flange clears it at every
    angle; below 0.7 rad the flange folds onto link5's back, a real self-collision."""
    env = _env("flower_in_vase")
    m, d = env.model, env.data
    link5, link7 = m.body("right/link5").id, m.body("right/link7").id
    g5 = [g for g in env.ids.right.arm_geoms if m.geom_bodyid[g] == link5]
    g7 = [g for g in env.ids.right.arm_geoms if m.geom_bodyid[g] == link7]
    home = d.qpos[env.ids.right.qpos].copy()
    for q6 in np.linspace(0.8, 3.75, 12):
        d.qpos[env.ids.right.qpos] = [*home[:5], q6, home[6]]
        mujoco.mj_forward(m, d)
        assert min(mujoco.mj_geomDistance(m, d, a, b, 0.1, None) for a in g5 for b in g7) > 0
    d.qpos[env.ids.right.qpos] = [*home[:5], 0.0, home[6]]
    mujoco.mj_forward(m, d)
    assert min(mujoco.mj_geomDistance(m, d, a, b, 0.1, None) for a in g5 for b in g7) < 0
