"""Augmented TP-GMM: augmentation to n_total, sampler use, determinism, errors."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from baseline_data import pick_place_demos

from fwmg import (
    TPGMM,
    AugmentedTPGMM,
    Demonstration,
    Frame,
    FrameWeightedGenerator,
    InvalidDemonstrationError,
    NotFittedError,
    Segmented,
    Trajectory,
    gripper_events,
    perturbation_sampler,
)
from fwmg.synthetic import make_synthetic_demos, sample_situation


class _RigidReplay:
    """Test generator: the first demo carried rigidly with frame 1; records its calls."""

    def __init__(self) -> None:
        self.fitted_on = 0
        self.calls: list[list[Frame]] = []

    def fit(self, demos: Sequence[Demonstration]) -> _RigidReplay:
        self.demo = demos[0]
        self.fitted_on = len(demos)
        return self

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        self.calls.append(list(frames))
        return Trajectory(
            positions=frames[0].to_world(self.demo.frames[0].to_local(self.demo.positions))
        )


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    return make_synthetic_demos(2, np.random.default_rng(5), n_points=70)


def test_augments_to_n_total_with_sampled_situations(demos: list[Demonstration]) -> None:
    drawn: list[list[Frame]] = []

    def sampler(rng: np.random.Generator) -> list[Frame]:
        drawn.append(sample_situation(rng))
        return drawn[-1]

    generator = _RigidReplay()
    model = AugmentedTPGMM(sampler, n_total=9, generator=generator).fit(demos)
    assert generator.fitted_on == 2
    assert len(model.synthetic_demos) == 7 == len(drawn) == len(generator.calls)
    for demo, frames in zip(model.synthetic_demos, drawn):
        assert demo.metadata["synthetic"] is True
        assert all(a.allclose(b) for a, b in zip(demo.frames, frames))
    # TP-GMM saw the union: refitting it on the same 9 demos gives the same model.
    reference = TPGMM().fit(demos + model.synthetic_demos)
    np.testing.assert_array_equal(model.tpgmm.means, reference.means)
    out = model.generate(sample_situation(np.random.default_rng(1)))
    assert out.covariances is not None and np.all(np.isfinite(out.positions))


def test_no_augmentation_when_already_large(demos: list[Demonstration]) -> None:
    model = AugmentedTPGMM(sample_situation, n_total=2, generator=_RigidReplay()).fit(demos)
    assert model.synthetic_demos == []
    np.testing.assert_array_equal(model.tpgmm.means, TPGMM().fit(demos).means)


def test_same_seed_same_model_different_seed_different(demos: list[Demonstration]) -> None:
    def fit(seed: int) -> AugmentedTPGMM:
        return AugmentedTPGMM(sample_situation, n_total=5, generator=_RigidReplay(), seed=seed).fit(
            demos
        )

    a, b, c = fit(3), fit(3), fit(4)
    for x, y in zip(a.synthetic_demos, b.synthetic_demos):
        np.testing.assert_array_equal(x.positions, y.positions)
    np.testing.assert_array_equal(a.tpgmm.means, b.tpgmm.means)
    assert not np.allclose(a.synthetic_demos[0].positions, c.synthetic_demos[0].positions)


def test_default_sampler_perturbs_training_frames(demos: list[Demonstration]) -> None:
    sampler = perturbation_sampler(demos, position_std=0.01, rotation_std=0.02)
    rng = np.random.default_rng(0)
    for _ in range(20):
        frames = sampler(rng)
        assert len(frames) == 2
        nearest = min(
            max(float(np.linalg.norm(f.b - g.b)) for f, g in zip(frames, d.frames)) for d in demos
        )
        assert 0.0 < nearest < 0.06
    model = AugmentedTPGMM(n_total=4, generator=_RigidReplay()).fit(demos)
    assert len(model.synthetic_demos) == 2


def test_errors(demos: list[Demonstration]) -> None:
    with pytest.raises(NotFittedError):
        AugmentedTPGMM(sample_situation).generate(demos[0].frames)
    with pytest.raises(InvalidDemonstrationError, match="situation_sampler must return 2"):
        AugmentedTPGMM(lambda rng: [Frame.identity()], generator=_RigidReplay()).fit(demos)


def test_default_generator_is_frame_weighted(demos: list[Demonstration]) -> None:
    from fwmg.generator import FrameWeightedGenerator

    model = AugmentedTPGMM(sample_situation, n_total=4).fit(demos)
    assert isinstance(model.generator, FrameWeightedGenerator)
    assert len(model.synthetic_demos) == 2


def test_multi_frame_task_is_augmented_whole() -> None:
    demos, new_frames = pick_place_demos(np.random.default_rng(6), 2)
    perturb = perturbation_sampler(demos, position_std=0.02, rotation_std=0.05)
    model = AugmentedTPGMM(
        perturb,
        n_total=5,
        generator=Segmented(FrameWeightedGenerator),
        model=Segmented(TPGMM),
    ).fit(demos)
    assert len(model.synthetic_demos) == 3
    for demo in model.synthetic_demos:
        assert demo.n_frames == 3 and demo.gripper is not None
        assert len(gripper_events(demo.gripper)) == 2  # close and release, like the real demos
    out = model.generate(new_frames)
    assert np.all(np.isfinite(out.positions)) and out.gripper is not None
