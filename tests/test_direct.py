"""fwmg-direct: the whole demo with its K frames, gripper from the reference; plan wiring."""

from __future__ import annotations

import numpy as np

import fwmg
from experiments.plan_options import ORIENTATION_RULES, PlanOptions
from fwmg import Demonstration
from fwmg.direct import DirectGenerator
from fwmg.synthetic import make_synthetic_frame_demos


def _with_gripper(demo: Demonstration) -> Demonstration:
    n = len(demo.positions)
    gripper = np.zeros(n)
    gripper[n // 3 : 2 * n // 3] = 1.0
    return Demonstration(
        positions=demo.positions,
        frames=demo.frames,
        orientations=demo.orientations,
        gripper=gripper,
        time=np.linspace(0.0, 5.0, n),
    )


def test_direct_generator_follows_the_reference_gripper() -> None:
    demos = [
        _with_gripper(d) for d in make_synthetic_frame_demos(4, np.random.default_rng(0), 3, 60)
    ]
    model = fwmg.make_method("fwmg-direct").fit(demos[:2])
    assert isinstance(model, DirectGenerator) and model.n_frames == 3
    frames = demos[3].frames
    candidates = model.reference_candidates(frames)
    assert sorted(c[0] for c in candidates) == [0, 1]
    for (ref,) in candidates:
        a = model.generate(frames, references=[ref])
        b = model.generate(frames, reference=ref)
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.gripper, demos[ref].gripper)  # type: ignore[arg-type]
        assert a.orientations is not None


def test_learned_is_an_orientation_rule() -> None:
    assert "learned" in ORIENTATION_RULES
    options = PlanOptions(orientation="learned", reference="nearest")
    assert PlanOptions.from_variant(options.variant) == options
