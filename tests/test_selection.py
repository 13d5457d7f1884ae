"""Parameters chosen on training demos only: folds, brute-force agreement, isolation from
validation data, determinism, explicit parameters, persistence."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fwmg
from fwmg import (
    TPGMM,
    Demonstration,
    FitError,
    Selection,
    TPGMMTuning,
    dtw_distance,
    make_method,
    method_settings,
)
from fwmg.selection import CRITERION, fold_indices, select_parameters
from fwmg.synthetic import make_synthetic_demos

SMALL = TPGMMTuning(reg=(1e-2, 1e-4, 1e-6), n_components=(3, 5, 7))


@pytest.fixture
def demos() -> list[Demonstration]:
    return make_synthetic_demos(6, np.random.default_rng(3), n_points=80)


def test_folds_are_leave_one_out_up_to_max_folds_then_round_robin() -> None:
    assert [f.tolist() for f in fold_indices(2)] == [[0], [1]]
    assert [f.tolist() for f in fold_indices(3)] == [[0], [1], [2]]
    assert [f.tolist() for f in fold_indices(7, 3)] == [[0, 3, 6], [1, 4], [2, 5]]
    assert [f.tolist() for f in fold_indices(4, 4)] == [[0], [1], [2], [3]]


def test_one_demo_cannot_be_cross_validated(demos: list[Demonstration]) -> None:
    with pytest.raises(FitError, match="at least 2 training demonstrations"):
        fold_indices(1)
    with pytest.raises(FitError, match="at least 2 training demonstrations"):
        TPGMM(n_components="auto", reg="auto").fit(demos[:1])
    with pytest.raises(FitError, match="max_folds must be >= 2"):
        fold_indices(4, 1)


def _brute_force(demos: list[Demonstration], K: int, reg: float, max_folds: int) -> float:
    """The criterion written out: mean J_DTW of each held-out demo, model fitted on the rest."""
    n = min(len(demos), max_folds)
    errors = []
    for f in range(n):
        held = [d for i, d in enumerate(demos) if i % n == f]
        train = [d for i, d in enumerate(demos) if i % n != f]
        model = TPGMM(n_components=K, reg=reg, tol=SMALL.tol, orientation=None).fit(train)
        errors += [dtw_distance(d.positions, model.generate(d.frames).positions) for d in held]
    return float(np.mean(errors))


@pytest.mark.parametrize("n_train", [2, 5])
def test_choice_matches_brute_force_evaluation_of_the_criterion(
    demos: list[Demonstration], n_train: int
) -> None:
    train = demos[:n_train]
    model = TPGMM(n_components="auto", reg="auto", tuning=SMALL).fit(train)
    selection = model.selection
    assert selection is not None and selection.criterion == CRITERION
    assert selection.n_folds == min(n_train, SMALL.max_folds) and selection.n_demos == n_train
    expected = {
        (K, reg): _brute_force(train, K, reg, SMALL.max_folds)
        for K in SMALL.n_components
        for reg in SMALL.reg
    }
    got = {
        (int(c["n_components"]), float(c["reg"])): s
        for c, s in zip(selection.candidates, selection.scores)
    }
    assert got.keys() == expected.keys()
    np.testing.assert_allclose([got[k] for k in expected], list(expected.values()), rtol=1e-12)
    best = min(expected, key=lambda k: expected[k])
    assert (model.fitted_n_components, model.fitted_reg) == best
    assert dict(selection.chosen) == {"n_components": best[0], "reg": best[1]}
    # The final model is fitted on all the demos with the choice, at the model's own tolerance.
    reference = TPGMM(n_components=best[0], reg=best[1]).fit(train)
    np.testing.assert_array_equal(model.means, reference.means)


def test_selection_sees_only_the_training_demos(demos: list[Demonstration]) -> None:
    train = demos[:2]
    a = TPGMM(n_components="auto", reg="auto", tuning=SMALL).fit(train)
    # Whatever else exists (other "validation" demos, a different pool), the choice and the
    # model are the same: they are a function of the training demos only.
    rng = np.random.default_rng(99)
    _other_validation = make_synthetic_demos(4, rng, n_points=80)
    b = TPGMM(n_components="auto", reg="auto", tuning=SMALL).fit(list(train))
    assert a.selection == b.selection
    np.testing.assert_array_equal(a.means, b.means)
    # Changing a training demo does change the scores (the criterion does read them).
    c = TPGMM(n_components="auto", reg="auto", tuning=SMALL).fit([train[0], demos[2]])
    assert c.selection is not None and a.selection is not None
    assert c.selection.scores != a.selection.scores


def test_augmented_selection_is_made_on_its_own_training_set(demos: list[Demonstration]) -> None:
    train = demos[:2]

    def fit(seed: int) -> fwmg.AugmentedTPGMM:
        model = fwmg.AugmentedTPGMM(
            n_total=5, n_components="auto", reg="auto", tuning=SMALL, seed=seed
        )
        return model.fit(train)

    a, b, c = fit(0), fit(0), fit(1)
    assert a.selection is not None and a.selection == b.selection
    assert a.selection.n_demos == 5 and a.selection.n_folds == 3
    # The candidates were scored on exactly the augmented set (2 demos + 3 generated).
    tpgmm = a.tpgmm
    assert isinstance(tpgmm, TPGMM)
    redo = TPGMM(n_components="auto", reg="auto", tuning=SMALL).select(train + a.synthetic_demos)
    assert redo == a.selection
    assert c.selection is not None and c.selection.scores != a.selection.scores
    assert a.settings() == {**tpgmm.settings(), "n_total": 5}


def test_explicit_parameters_bypass_tuning(
    demos: list[Demonstration], monkeypatch: pytest.MonkeyPatch
) -> None:
    def fail(*args: object, **kwargs: object) -> None:
        raise AssertionError("tuning ran for explicit parameters")

    monkeypatch.setattr(fwmg.baselines.tpgmm_settings, "select_parameters", fail)
    model = make_method("tpgmm", n_components=6, reg=1e-6).fit(demos[:2])
    assert isinstance(model, TPGMM)
    assert model.selection is None
    assert model.settings() == {"n_components": 6, "reg": 1e-6, "tuning": "fixed"}
    aug = make_method("tpgmm-augmented", n_components=6, reg=1e-6, n_total=3).fit(demos[:2])
    assert aug.selection is None  # type: ignore[attr-defined]
    # One auto parameter tunes only that one; the other stays as given.
    monkeypatch.undo()
    half = TPGMM(n_components=4, reg="auto", tuning=SMALL).fit(demos[:2])
    assert half.selection is not None
    assert {int(c["n_components"]) for c in half.selection.candidates} == {4}
    assert half.fitted_n_components == 4


def test_registry_defaults_are_auto_and_the_class_keeps_the_papers() -> None:
    assert fwmg.get_method_spec("tpgmm").defaults == {"n_components": "auto", "reg": "auto"}
    assert fwmg.get_method_spec("tpgmm-augmented").defaults["reg"] == "auto"
    paper = TPGMM()
    assert (paper.n_components, paper.reg) == (6, 1e-6)


def test_tuning_is_deterministic(demos: list[Demonstration]) -> None:
    a = make_method("tpgmm").fit(demos[:3])
    b = make_method("tpgmm").fit(demos[:3])
    assert a.selection == b.selection  # type: ignore[attr-defined]
    np.testing.assert_array_equal(a.means, b.means)  # type: ignore[attr-defined]
    assert method_settings(a)["tuning"] == CRITERION


def test_unfittable_candidates_score_inf_and_all_unfittable_raises(
    demos: list[Demonstration],
) -> None:
    short = [Demonstration(d.positions[:6], d.frames) for d in demos[:2]]
    model = TPGMM(n_components="auto", reg=1e-3, tuning=TPGMMTuning(n_components=(3, 12))).fit(
        short
    )
    assert model.selection is not None
    assert np.isfinite(model.selection.scores[0]) and model.selection.scores[1] == np.inf
    assert model.fitted_n_components == 3
    with pytest.raises(FitError, match="none of the 1 candidates"):
        TPGMM(n_components="auto", reg=1e-3, tuning=TPGMMTuning(n_components=(12,))).fit(short)
    with pytest.raises(FitError, match="grid is empty"):
        select_parameters(lambda p: TPGMM(), demos, [])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_components": "many"}, "positive integer or 'auto'"),
        ({"reg": "auto-ish"}, "finite positive number or 'auto'"),
        ({"reg": -1.0}, "finite positive number or 'auto'"),
        ({"tuning": {"reg": (1e-3,)}}, "must be a fwmg.TPGMMTuning"),
    ],
)
def test_bad_parameters_are_rejected(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(FitError, match=match):
        TPGMM(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reg": ()}, "reg grid"),
        ({"reg": (0.0,)}, "reg grid"),
        ({"n_components": (0,)}, "n_components grid"),
        ({"max_folds": 1}, "max_folds"),
        ({"tol": -1.0}, "tol"),
    ],
)
def test_bad_tuning_is_rejected(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(FitError, match=match):
        TPGMMTuning(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_tuned_model_is_saved_and_loaded_with_its_selection(
    demos: list[Demonstration], tmp_path: Path, suffix: str
) -> None:
    model = TPGMM(n_components="auto", reg="auto", tuning=SMALL).fit(demos[:2])
    path = tmp_path / f"tpgmm{suffix}"
    model.save(path)
    loaded = TPGMM.load(path)
    assert loaded.selection == model.selection
    assert loaded.settings() == model.settings()
    assert loaded.tuning == model.tuning and loaded.n_components == "auto"
    frames = demos[4].frames
    np.testing.assert_array_equal(
        loaded.generate(frames).positions, model.generate(frames).positions
    )
    fixed = TPGMM(n_components=6, reg=1e-6).fit(demos[:2])
    fixed.save(tmp_path / f"fixed{suffix}")
    assert TPGMM.load(tmp_path / f"fixed{suffix}").selection is None


def test_selection_round_trips_through_json_with_inf_scores() -> None:
    selection = Selection(
        criterion=CRITERION,
        chosen={"n_components": 3, "reg": 1e-3},
        candidates=({"n_components": 3, "reg": 1e-3}, {"n_components": 12, "reg": 1e-3}),
        scores=(0.01, float("inf")),
        n_folds=2,
        n_demos=2,
    )
    data = selection.to_dict()
    assert data["scores"] == [0.01, None]
    assert Selection.from_dict(data) == selection


def test_loading_something_else_raises(tmp_path: Path, demos: list[Demonstration]) -> None:
    generator = fwmg.FrameWeightedGenerator().fit(demos[:2])
    generator.save(tmp_path / "fw.npz")
    with pytest.raises(fwmg.ModelFileError, match="not a fwmg-tpgmm file"):
        TPGMM.load(tmp_path / "fw.npz")
