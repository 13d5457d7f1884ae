"""Concurrency of demo recording: the shared IK is per thread, a failed pool start is no crash."""

from __future__ import annotations

import threading

from envs.sim.reach import shared_ik


def test_shared_ik_is_reused_within_a_thread_and_distinct_across_threads() -> None:
    mine = shared_ik()
    assert shared_ik() is mine
    theirs: list[object] = []
    worker = threading.Thread(target=lambda: theirs.append(shared_ik()))
    worker.start()
    worker.join()
    assert len(theirs) == 1
    assert theirs[0] is not mine


def test_a_pool_the_expert_could_not_start_gives_no_demos_not_a_crash(
    tmp_path, monkeypatch, capsys
) -> None:
    import envs.expert.recording
    from experiments.demos import record_demo_set

    def crash(*args: object, **kwargs: object) -> None:
        raise RuntimeError("simulated expert crash before the first demo")

    monkeypatch.setattr(envs.expert.recording, "record_dataset", crash)
    assert record_demo_set("flower_in_vase", "pool", tmp_path, 0, pool_size=3) == ()
    assert "simulated expert crash" in capsys.readouterr().err
