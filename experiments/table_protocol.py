"""The protocol paragraph every results table opens with: what was run, on what, under which
rules, so that a table read alone says how it was made.

:func:`rows_protocol` tells it from trial rows (training demos where the caller knows them);
the J_DTW table's is :func:`table1_protocol`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from experiments.plan_options import PlanOptions
from experiments.results import Row

RULES_TEXT = {
    "shared": "`shared` (one reference demo per candidate for positions and orientations, the "
    "source frame turned to the object's grasp sides, an insertion's orientation held from the "
    "demos' entry into the target, the generated withdrawal, the one plan "
    "check: the "
    "trial's own IK rule and clearance along the whole plan)",
    "release-orientation": "`release-orientation` (the `shared` rules with the orientations "
    "keyed on the demos' release, not held from their entry into the target)",
    "paper": "`paper` (one reference per segment, orientations from the transport reference, "
    "the source yaw as given, a fixed 8 cm retreat along the tool axis, an IK-only check)",
}
"""What each plan rule set is, in a sentence (``experiments.plan_rules``)."""


def variant_text(variant: str) -> str:
    """A plan variant (``PlanOptions.variant``) in words."""
    try:
        o = PlanOptions.from_variant(variant)
    except ValueError:
        return f"`{variant}`"
    return (
        f"{RULES_TEXT[o.rules]}, reference rule `{o.reference}`, orientation `{o.orientation}`, "
        f"replan `{o.replan}`"
    )


def _situations_text(rows: Sequence[Row]) -> str:
    sets: dict[tuple[str, int], set[int]] = {}
    for r in rows:
        sets.setdefault((str(r.get("situation_set")), int(r.get("seed", 0))), set()).add(
            int(r.get("situation", 0))
        )
    parts = []
    for (label, seed), idx in sorted(sets.items()):
        if label.startswith("sampled"):
            parts.append(
                f"{len(idx)} situations sampled from seed {seed} (`{label}`, those run: "
                f"indices {_ranges(idx)})"
            )
        else:
            parts.append(f"{len(idx)} situations of the set `{label}` (run seed {seed})")
    return "; ".join(parts) or "none"


def _ranges(indices: set[int]) -> str:
    """``{0, 1, 2, 5}`` -> ``"0-2, 5"``."""
    out: list[str] = []
    run: list[int] = []
    for i in sorted(indices):
        if run and i != run[-1] + 1:
            out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
            run = []
        run.append(i)
    if run:
        out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
    return ", ".join(out)


def rows_protocol(
    rows: Iterable[Row],
    demos: Mapping[str, Sequence[str]] | None = None,
    variants_text: Mapping[str, str] | None = None,
) -> str:
    """The protocol of a success table of ``rows``: tasks and methods, training demos (file
    names per task, when ``demos`` gives them), situations and their seed, plan rules (those
    of a variant that ``variants_text`` describes in its words, e.g. a relabelled earlier
    revision's rules)."""
    rows = list(rows)
    tasks = sorted({str(r["task"]) for r in rows})
    methods = sorted({str(r["method"]) for r in rows})
    variants = sorted({str(r.get("variant", "")) for r in rows})
    lines = [
        f"Protocol: tasks {', '.join(tasks) or '-'}; methods {', '.join(methods) or '-'}; "
        f"{_situations_text(rows)}; one trial per method and situation.",
    ]
    if demos:
        for task, files in sorted(demos.items()):
            names = ", ".join(f"`{f}`" for f in files)
            lines.append(f"Training demos ({task}): {len(files)}, {names}.")
    else:
        lines.append("Training demos: the protocol's 2 per task (recorded by the scripted expert).")
    if "tpgmm-augmented" in methods:
        lines.append(
            "Augmented TP-GMM: augmented to 9 demos per segment with one augmentation seed "
            "derived from the run's seed, the task and the segment."
        )
    if "expert" in methods:
        lines.append(
            "`expert`: the scripted expert re-planned in each situation (the ceiling, not a "
            "learner)."
        )
    for v in variants:
        tag = f"rows marked `[{v}]`" if v else "rows without a mark"
        text = (variants_text or {}).get(v) or f"{variant_text(v)}."
        lines.append(f"Plan rules of {tag}: {text}")
    lines.append(
        "First failure by stage: reach, grasp, lift, transport, place, withdrawal "
        "(`envs.sim.failure_stage`)."
    )
    return "\n".join(lines)


def table1_protocol(rows: Iterable[Row]) -> str:
    """The protocol of Table 1 (J_DTW rows of ``fwmg paper``'s analysis): the protocol pair,
    the training pairs and the augmentation seeds of each, the validation demos."""
    rows = list(rows)
    pairs = [r for r in rows if r.get("experiment") == "table1pairs"]
    n_pairs = len({r.get("combination") for r in pairs})
    aug = [r for r in pairs if r.get("method") == "tpgmm-augmented"]
    seeds_per_pair = len({r.get("repeat") for r in aug})
    single_aug = [
        r for r in rows if r.get("experiment") == "table1" and r.get("method") == "tpgmm-augmented"
    ]
    seeds_single = len({r.get("repeat", 0) for r in single_aug}) if single_aug else 0
    return (
        "Protocol: J_DTW on the transport-and-place segment (no plan is executed, so no plan "
        "rules apply). Protocol pair: the 2 training demos of the protocol, training error "
        "leave-one-out, validation error on the 4 validation demos"
        + (f"; augmented TP-GMM with {seeds_single} augmentation seed(s)" if seeds_single else "")
        + f". Pairs: {n_pairs} training pairs from the demo pool (nearest the protocol's frame "
        "distance), each validated on the same validation demos"
        + (f"; augmented TP-GMM with {seeds_per_pair} augmentation seeds per pair" if aug else "")
        + " (mean over them first), 95% bootstrap over pairs."
    )
