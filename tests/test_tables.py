"""Tables from result rows: success summaries with Wilson intervals, Table 1 next to the paper."""

from __future__ import annotations

import csv
import math
import random
from pathlib import Path

import numpy as np
import pytest

from experiments.tables import (
    OUTCOME_COLUMNS,
    PAPER_TABLE1,
    summarise_trials,
    table1,
    write_outcomes,
    write_success_tables,
    write_table1,
)


def trial_rows() -> list[dict[str, object]]:
    rows = []
    for m, k in (("fwmg", 14), ("tpgmm", 0), ("tpgmm-augmented", 7)):
        for i in range(20):
            ok = i < k
            rows.append(
                {
                    "task": "flower_in_vase",
                    "method": m,
                    "situation_set": "random20",
                    "situation": i,
                    "seed": 0,
                    "success": ok,
                    "reason": None if ok else ("collision_target" if i % 3 else "ik_failed"),
                    "dtw": None,
                    "wall_time_s": random.random(),
                }
            )
    return rows


def test_summary_counts_rates_intervals_and_reasons() -> None:
    s = {x.method: x for x in summarise_trials(trial_rows(), method_order=("fwmg",))}
    assert next(iter(s)) == "fwmg"
    assert (s["fwmg"].successes, s["fwmg"].trials) == (14, 20)
    assert s["fwmg"].low == pytest.approx(0.4810, abs=1e-4)
    assert s["fwmg"].high == pytest.approx(0.8545, abs=1e-4)
    assert sum(n for _, n in s["tpgmm"].reasons) == 20
    assert dict(s["tpgmm"].reasons) == {"collision_target": 13, "ik_failed": 7}
    assert s["fwmg"].dtw_mean is None


def test_summary_independent_of_row_order(tmp_path: Path) -> None:
    rows = trial_rows()
    shuffled = rows[::-1]
    write_success_tables(rows, tmp_path / "a")
    write_success_tables(shuffled, tmp_path / "b")
    for name in ("success.csv", "success.md"):
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()


def test_success_csv_and_markdown(tmp_path: Path) -> None:
    write_success_tables(trial_rows(), tmp_path)
    with (tmp_path / "success.csv").open() as fh:
        recs = list(csv.DictReader(fh))
    assert {r["method"] for r in recs} == {"fwmg", "tpgmm", "tpgmm-augmented"}
    fw = next(r for r in recs if r["method"] == "fwmg")
    assert float(fw["success_rate"]) == 0.7 and float(fw["paper_success_rate"]) == 0.7
    md = (tmp_path / "success.md").read_text()
    assert "| flower_in_vase | fwmg | 14/20 | 70% | [48%, 85%] | 0/20 | 70% |" in md


def _outcome_row(task: str, method: str, variant: str, situation: int, **extra: object) -> dict:
    ok = situation % 2 == 0
    return {
        "task": task,
        "method": method,
        "variant": variant,
        "situation_set": "sampled200",
        "situation": situation,
        "success": ok,
        "reason": None if ok else "grasp_failed",
        "stage": None if ok else "grasp",
        "plans_checked": 3,
        "plan_feasible": True,
        "wall_time_s": random.random(),
        **extra,
    }


def test_outcomes_list_every_trial_in_table_order_whatever_the_row_order(tmp_path: Path) -> None:
    rows = [
        _outcome_row("roller_on_holder", "tpgmm", "", 1),
        _outcome_row("flower_in_vase", "fwmg", "paper", 0),
        _outcome_row("flower_in_vase", "dmp", "", 10, yaw_offset_deg=90.0),
        _outcome_row("flower_in_vase", "fwmg", "", 10),
        _outcome_row("flower_in_vase", "fwmg", "", 9),
        _outcome_row("flower_in_vase", "another", "", 0),
        _outcome_row("cup_pour", "fwmg", "", 0),
    ]
    del rows[0]["plans_checked"]  # a field a row lacks is an empty cell
    expected = (
        "task,method,variant,situation,success,reason,stage,plans_checked,plan_feasible\n"
        "flower_in_vase,fwmg,,9,False,grasp_failed,grasp,3,True\n"
        "flower_in_vase,fwmg,,10,True,,,3,True\n"  # situations as numbers: 9 before 10
        "flower_in_vase,fwmg,paper,0,True,,,3,True\n"
        "flower_in_vase,another,,0,True,,,3,True\n"  # methods not in the order: by name
        "flower_in_vase,dmp,,10,True,,,3,True\n"
        "cup_pour,fwmg,,0,True,,,3,True\n"  # tasks not in the order: by name
        "roller_on_holder,tpgmm,,1,False,grasp_failed,grasp,,True\n"
    )
    for order in (rows, rows[::-1], sorted(rows, key=lambda r: r["wall_time_s"])):
        path = write_outcomes(order, tmp_path, ["flower_in_vase"], ["fwmg"])
        assert path == tmp_path / "outcomes.csv" and path.read_text() == expected
    extra = write_outcomes(
        rows, tmp_path, stem="more", columns=[*OUTCOME_COLUMNS, "yaw_offset_deg"]
    )
    lines = extra.read_text().splitlines()
    assert lines[0].endswith(",plan_feasible,yaw_offset_deg")
    assert "flower_in_vase,dmp,,10,True,,,3,True,90.0" in lines and lines[1].startswith("cup_pour")


def test_plan_variants_are_summarised_apart_and_labelled(tmp_path: Path) -> None:
    rows = trial_rows()
    nearest = [
        {**r, "variant": "nearest", "success": r["situation"] < 9, "reason": None}
        for r in rows
        if r["method"] == "fwmg"
    ]
    summaries = write_success_tables(rows + nearest, tmp_path)
    fw = {s.variant: s for s in summaries if s.method == "fwmg"}
    assert (fw[""].successes, fw["nearest"].successes) == (14, 9)
    assert (fw[""].label, fw["nearest"].label) == ("fwmg", "fwmg [nearest]")
    md = (tmp_path / "success.md").read_text()
    assert "| flower_in_vase | fwmg | 14/20 |" in md
    assert "| flower_in_vase | fwmg [nearest] | 9/20 |" in md
    with (tmp_path / "success.csv").open() as fh:
        recs = list(csv.DictReader(fh))
    assert sorted(r["variant"] for r in recs if r["method"] == "fwmg") == ["", "nearest"]


def test_table1_percentages_and_paper_numbers(tmp_path: Path) -> None:
    rows = []
    for split, vals in (("training", (0.01, 0.02, 0.04)), ("validation", (0.1, 0.2, 0.8))):
        for m, v in zip(("fwmg", "tpgmm-augmented", "tpgmm"), vals):
            for i in range(2):
                rows.append(
                    {"task": "flower_in_vase", "method": m, "split": split, "index": i, "dtw": v}
                )
    t1 = {(r.split, r.method): r for r in table1(rows)}
    assert t1[("validation", "fwmg")].jdtw == pytest.approx(0.1)
    assert t1[("validation", "fwmg")].percent_of_tpgmm == pytest.approx(0.125)
    assert t1[("training", "tpgmm-augmented")].percent_of_tpgmm == pytest.approx(0.5)
    paper = PAPER_TABLE1[("flower_in_vase", "validation", "fwmg")]
    assert t1[("validation", "fwmg")].paper == paper
    assert t1[("validation", "fwmg")].paper_percent == pytest.approx(0.0786 / 0.7062)
    write_table1(rows, tmp_path)
    md = (tmp_path / "table1.md").read_text()
    assert "0.1000 (12%)" in md and "0.0786 (11%)" in md
    assert len((tmp_path / "table1.csv").read_text().splitlines()) == 7


def _jdtw_row(method: str, split: str, index: int, dtw: float, **extra: object) -> dict:
    return {"task": "roller_on_holder", "method": method, "split": split, "index": index,
            "dtw": dtw, **extra}  # fmt: skip


def test_table1_reference_rules_and_the_mean_over_references() -> None:
    rows = [
        _jdtw_row("tpgmm", "validation", 0, 0.4),
        *(_jdtw_row("fwmg", "validation", 0, v, reference=r)
          for r, v in (("nearest", 0.02), ("first", 0.05), (0, 0.05), (1, 0.03))),
    ]  # fmt: skip
    t1 = {r.method: r for r in table1(rows)}
    assert t1["fwmg"].jdtw == pytest.approx(0.02)
    assert t1["fwmg [first]"].jdtw == pytest.approx(0.05)
    assert t1["fwmg [mean over references]"].jdtw == pytest.approx(0.04)
    assert t1["fwmg [first]"].paper is None and t1["fwmg"].paper is not None


def test_table1_over_pairs_averages_each_pair_then_bootstraps_over_pairs(tmp_path: Path) -> None:
    rows = []
    for c, (fw, tp) in enumerate(((0.02, 0.2), (0.04, 0.4), (0.03, 0.3), (0.05, 0.1))):
        for i in range(2):
            rows.append(_jdtw_row("fwmg", "validation", i, fw + 0.01 * i, reference="nearest",
                                  experiment="table1pairs", combination=c))  # fmt: skip
            for r in range(3):  # augmentation seeds average within the pair
                rows.append(_jdtw_row("tpgmm-augmented", "validation", i, 0.1 * (r + 1),
                                      experiment="table1pairs", combination=c, repeat=r))  # fmt: skip
            rows.append(_jdtw_row("tpgmm", "validation", i, tp, experiment="table1pairs",
                                  combination=c))  # fmt: skip
    t1 = {r.method: r for r in table1(rows)}
    fw = t1["fwmg"]
    assert fw.jdtw is None and fw.n_pairs == 4
    pair_means = [0.025, 0.045, 0.035, 0.055]
    assert fw.pairs is not None and fw.pairs.rate == pytest.approx(np.mean(pair_means))
    assert min(pair_means) <= fw.pairs.low < fw.pairs.rate < fw.pairs.high <= max(pair_means)
    assert t1["tpgmm-augmented"].pairs.rate == pytest.approx(0.2)
    assert fw.pairs_percent_of_tpgmm == pytest.approx(0.04 / 0.25)
    assert table1(rows) == table1(list(reversed(rows)))  # order-free, seeded bootstrap
    write_table1(rows, tmp_path)
    assert "4 pairs: mean [95% bootstrap]" in (tmp_path / "table1.md").read_text()


def test_paired_tests_pair_trials_by_situation_and_keep_variants_apart(tmp_path: Path) -> None:
    from experiments.tables import paired_tests, write_paired_table

    a = [True] * 12 + [False] * 8
    b = [True] * 5 + [False] * 7 + [True] * 2 + [False] * 6
    rows = []
    for variant in ("", "nearest"):
        for m, outcomes in (("fwmg", a), ("tpgmm-augmented", b)):
            for i, ok in enumerate(outcomes):
                rows.append({"task": "flower_in_vase", "method": m, "variant": variant,
                             "situation_set": "sampled20", "situation": i, "seed": 0,
                             "success": ok})  # fmt: skip
    rows.append({**rows[-1], "method": "tpgmm", "situation": 0})  # one situation only
    random.Random(0).shuffle(rows)
    tests = {(t["variant"], t["method_b"]): t for t in paired_tests(rows)}
    t = tests[("", "tpgmm-augmented")]
    assert (t["a_only"], t["b_only"], t["situations"]) == (7, 2, 20)
    assert (t["a_successes"], t["b_successes"]) == (12, 7)
    assert t["mcnemar_p"] == pytest.approx(2 * sum(math.comb(9, k) for k in range(3)) / 2**9)
    assert tests[("nearest", "tpgmm")]["situations"] == 1
    md = write_paired_table(rows, tmp_path).read_text()
    assert "fwmg vs tpgmm-augmented" in md and "7 / 2" in md


def _staged_rows() -> list[dict[str, object]]:
    rows = []
    for variant, stages in (
        ("", ["reach", None, None, "place"]),
        ("paper", ["reach"] * 3 + [None]),
    ):
        for i, stage in enumerate(stages):
            for method in ("fwmg", "expert"):
                rows.append(
                    {
                        "task": "roller_on_holder",
                        "method": method,
                        "situation_set": "sampled4",
                        "situation": i,
                        "seed": 0,
                        "variant": variant,
                        "success": stage is None if method == "fwmg" else True,
                        "reason": None if stage is None or method == "expert" else "ik_failed",
                        "stage": stage if method == "fwmg" else None,
                        "dtw": None,
                    }
                )
    return rows


def test_tables_break_failures_down_by_stage_and_state_their_protocol(tmp_path: Path) -> None:
    rows = _staged_rows()
    summaries = {(s.method, s.variant): s for s in write_success_tables(rows, tmp_path)}
    assert summaries[("fwmg", "")].stages == (("reach", 1), ("place", 1))
    assert summaries[("fwmg", "paper")].stages == (("reach", 3),)
    assert summaries[("expert", "")].stages == ()
    md = (tmp_path / "success.md").read_text()
    assert md.startswith("Protocol: tasks roller_on_holder; methods expert, fwmg; 4 situations")
    assert "sampled from seed 0" in md and "`shared`" in md and "`paper`" in md
    assert "first failure by stage" in md and "reach 1, place 1" in md
    with open(tmp_path / "success.csv") as f:
        records = list(csv.DictReader(f))
    assert {r["failure_stages"] for r in records} == {"reach 1, place 1", "reach 3", "-"}


def test_rules_table_pairs_each_method_under_the_two_rule_sets(tmp_path: Path) -> None:
    from experiments.rules_tables import rules_tests, write_rules_table

    records = {r["method"]: r for r in rules_tests(_staged_rows())}
    fwmg = records["fwmg"]
    assert (fwmg["situations"], fwmg["shared_successes"], fwmg["other_successes"]) == (4, 2, 1)
    assert (fwmg["rules"], fwmg["shared_only"], fwmg["other_only"]) == ("paper", 2, 1)
    assert fwmg["mcnemar_p"] == pytest.approx(1.0)
    assert records["expert"]["shared_successes"] == records["expert"]["other_successes"] == 4
    md = write_rules_table(_staged_rows(), tmp_path).read_text()
    assert md.startswith("Protocol:")
    assert "| roller_on_holder | fwmg | defaults | `paper` | 2/4 | 1/4 |" in md


def test_rules_table_pairs_the_shared_rules_with_each_other_rule_set() -> None:
    """Rows of ``release-orientation`` (and of it with another option) pair with the shared
    rows of the same options, as ``paper`` rows do."""
    from experiments.rules_tables import rules_tests

    def rows(variant: str, successes: list[bool]) -> list[dict]:
        return [
            {
                "task": "roller_on_holder",
                "method": "fwmg",
                "situation_set": "sampled200",
                "situation": i,
                "seed": 0,
                "variant": variant,
                "success": s,
            }
            for i, s in enumerate(successes)
        ]

    staged = [
        *rows("", [True, True, True, False]),
        *rows("release-orientation", [True, False, False, False]),
        *rows("paper", [False, False, False, False]),
        *rows("slerp", [True, True, False, False]),
        *rows("slerp+release-orientation", [False, True, False, False]),
    ]
    found = {(r["variant"], r["rules"]): r for r in rules_tests(staged)}
    assert set(found) == {
        ("", "release-orientation"),
        ("", "paper"),
        ("slerp", "release-orientation"),
    }
    held = found[("", "release-orientation")]
    assert (held["shared_successes"], held["other_successes"]) == (3, 1)
    assert (held["shared_only"], held["other_only"]) == (2, 0)
    assert (found[("slerp", "release-orientation")]["shared_only"]) == 1


def test_table1_states_its_pairs_and_augmentation_seeds(tmp_path: Path) -> None:
    rows = []
    for c in range(3):
        for r in range(5):
            rows.append(
                {
                    "experiment": "table1pairs",
                    "task": "flower_in_vase",
                    "method": "tpgmm-augmented",
                    "split": "validation",
                    "index": 0,
                    "combination": c,
                    "repeat": r,
                    "dtw": 0.03,
                }
            )
    write_table1(rows, tmp_path)
    md = (tmp_path / "table1.md").read_text()
    assert "3 training pairs" in md and "5 augmentation seeds per pair" in md
