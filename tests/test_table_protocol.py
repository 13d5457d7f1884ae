"""The protocol paragraph of a success table: it says what ran, on which situations and under
which plan rules, from the rows alone."""

from __future__ import annotations

from experiments.table_protocol import RULES_TEXT, rows_protocol, variant_text


def _row(method: str, situation: int, variant: str = "", task: str = "flower_in_vase") -> dict:
    return {
        "task": task,
        "method": method,
        "variant": variant,
        "situation_set": "sampled200",
        "seed": 0,
        "situation": situation,
    }


def test_the_protocol_names_tasks_methods_situations_demos_and_each_variants_rules() -> None:
    rows = [_row("fwmg", i) for i in (0, 1, 2, 5)] + [_row("tpgmm-augmented", 0, "paper")]
    text = rows_protocol(rows, {"flower_in_vase": ["a.npz", "b.npz"]})
    lines = text.splitlines()
    assert lines[0].startswith("Protocol: tasks flower_in_vase; methods fwmg, tpgmm-augmented;")
    assert "4 situations sampled from seed 0 (`sampled200`, those run: indices 0-2, 5)" in lines[0]
    assert "Training demos (flower_in_vase): 2, `a.npz`, `b.npz`." in lines
    assert any(line.startswith("Augmented TP-GMM: augmented to 9 demos") for line in lines)
    assert f"Plan rules of rows without a mark: {variant_text('')}." in lines
    assert f"Plan rules of rows marked `[paper]`: {variant_text('paper')}." in lines
    assert RULES_TEXT["paper"] in variant_text("paper") and "`expert`" not in text


def test_a_variant_that_is_no_plan_option_takes_the_callers_words_once() -> None:
    rows = [_row("fwmg", 0), _row("fwmg", 0, "quarter-turns"), _row("expert", 3)]
    plain = rows_protocol(rows)
    assert "Plan rules of rows marked `[quarter-turns]`: `quarter-turns`." in plain
    words = "the rules of an earlier revision."
    text = rows_protocol(rows, variants_text={"quarter-turns": words})
    assert text.count("[quarter-turns]") == 1
    assert f"Plan rules of rows marked `[quarter-turns]`: {words}" in text.splitlines()
    assert "the scripted expert re-planned in each situation" in text
