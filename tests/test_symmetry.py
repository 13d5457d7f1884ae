"""The task modules' declared symmetries against their geometry (envs.tasks.symmetry)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import envs
from envs.expert.config import ExpertConfig
from envs.sim.geoms import GeomDef
from envs.tasks.symmetry import (
    AxialSymmetry,
    TaskSymmetry,
    combined,
    rotated_about_axis,
    source_yaw_step,
)
from experiments.plan_rules import source_step
from fwmg.frames import Frame

# A box's own symmetries: a quarter turn about z swaps its x and y sizes, so compare boxes by
# their corner sets instead of their quaternions.


def _signature(g: GeomDef, turn: float) -> tuple[str, np.ndarray]:
    """The geom turned by ``turn`` about z, as (type, sorted points of its surface's extremes)."""
    R = Rotation.from_euler("z", turn) * Rotation.from_quat(
        [g.quat[1], g.quat[2], g.quat[3], g.quat[0]]
    )
    pos = Rotation.from_euler("z", turn).apply(np.asarray(g.pos))
    size = np.asarray(g.size + (0.0,) * (3 - len(g.size)))
    if g.type == "box":
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = R.apply(corners * size[:3]) + pos
    elif g.type in ("cylinder", "capsule"):
        # a body of revolution about its own z: its axis end points and its radius
        axis = R.apply(np.array([[0.0, 0.0, -size[1]], [0.0, 0.0, size[1]]]))
        pts = np.vstack([axis + pos, [[size[0], 0.0, 0.0]]])
    else:  # sphere
        pts = np.vstack([pos, [[size[0], 0.0, 0.0]]])
    order = np.lexsort(np.round(pts, 9).T[::-1])
    return g.type, pts[order]


def _maps_onto_itself(geoms: list[GeomDef], turn: float) -> bool:
    colliding = [g for g in geoms if g.collide]
    originals = [_signature(g, 0.0) for g in colliding]
    for g in colliding:
        kind, pts = _signature(g, turn)
        same = [
            o
            for o in originals
            if o[0] == kind and o[1].shape == pts.shape and np.allclose(o[1], pts, atol=1e-9)
        ]
        if not same:
            return False
    return True


@pytest.mark.parametrize("task", envs.task_names())
def test_declared_symmetry_maps_the_geometry_onto_itself(task: str) -> None:
    spec = envs.get_task(task)
    sym = spec.symmetry
    for body, geoms in (
        (sym.container, spec.container_geoms()),
        (sym.object, spec.object_geoms()),
    ):
        if body.order is None:  # a body of revolution: any turn maps it
            assert all(_maps_onto_itself(geoms, turn) for turn in (0.37, 1.0, 2.9))
            continue
        assert _maps_onto_itself(geoms, 2 * math.pi / body.order)
        # and the declaration is the largest such order: half the step does not map it
        assert not _maps_onto_itself(geoms, math.pi / body.order)


SOURCE_STEPS = {"cup_pour": math.pi / 8}
"""The source body's step where it is not a quarter turn (the cup: 16 wall boxes on a round
coaster)."""


@pytest.mark.parametrize("task", envs.task_names())
def test_the_source_body_repeats_every_quarter_turn(task: str) -> None:
    expected = SOURCE_STEPS.get(task, math.pi / 2)
    assert source_yaw_step(envs.get_task(task).symmetry) == pytest.approx(expected)


GRIP_PARTS = {
    "roller_on_holder": "ring",
    "flower_in_vase": "stem",
    "flower_past_obstacle": "stem",
    "cup_pour": "wall",
}
"""The object geoms the fingers close on, by name prefix."""


@pytest.mark.parametrize("task", envs.task_names())
def test_the_grasped_geoms_repeat_at_the_grasp_step(task: str) -> None:
    """The plan rules turn the source frame by the task's ``GRASP_YAW_STEP`` (another grasp
    side): the part the fingers close on maps onto itself at that step, and every one of the
    expert's grasp sides is a multiple of it."""
    spec = envs.get_task(task)
    step = spec.grasp_yaw_step
    assert step == pytest.approx(math.pi / 8)  # 22.5 degrees for every task today
    geoms = [g for g in spec.object_geoms() if g.name.startswith(GRIP_PARTS[task])]
    assert geoms
    assert _maps_onto_itself(geoms, step) and _maps_onto_itself(geoms, 5 * step)
    for side in ExpertConfig().grasp_rotations:
        assert abs(math.remainder(side, step)) < 1e-12
    assert source_step(task) == step


def test_a_ring_of_faces_does_not_repeat_at_half_the_step() -> None:
    """The grip test can fail: the roller's 16 faces do not map at 11.25 degrees."""
    spec = envs.get_task("roller_on_holder")
    ring = [g for g in spec.object_geoms() if g.name.startswith("ring")]
    assert not _maps_onto_itself(ring, spec.grasp_yaw_step / 2)


def test_combined_orders_and_bodies_of_revolution() -> None:
    assert combined(AxialSymmetry(16), AxialSymmetry(4)).order == 4
    assert combined(AxialSymmetry(None), AxialSymmetry(6)).order == 6
    assert combined(AxialSymmetry(None), AxialSymmetry(None)).order is None
    assert source_yaw_step(TaskSymmetry(AxialSymmetry(None), AxialSymmetry(None))) == 0.0
    with pytest.raises(ValueError, match="positive int"):
        AxialSymmetry(0)


def test_rotated_about_axis_keeps_the_axis_and_origin() -> None:
    frame = Frame(Rotation.from_euler("xz", [0.4, 1.1]).as_matrix(), np.array([0.1, -0.5, 0.3]))
    turned = rotated_about_axis(frame, 0.7)
    np.testing.assert_allclose(turned.b, frame.b)
    np.testing.assert_allclose(turned.A[:, 2], frame.A[:, 2], atol=1e-12)
    angle = math.atan2(frame.A[:, 1] @ turned.A[:, 0], frame.A[:, 0] @ turned.A[:, 0])
    assert angle == pytest.approx(0.7)
