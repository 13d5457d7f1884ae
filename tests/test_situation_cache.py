"""The cache of sampled situation sets: the same sets as a fresh sample, reused only under the
same key, code revision and package versions, never trusted when corrupt."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import envs
import envs.moving_sets
from experiments import revision, situation_cache
from experiments.situation_cache import SampledSetKey, cache_root
from experiments.situations import situations_of
from fwmg.seeds import spawn_key

SAMPLE = envs.sample_situations  # the sampler itself, whatever a test puts in its place
TASK = "flower_in_vase"  # the quickest to sample; the cache does not look at the task's content


def _fresh(task: str, count: int, seed: int) -> list[envs.Situation]:
    """The sampler called directly, as ``situations_of`` did before the cache."""
    rng = np.random.default_rng(spawn_key(seed, task, "situations"))
    return list(SAMPLE(task, count, rng))


@pytest.fixture
def draws(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts the sampler's calls (each entry the count asked for)."""
    calls: list[int] = []
    sample = envs.sample_situations

    def counted(task: str, n: int, rng: np.random.Generator) -> list[envs.Situation]:
        calls.append(n)
        return sample(task, n, rng)

    monkeypatch.setattr(envs, "sample_situations", counted)
    return calls


def _refuse_to_sample(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(*_: object) -> None:
        raise AssertionError("sampled although the set is cached")

    monkeypatch.setattr(envs, "sample_situations", fail)
    monkeypatch.setattr(envs.moving_sets, "with_motions", fail)


def test_the_cached_set_is_the_fresh_sample_and_a_second_call_does_not_sample(
    monkeypatch: pytest.MonkeyPatch, draws: list[int]
) -> None:
    fresh = _fresh(TASK, 3, 5)
    first = situations_of(TASK, 3, 5)
    assert first == fresh and draws == [3]
    path = SampledSetKey(TASK, 3, 5, "static").path()
    assert path.is_file() and path.parent.name == revision.code_revision()
    _refuse_to_sample(monkeypatch)
    again = situations_of(TASK, 3, 5)
    assert again == fresh
    assert [s.to_dict() for s in again] == [s.to_dict() for s in fresh]


def test_the_moving_set_is_cached_and_reuses_the_static_one(
    monkeypatch: pytest.MonkeyPatch, draws: list[int]
) -> None:
    words = [int(w) for w in spawn_key(1, TASK, "motions").generate_state(2)]
    fresh = envs.moving_sets.with_motions(_fresh(TASK, 2, 1), words)
    static = situations_of(TASK, 2, 1)
    moving = situations_of(TASK, 2, 1, "moving")
    assert moving == fresh and draws == [2]  # the moving set drew no static situations again
    assert all(m.motion is not None for m in moving)
    assert [m.target_position for m in moving] == [s.target_position for s in static]
    _refuse_to_sample(monkeypatch)
    assert situations_of(TASK, 2, 1, "moving") == fresh


def test_every_part_of_the_key_names_its_own_set(draws: list[int]) -> None:
    situations_of(TASK, 2, 0)
    situations_of(TASK, 2, 1)  # another seed
    situations_of(TASK, 1, 0)  # another count: a longer set is not cut (the module docstring)
    situations_of("roller_on_holder", 1, 0)  # another task
    assert draws == [2, 2, 1, 1]
    situations_of(TASK, 2, 0)
    situations_of(TASK, 1, 0)
    assert draws == [2, 2, 1, 1]


def test_another_code_revision_or_package_version_misses(
    monkeypatch: pytest.MonkeyPatch, draws: list[int]
) -> None:
    situations_of(TASK, 1, 0)
    with monkeypatch.context() as other:
        other.setattr(revision, "code_revision", lambda: "0123456789ab")
        situations_of(TASK, 1, 0)
    assert draws == [1, 1]
    versions = {**revision.dependency_versions(), "numpy": "0.0"}
    with monkeypatch.context() as other:
        other.setattr(revision, "dependency_versions", lambda: versions)
        situations_of(TASK, 1, 0)
    assert draws == [1, 1, 1]


@pytest.mark.parametrize(
    "damage",
    [
        lambda text: text[: len(text) // 2],  # truncated
        lambda text: "\x00\xff not json",  # corrupt
        lambda text: "",
        lambda text: json.dumps([1, 2]),  # JSON, not a set
        lambda text: json.dumps({**json.loads(text), "count": 3}),  # another key
        lambda text: json.dumps({**json.loads(text), "situations": [{"task": TASK}]}),
        lambda text: json.dumps({**json.loads(text), "situations": 7}),
    ],
    ids=["truncated", "corrupt", "empty", "list", "other-key", "bad-situation", "not-a-list"],
)
def test_a_damaged_file_is_resampled_and_rewritten(
    damage, monkeypatch: pytest.MonkeyPatch, draws: list[int]
) -> None:
    fresh = situations_of(TASK, 2, 0)
    path = SampledSetKey(TASK, 2, 0, "static").path()
    good = path.read_text()
    path.write_text(damage(good))
    assert situations_of(TASK, 2, 0) == fresh and draws == [2, 2]
    assert path.read_text() == good  # rewritten
    _refuse_to_sample(monkeypatch)
    assert situations_of(TASK, 2, 0) == fresh


def test_an_unwritable_cache_only_costs_the_sampling(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, draws: list[int]
) -> None:
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    monkeypatch.setenv(situation_cache.CACHE_DIR_VARIABLE, str(blocked))
    assert situations_of(TASK, 1, 0) == situations_of(TASK, 1, 0) == _fresh(TASK, 1, 0)
    assert draws == [1, 1]


def test_an_unknown_task_fails_before_the_cache() -> None:
    with pytest.raises(envs.UnknownTaskError, match="flower_in_vase"):
        situations_of("../vase", 2, 0)
    assert not any(cache_root().rglob("*"))


def test_the_cache_folder_follows_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(situation_cache.CACHE_DIR_VARIABLE, str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "mine"
    monkeypatch.setenv(situation_cache.CACHE_DIR_VARIABLE, "")
    assert cache_root() == tmp_path / "xdg" / "fwmg"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / "fwmg"


def test_the_protocols_200_are_read_from_the_package_not_sampled_nor_cached(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _refuse_to_sample(monkeypatch)
    for count, seed in envs.SAMPLED_SETS.values():
        got = situations_of(TASK, count, seed)
        assert len(got) == count and got == envs.stored_sample(TASK, count, seed)
        assert not SampledSetKey(TASK, count, seed, "static").path().exists()
    assert envs.stored_sample(TASK, 200, 1) is None and envs.stored_sample(TASK, 199, 0) is None
