"""Ablations of the relevance f2: fixed 0 / 1, linear ramp, hard switch at the best d."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fwmg import Demonstration, FitError, FrameWeightedGenerator, NotFittedError, make_method
from fwmg.baselines.ablations import FixedF2Generator, LinearF2Generator, SwitchF2Generator
from fwmg.synthetic import make_synthetic_demos, sample_situation


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    return make_synthetic_demos(3, np.random.default_rng(8), n_points=80)


@pytest.fixture(scope="module")
def switch(demos: list[Demonstration]) -> SwitchF2Generator:
    return SwitchF2Generator().fit(demos)


@pytest.mark.parametrize("value", [0.0, 1.0])
def test_fixed_f2_is_rigid_with_frame_1_or_2(demos: list[Demonstration], value: float) -> None:
    gen = FixedF2Generator(value).fit(demos)
    frames = sample_situation(np.random.default_rng(1))
    out = gen.generate(frames, reference=1)
    ref, j = demos[1], int(value)  # f2 = 0: frame 1 carries the reference; f2 = 1: frame 2
    np.testing.assert_allclose(
        out.positions, frames[j].to_world(ref.frames[j].to_local(ref.positions)), atol=1e-12
    )


def test_linear_ramp_weights_and_endpoints(demos: list[Demonstration]) -> None:
    gen = LinearF2Generator().fit(demos)
    d = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(gen.f2_relevance(d), d)
    frames = sample_situation(np.random.default_rng(3))
    out = gen.generate(frames, reference=2)
    ref = demos[2]
    # d = 0 follows frame 1, d = 1 follows frame 2.
    np.testing.assert_allclose(
        out.positions[0], frames[0].to_world(ref.frames[0].to_local(ref.positions[0])), atol=1e-12
    )
    np.testing.assert_allclose(
        out.positions[-1], frames[1].to_world(ref.frames[1].to_local(ref.positions[-1])), atol=1e-12
    )


def test_switch_point_minimises_the_pairwise_objective(
    demos: list[Demonstration], switch: SwitchF2Generator
) -> None:
    assert switch.switch_point is not None and switch.switch_objectives is not None
    assert switch.diagnostics is not None
    assert switch.diagnostics.objective == pytest.approx(switch.switch_objectives.min())
    assert switch.diagnostics.objective == pytest.approx(switch._evaluate(demos))
    # The synthetic relevance is a sigmoid centred at d = 0.5: the best hard switch is near it.
    assert 0.3 <= switch.switch_point <= 0.7
    # A switch at d = 0 is f2 = 1 everywhere.
    one = FixedF2Generator(1.0).fit(demos)
    assert one.diagnostics is not None
    assert switch.switch_objectives[0] == pytest.approx(one.diagnostics.objective)
    d = np.array([0.0, switch.switch_point - 1e-9, switch.switch_point, 1.0])
    np.testing.assert_array_equal(switch.f2_relevance(d), [0.0, 0.0, 1.0, 1.0])


def test_fitted_generator_beats_its_ablations_on_its_objective(
    demos: list[Demonstration], switch: SwitchF2Generator
) -> None:
    fitted = FrameWeightedGenerator().fit(demos).diagnostics
    assert fitted is not None
    others = {
        "f2=0": FixedF2Generator(0.0).fit(demos).diagnostics,
        "f2=1": FixedF2Generator(1.0).fit(demos).diagnostics,
        "linear": LinearF2Generator().fit(demos).diagnostics,
        "switch": switch.diagnostics,
    }
    for name, diag in others.items():
        assert diag is not None
        assert fitted.objective <= diag.objective + 1e-12, (name, fitted.objective, diag.objective)


def test_save_load_round_trip(
    tmp_path: Path, demos: list[Demonstration], switch: SwitchF2Generator
) -> None:
    frames = sample_situation(np.random.default_rng(4))
    for gen in (switch, FixedF2Generator(1.0).fit(demos)):
        path = tmp_path / f"{type(gen).__name__}.npz"
        gen.save(path)
        loaded = type(gen).load(path)
        np.testing.assert_array_equal(
            loaded.generate(frames).positions, gen.generate(frames).positions
        )


def test_registry_builds_the_ablations() -> None:
    zero, one = make_method("fixed-f2-0"), make_method("fixed-f2-1")
    assert isinstance(zero, FixedF2Generator) and zero.value == 0.0
    assert isinstance(one, FixedF2Generator) and one.value == 1.0
    assert isinstance(make_method("linear-f2"), LinearF2Generator)
    assert isinstance(make_method("switch-f2"), SwitchF2Generator)


def test_errors() -> None:
    with pytest.raises(FitError, match=r"\[0, 1\]"):
        FixedF2Generator(1.5)
    with pytest.raises(FitError, match="switch_point"):
        SwitchF2Generator(switch_point=-0.1)
    with pytest.raises(NotFittedError):
        SwitchF2Generator().f2_relevance(np.zeros(3))
