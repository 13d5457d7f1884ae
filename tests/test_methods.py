"""Method protocol and registry: every registered method fits and generates."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import pytest
from baseline_data import pick_place_demos

import fwmg
from fwmg import (
    METHODS,
    Demonstration,
    Frame,
    FwmgError,
    Method,
    Trajectory,
    UnknownMethodError,
    make_method,
    method_names,
    register_method,
)
from fwmg.methods import dmp_available
from fwmg.synthetic import make_synthetic_demos, sample_situation

EXPECTED = [
    "fwmg",
    "tpgmm",
    "tpgmm-augmented",
    "fixed-f2-0",
    "fixed-f2-1",
    "linear-f2",
    "switch-f2",
    "fwmg-direct",
    "dmp",
]


class _Replay:
    """Replays the first demo rigidly with frame 1 (the README's example)."""

    def fit(self, demos: Sequence[Demonstration]) -> _Replay:
        self.demo = demos[0]
        return self

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        local = self.demo.frames[0].to_local(self.demo.positions)
        return Trajectory(positions=frames[0].to_world(local))


@pytest.fixture
def scratch_name() -> Iterator[str]:
    name = "test-replay"
    yield name
    METHODS.pop(name, None)


@pytest.fixture(scope="module")
def dataset() -> tuple[list[Demonstration], list[list[Frame]]]:
    rng = np.random.default_rng(21)
    demos = make_synthetic_demos(3, rng, n_points=60)
    return demos, [sample_situation(rng) for _ in range(3)]


def test_registry_has_the_issue_names_in_order() -> None:
    expected = EXPECTED if dmp_available() else EXPECTED[:-1]
    assert method_names() == expected
    assert list(fwmg.METHODS) == expected


def test_unknown_name_lists_valid_names() -> None:
    with pytest.raises(UnknownMethodError) as info:
        make_method("tp-gmm")
    message = str(info.value)
    assert "'tp-gmm'" in message
    for name in method_names():
        assert name in message
    assert isinstance(info.value, KeyError) and isinstance(info.value, FwmgError)


def test_defaults_and_overrides() -> None:
    model = make_method("tpgmm")
    assert isinstance(model, fwmg.TPGMM) and model.n_components == "auto"
    assert make_method("tpgmm", n_components=3).n_components == 3  # type: ignore[attr-defined]
    assert METHODS["tpgmm"].defaults == {"n_components": "auto", "reg": "auto"}
    assert METHODS["tpgmm-augmented"](n_total=4).n_total == 4  # type: ignore[attr-defined]


def test_register_in_one_call(
    scratch_name: str, dataset: tuple[list[Demonstration], list[list[Frame]]]
) -> None:
    demos, situations = dataset
    register_method(scratch_name, _Replay)
    assert scratch_name in method_names()
    out = make_method(scratch_name).fit(demos).generate(situations[0])
    assert out.positions.shape == demos[0].positions.shape
    with pytest.raises(FwmgError, match="already registered"):
        register_method(scratch_name, _Replay)
    register_method(scratch_name, _Replay, description="again", overwrite=True)
    assert METHODS[scratch_name].description == "again"
    with pytest.raises(FwmgError, match="callable"):
        register_method("bad", 3)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", method_names())
def test_every_registered_method_fits_and_generates(
    name: str, dataset: tuple[list[Demonstration], list[list[Frame]]]
) -> None:
    demos, situations = dataset
    overrides = (
        {"situation_sampler": sample_situation, "n_total": 5} if name == "tpgmm-augmented" else {}
    )
    method = make_method(name, **overrides)
    assert isinstance(method, Method)
    fitted = method.fit(demos)
    assert fitted is method
    for frames in situations:
        out = method.generate(frames, rng=np.random.default_rng(0))
        assert isinstance(out, Trajectory)
        # Every method keeps the demos' common length (references' or mean length).
        assert out.positions.shape == (len(demos[0]), 3)
        assert np.all(np.isfinite(out.positions))
        if out.covariances is not None:
            assert out.covariances.shape == (len(out), 3, 3)
            assert np.all(np.isfinite(out.covariances))


@pytest.mark.parametrize("name", method_names())
def test_every_registered_method_works_segmented(name: str) -> None:
    demos, new_frames = pick_place_demos(np.random.default_rng(4), 3)
    overrides = {"n_total": 4} if name == "tpgmm-augmented" else {}
    model = fwmg.Segmented(lambda: make_method(name, **overrides)).fit(demos)
    out = model.generate(new_frames)
    assert np.all(np.isfinite(out.positions)) and out.positions.shape[1] == 3
    assert out.gripper is not None and out.gripper[0] == 0.0 and out.gripper[-1] == 0.0
    assert np.any(out.gripper == 1.0)
