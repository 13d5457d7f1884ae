"""``envs.make(task, situation) -> TaskEnv``: the compiled scene of one task in one situation.

Bodies added to the bimanual scene: ``source`` (static, on the right table, frame-1 site
``source_frame``), ``target`` (a child of ``left/hand``, rigidly mounted, frame-2 site
``target_frame``) and ``object`` (free joint ``object/joint``). Geom names are prefixed
``source/``, ``target/`` and ``object/``. The model's keyframe ``initial`` holds the reset state:
right arm at :data:`envs.sim.scene.HOME_Q` with the gripper open, left arm at ``situation.left_q``
with the fingers on the target container, the object at rest in the source. A task whose target
differs from its source gives ``target_geoms``; one with loose bodies (the balls of a pour) adds
them with ``add_loose_bodies``. A task with an
obstacle (``obstacle_geoms`` in its module, the pose in ``situation.obstacle``) adds the static
body ``obstacle`` (frame-3 site ``obstacle_frame``, geoms prefixed ``obstacle/``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import SituationError
from envs.registry import TaskSpec, get_task
from envs.sim import scene
from envs.sim.geoms import add_geoms
from envs.sim.poses import frame_from, grasp_approach_yaw, minimal_rotation
from envs.sim.task_config import AnyTaskConfig
from envs.situation import Situation
from envs.validation import check_left_q, check_ranges, obstacle_frame, situation_frames
from fwmg.frames import Frame

TCP_IN_HAND = frame_from(np.eye(3), [0.0, 0.0, 0.1034])
"""The ``tcp`` site in the ``hand`` body (panda.xml)."""

INITIAL_KEY = "initial"


def _ids(model: mujoco.MjModel, names: tuple[str, ...], kind: mujoco.mjtObj) -> NDArray[np.int64]:
    return np.array([mujoco.mj_name2id(model, kind, n) for n in names], dtype=np.int64)


def _body_geoms(model: mujoco.MjModel, body_names: tuple[str, ...]) -> NDArray[np.int64]:
    bodies = {model.body(n).id for n in body_names}
    return np.array(
        [g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies and _collides(model, g)],
        dtype=np.int64,
    )


def _collides(model: mujoco.MjModel, geom: int) -> bool:
    return bool(model.geom_contype[geom] or model.geom_conaffinity[geom])


def _prefixed_geoms(model: mujoco.MjModel, prefix: str) -> NDArray[np.int64]:
    """Collision geoms of the bodies named ``prefix...`` (not the target hanging in the hand)."""
    return np.array(
        [
            g
            for g in range(model.ngeom)
            if model.body(int(model.geom_bodyid[g])).name.startswith(prefix) and _collides(model, g)
        ],
        dtype=np.int64,
    )


@dataclass(frozen=True)
class ArmIds:
    """Cached ids of one arm (all arrays are int64)."""

    qpos: NDArray[np.int64]  # (7,) qpos addresses of joints 1..7
    dof: NDArray[np.int64]  # (7,) dof addresses
    actuators: NDArray[np.int64]  # (7,) torque actuator ids
    gripper_actuator: int
    finger_qpos: NDArray[np.int64]  # (2,)
    finger_dof: NDArray[np.int64]  # (2,)
    tcp_site: int
    hand_body: int
    hand_geoms: NDArray[np.int64]  # collision geoms of the hand body
    finger_geoms: NDArray[np.int64]  # collision geoms of both fingers (bodies and pads)
    pad_geoms: NDArray[np.int64]  # the two fingertip pads
    arm_geoms: NDArray[np.int64]  # collision geoms of the arm's own bodies (links, hand, fingers)

    @classmethod
    def of(cls, model: mujoco.MjModel, prefix: str) -> ArmIds:
        names = scene.arm_names(prefix)
        joints = _ids(model, names["joints"], mujoco.mjtObj.mjOBJ_JOINT)
        fingers = _ids(model, names["fingers"], mujoco.mjtObj.mjOBJ_JOINT)
        return cls(
            qpos=model.jnt_qposadr[joints].astype(np.int64),
            dof=model.jnt_dofadr[joints].astype(np.int64),
            actuators=_ids(model, names["actuators"], mujoco.mjtObj.mjOBJ_ACTUATOR),
            gripper_actuator=int(model.actuator(names["gripper"][0]).id),
            finger_qpos=model.jnt_qposadr[fingers].astype(np.int64),
            finger_dof=model.jnt_dofadr[fingers].astype(np.int64),
            tcp_site=int(model.site(prefix + "tcp").id),
            hand_body=int(model.body(prefix + "hand").id),
            hand_geoms=_body_geoms(model, (prefix + "hand",)),
            finger_geoms=_body_geoms(model, (prefix + "left_finger", prefix + "right_finger")),
            pad_geoms=_ids(
                model, (prefix + "left_pad", prefix + "right_pad"), mujoco.mjtObj.mjOBJ_GEOM
            ),
            arm_geoms=_prefixed_geoms(model, prefix),
        )


@dataclass(frozen=True)
class SceneIds:
    """Cached ids of a task scene."""

    right: ArmIds
    left: ArmIds
    object_body: int
    object_qpos: int  # address of the free joint's 7 qpos (pos, wxyz quat)
    object_dof: int  # address of its 6 dofs
    object_geoms: NDArray[np.int64]
    source_body: int
    source_geoms: NDArray[np.int64]
    source_site: int
    target_body: int
    target_geoms: NDArray[np.int64]
    target_site: int
    obstacle_geoms: NDArray[np.int64]  # empty without an obstacle
    obstacle_site: int  # -1 without an obstacle

    @classmethod
    def of(cls, model: mujoco.MjModel) -> SceneIds:
        joint = model.joint("object/joint")
        has_obstacle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "obstacle") >= 0
        return cls(
            right=ArmIds.of(model, "right/"),
            left=ArmIds.of(model, "left/"),
            object_body=int(model.body("object").id),
            object_qpos=int(joint.qposadr[0]),
            object_dof=int(joint.dofadr[0]),
            object_geoms=_body_geoms(model, ("object",)),
            source_body=int(model.body("source").id),
            source_geoms=_body_geoms(model, ("source",)),
            source_site=int(model.site("source_frame").id),
            target_body=int(model.body("target").id),
            target_geoms=_body_geoms(model, ("target",)),
            target_site=int(model.site("target_frame").id),
            obstacle_geoms=_body_geoms(model, ("obstacle",))
            if has_obstacle
            else np.zeros(0, dtype=np.int64),
            obstacle_site=int(model.site("obstacle_frame").id) if has_obstacle else -1,
        )


def _add_frame_site(body: mujoco.MjsBody, name: str) -> None:
    body.add_site(name=name, size=[0.008, 0.008, 0.008], rgba=[1.0, 0.6, 0.0, 1.0], group=4)


def build_spec(
    task: TaskSpec, situation: Situation, config: AnyTaskConfig | None = None
) -> mujoco.MjSpec:
    """The task scene's spec for ``situation`` (see the module docstring)."""
    config = config or task.config
    spec = scene.build_scene_spec(config.physics_dt)
    frame1, frame2 = situation_frames(task, situation)
    obstacle_pose = obstacle_frame(situation)
    if obstacle_pose is not None:
        obstacle = spec.worldbody.add_body(
            name="obstacle", pos=obstacle_pose.b.tolist(), quat=obstacle_pose.quat_wxyz
        )
        add_geoms(obstacle, "obstacle/", task.module.obstacle_geoms(config))
        _add_frame_site(obstacle, "obstacle_frame")

    source = spec.worldbody.add_body(name="source", pos=frame1.b.tolist(), quat=frame1.quat_wxyz)
    add_geoms(source, "source/", task.container_geoms(config))
    _add_frame_site(source, "source_frame")

    # The target hangs in the left hand: hand -> tcp -> container frame C.
    container_in_hand = TCP_IN_HAND.compose(task.left_tcp_in_container(config).inverse())
    target = spec.body("left/hand").add_body(
        name="target", pos=container_in_hand.b.tolist(), quat=container_in_hand.quat_wxyz
    )
    target_geoms = getattr(task.module, "target_geoms", None)  # a target unlike the source
    add_geoms(target, "target/", (target_geoms or task.container_geoms)(config))
    _add_frame_site(target, "target_frame")
    for finger in ("left/left_finger", "left/right_finger"):
        spec.add_exclude(bodyname1=finger, bodyname2="target")

    rest = frame1.compose(task.object_in_container(config))
    obj = spec.worldbody.add_body(name="object", pos=rest.b.tolist(), quat=rest.quat_wxyz)
    obj.add_freejoint(name="object/joint")
    add_geoms(obj, "object/", task.object_geoms(config))
    add_loose = getattr(task.module, "add_loose_bodies", None)
    if add_loose is not None:  # e.g. the balls in a cup, at rest in the object at ``rest``
        add_loose(spec.worldbody, config, rest)

    target_cam_pos = frame2.b + np.array([0.55, 0.45, 0.35])
    spec.worldbody.add_camera(
        name="target",
        pos=target_cam_pos.tolist(),
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY,
        targetbody="target",
    )
    return spec


def _initial_qpos_ctrl(
    model: mujoco.MjModel, task: TaskSpec, situation: Situation, config: AnyTaskConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    ids = SceneIds.of(model)
    qpos = model.qpos0.copy()
    qpos[ids.right.qpos] = scene.HOME_Q
    qpos[ids.right.finger_qpos] = scene.GRIPPER_OPEN / 2
    qpos[ids.left.qpos] = situation.left_q
    qpos[ids.left.finger_qpos] = config.left_gripper_width / 2
    frame1, _ = situation_frames(task, situation)
    rest = frame1.compose(task.object_in_container(config))
    qpos[ids.object_qpos : ids.object_qpos + 3] = rest.b
    qpos[ids.object_qpos + 3 : ids.object_qpos + 7] = rest.quat_wxyz
    ctrl = np.zeros(model.nu)
    ctrl[ids.right.gripper_actuator] = scene.GRIPPER_OPEN
    ctrl[ids.left.gripper_actuator] = config.left_gripper_width
    return qpos, ctrl


class TaskEnv:
    """A task scene in one situation: model, data, frames, cached ids and nominal poses.

    Attributes:
        task: The registered task.
        config: The task config used to build the scene.
        situation: The situation.
        model, data: The compiled MuJoCo model and its data, reset to the keyframe ``initial``.
        ids: Cached joint, actuator, site and geom ids (:class:`SceneIds`).
        frames: [frame 1 (source), frame 2 (target)] as ``fwmg.Frame``: the container sites at
            reset (frame 2 differs from the situation's nominal numbers by the left IK's
            residual, well under 1 mm); then frame 3, the obstacle, in a task with one.
    """

    def __init__(
        self, task: TaskSpec, situation: Situation, config: AnyTaskConfig | None = None
    ) -> None:
        if situation.task != task.name:
            raise SituationError(
                f"Situation is for task {situation.task!r}, cannot build task {task.name!r}."
            )
        # The cheap checks (the full ones, with right-arm IK and collisions, are
        # envs.check_situation's): numbers in range, left_q holding the target at frame 2.
        check_ranges(task, situation)
        check_left_q(task, situation)
        self.task = task
        self.config = config or task.config
        self.situation = situation
        spec = build_spec(task, situation, self.config)
        key = spec.add_key(name=INITIAL_KEY)
        model = spec.compile()
        # The key's values need the compiled qpos layout: fill them in (spec and model alike).
        qpos, ctrl = _initial_qpos_ctrl(model, task, situation, self.config)
        key.qpos, key.ctrl = qpos.tolist(), ctrl.tolist()
        model.key_qpos[0], model.key_ctrl[0] = qpos, ctrl
        self.spec = spec
        self.model: mujoco.MjModel = model
        self.data = mujoco.MjData(self.model)
        self.ids = SceneIds.of(self.model)
        self.reset()
        self.frames: list[Frame] = self.current_frames()

    def rebuild(self) -> None:
        """Compile ``spec`` again after an edit (e.g. teleop's mocap target) and replace
        ``model``, ``data`` and ``ids`` together by the new scene's; then ``reset``.

        ``frames`` stay those of the construction: an edit must not move the containers.
        """
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.ids = SceneIds.of(self.model)
        self.reset()

    def reset(self) -> None:
        """Back to the keyframe ``initial`` (time 0), kinematics computed."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(INITIAL_KEY).id)
        mujoco.mj_forward(self.model, self.data)

    @property
    def initial_qpos(self) -> NDArray[np.float64]:
        return np.array(self.model.key(INITIAL_KEY).qpos)

    def tcp_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Right TCP (position (3,), quaternion (4,) wxyz) from the current ``data``."""
        return self._site_pose(self.ids.right.tcp_site)

    def left_tcp_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._site_pose(self.ids.left.tcp_site)

    def _site_pose(self, site: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pos = self.data.site_xpos[site].copy()
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[site])
        return pos, quat

    def current_frames(self) -> list[Frame]:
        """[frame 1, frame 2] from the container sites in the current ``data`` (and frame 3
        from the obstacle's site in a task with an obstacle)."""
        sites = [self.ids.source_site, self.ids.target_site]
        if self.ids.obstacle_site >= 0:
            sites.append(self.ids.obstacle_site)
        return [Frame(self.data.site_xmat[s].reshape(3, 3), self.data.site_xpos[s]) for s in sites]

    def gripper_width(self) -> float:
        """Opening between the right pads (sum of the two finger positions), m."""
        return float(self.data.qpos[self.ids.right.finger_qpos].sum())

    def object_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Carried object (position (3,), quaternion (4,) wxyz) from ``qpos``."""
        a = self.ids.object_qpos
        return self.data.qpos[a : a + 3].copy(), self.data.qpos[a + 3 : a + 7].copy()

    def grasp_frame(self) -> Frame:
        """Nominal TCP grasp pose on the object resting in the source, as a Frame (world).

        A side grasp (fingers closing across the object, TCP x along its axis) approaching along
        the axis the object is tilted about on its way to the target, from outside
        (``envs.sim.poses.grasp_approach_yaw``, in steps of the task's ``GRASP_YAW_STEP``).
        """
        source, target = self.frames[:2]
        rest = source.compose(self.task.object_in_container(self.config))
        centre = rest.compose(self.task.grasp_in_object(0.0, self.config)).b
        yaw = grasp_approach_yaw(source, target, centre, self.task.grasp_yaw_step)
        return rest.compose(self.task.grasp_in_object(yaw, self.config))

    def place_frame(self) -> Frame:
        """Nominal TCP pose with the object resting in the target, aligned to its axis.

        The grasp pose moved by the smallest rotation that turns the source axis onto the target
        axis (both containers are symmetric about their axis), so that the object rests in the
        target as it rested in the source: ``p = b_2 + R (p_grasp - b_1)``, ``A = R A_grasp``.
        A task whose object is not placed (a pour) gives its own, ``place_frame(config,
        frames, grasp)`` in its module (e.g. the pouring pose).
        """
        source, target = self.frames[:2]
        grasp = self.grasp_frame()
        own = getattr(self.task.module, "place_frame", None)
        if own is not None:
            placed: Frame = own(self.config, self.frames, grasp)
            return placed
        R = minimal_rotation(source.A[:, 2], target.A[:, 2])
        return Frame(R @ grasp.A, target.b + R @ (grasp.b - source.b))

    def grasp_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Nominal TCP grasp pose (position (3,), quaternion (4,) wxyz), see ``grasp_frame``."""
        f = self.grasp_frame()
        return f.b.copy(), f.quat_wxyz

    def place_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Nominal TCP place pose (position (3,), quaternion (4,) wxyz), see ``place_frame``."""
        f = self.place_frame()
        return f.b.copy(), f.quat_wxyz


def make(task: str, situation: Situation, config: AnyTaskConfig | None = None) -> TaskEnv:
    """Build the scene of ``task`` (a registered name) in ``situation``.

    Args:
        task: Registered task name (``envs.task_names()``).
        situation: The situation; its ``task`` must equal ``task``.
        config: Optional config overriding the task's default one (same dataclass).
    """
    return TaskEnv(get_task(task), situation, config)
