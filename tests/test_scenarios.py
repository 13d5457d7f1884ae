"""The moving-target table pairs each moving run with the same method's static run, situation
by situation."""

from __future__ import annotations

from pathlib import Path

from experiments.scenarios import scenario_comparison, write_scenario_table
from experiments.stats import mcnemar_exact


def _rows(method: str, variant: str, successes: list[bool], offset: int = 0) -> list[dict]:
    return [
        {"task": "t", "method": method, "variant": variant, "situation": i + offset, "success": s}
        for i, s in enumerate(successes)
    ]


def test_moving_runs_are_paired_with_the_static_run_by_situation(tmp_path: Path) -> None:
    static = _rows("fwmg", "", [True, True, False, True, False, True])
    static += _rows("tpgmm", "", [False, True, True, True, True, True])
    online = _rows("fwmg", "online", [True, False, False, True, True, True])
    open_loop = _rows("fwmg", "", [False, False, False, False, False, True])
    # A method whose run has one situation fewer: only the common ones are paired.
    other = _rows("tpgmm", "online", [True, True, True, True, True], offset=1)
    records = scenario_comparison(static, [*online, *open_loop, *other])
    by = {(r["method"], r["replan"]): r for r in records}
    assert [(r["method"], r["replan"]) for r in records] == [
        ("fwmg", "online"),
        ("fwmg", "none"),
        ("tpgmm", "online"),
    ]
    r = by[("fwmg", "online")]
    assert (r["moving_successes"], r["static_successes"], r["situations"]) == (4, 4, 6)
    assert (r["moving_only"], r["static_only"], r["difference_points"]) == (1, 1, 0.0)
    r = by[("fwmg", "none")]
    expected = mcnemar_exact([s["success"] for s in open_loop], [s["success"] for s in static[:6]])
    assert r["mcnemar_p"] == expected.p_value and r["difference_points"] == -50.0
    r = by[("tpgmm", "online")]  # against its own static run, on the 5 common situations
    assert (r["situations"], r["moving_successes"], r["static_successes"]) == (5, 5, 5)
    md = write_scenario_table(static, [*online, *open_loop], tmp_path).read_text()
    assert "tpgmm" not in md  # no moving run of it here
    assert "| t | fwmg | online | 4/6 (67%" in md and (tmp_path / "scenarios.csv").is_file()
