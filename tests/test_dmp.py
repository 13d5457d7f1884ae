"""DMP baseline (movement_primitives): start and goal mapping, reproduction, errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fwmg import (
    Demonstration,
    FitError,
    Frame,
    InvalidDemonstrationError,
    NotFittedError,
    Trajectory,
)
from fwmg.baselines.dmp import DMPMethod, nearest_situation_index
from fwmg.synthetic import make_synthetic_demos, sample_situation

pytest.importorskip("movement_primitives.dmp")


@pytest.fixture
def demos() -> list[Demonstration]:
    return make_synthetic_demos(3, np.random.default_rng(3), n_points=80)


def _mapped_endpoints(demo: Demonstration, frames: list[Frame]) -> tuple[np.ndarray, np.ndarray]:
    start = frames[0].to_world(demo.frames[0].to_local(demo.positions[0]))
    goal = frames[1].to_world(demo.frames[1].to_local(demo.positions[-1]))
    return start, goal


@pytest.mark.parametrize("use_orientations", [False, True])
def test_starts_at_mapped_start_and_reaches_mapped_goal(
    demos: list[Demonstration], use_orientations: bool
) -> None:
    method = DMPMethod(reference=1, use_orientations=use_orientations).fit(demos)
    frames = sample_situation(np.random.default_rng(9))
    out = method.generate(frames)
    start, goal = _mapped_endpoints(demos[1], frames)
    assert len(out) == len(demos[1])
    np.testing.assert_allclose(out.positions[0], start, atol=1e-9)
    assert np.linalg.norm(out.positions[-1] - goal) < 0.01
    if use_orientations:
        assert out.orientations is not None and demos[1].orientations is not None
        q0 = demos[1].orientations[0]
        expected = Rotation.from_matrix(
            frames[0].A @ demos[1].frames[0].A.T @ Rotation.from_quat(q0[[1, 2, 3, 0]]).as_matrix()
        )
        got = Rotation.from_quat(out.orientations[0][[1, 2, 3, 0]])
        assert (got.inv() * expected).magnitude() < 1e-6
    else:
        assert out.orientations is None


def test_reproduces_reference_in_its_own_situation(demos: list[Demonstration]) -> None:
    out = DMPMethod(reference=0).fit(demos).generate(demos[0].frames)
    err = np.linalg.norm(out.positions - demos[0].positions, axis=1)
    assert err.max() < 0.03, err.max()  # the DMP starts at rest, the synthetic demo does not


def test_nearest_situation_is_own_demo(demos: list[Demonstration]) -> None:
    for i, demo in enumerate(demos):
        assert nearest_situation_index(demos, demo.frames) == i
    method = DMPMethod().fit(demos)
    out = method.generate(demos[2].frames)
    np.testing.assert_allclose(out.positions[0], demos[2].positions[0], atol=1e-9)


def test_time_stamps_follow_the_reference(demos: list[Demonstration]) -> None:
    timed = [
        Demonstration(d.positions, d.frames, time=np.linspace(0.0, 4.0, len(d))) for d in demos
    ]
    out = DMPMethod(reference=0).fit(timed).generate(timed[0].frames)
    assert out.time is not None and out.time[-1] == pytest.approx(4.0)
    err = np.linalg.norm(out.positions - timed[0].positions, axis=1)
    assert err.max() < 0.03


def test_errors(demos: list[Demonstration]) -> None:
    with pytest.raises(NotFittedError):
        DMPMethod().generate(demos[0].frames)
    with pytest.raises(FitError, match="at least one"):
        DMPMethod().fit([])
    with pytest.raises(FitError, match="out of range"):
        DMPMethod(reference=5).fit(demos)
    with pytest.raises(InvalidDemonstrationError, match="without task frames"):
        DMPMethod().fit([Trajectory(positions=demos[0].positions)])  # type: ignore[list-item]
    with pytest.raises(InvalidDemonstrationError, match="frames 1 and 2"):
        DMPMethod().fit(demos).generate(demos[0].frames[:1])


def test_fwmg_imports_without_movement_primitives() -> None:
    code = (
        "import sys; sys.modules['movement_primitives'] = None\n"
        "import fwmg, fwmg.baselines.dmp, fwmg.methods\n"
        "assert 'movement_primitives' not in [m for m in sys.modules if sys.modules[m]]\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_repeated_rollout_is_kept_and_equals_a_fresh_one(
    demos: list[Demonstration], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same segment generated again (a plan choice does it for several candidates) reuses
    its rollout, a copy equal to what a fresh model gives; other frames roll out anew."""
    import fwmg.baselines.dmp as dmp_module

    oriented = [
        Demonstration(
            positions=d.positions,
            frames=d.frames,
            orientations=np.tile([1.0, 0.0, 0.0, 0.0], (len(d), 1)),
            time=d.time,
        )
        for d in demos
    ]
    model = DMPMethod(reference=1).fit(oriented)
    rollouts = []
    dmp_type = type(model._dmps[1])
    real = dmp_type.open_loop

    def counted(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        rollouts.append(1)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(dmp_type, "open_loop", counted)
    rng = np.random.default_rng(5)
    here, there = sample_situation(rng), sample_situation(rng)
    model.generate(here)
    again = model.generate(here)
    assert len(rollouts) == 1
    fresh = DMPMethod(reference=1).fit(oriented).generate(here)
    np.testing.assert_array_equal(again.positions, fresh.positions)
    assert again.orientations is not None and fresh.orientations is not None
    np.testing.assert_array_equal(again.orientations, fresh.orientations)
    model.generate(there)
    assert len(rollouts) == 3  # the new frames, and the fresh model's
    model.fit(oriented)
    model.generate(here)
    assert len(rollouts) == 4  # a refit forgets what it kept
    monkeypatch.setattr(dmp_module, "ROLLOUT_CACHE_SIZE", 1)
    model.generate(there)
    model.generate(here)
    assert len(rollouts) == 6 and len(model._rollouts) == 1
