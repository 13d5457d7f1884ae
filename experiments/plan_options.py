"""How a fitted method's output becomes the plan a trial executes: the two rules and their names.

- **Orientation** (:data:`fwmg.ORIENTATION_RULES`, the rules themselves in
  ``fwmg.orientation``): ``paced-slerp`` (default), the paper's slerp between the mapped grasp
  orientation and the target-aligned one, paced by the reference demo's own rotation profile;
  ``slerp``, the paper's rule verbatim, linear in the progress index; ``authors``, the authors'
  released code (hold the start orientation over the first 40 % of the samples, slerp over
  40-60 %, hold the end one); ``method``, what the method itself generates (``slerp`` where it
  gives none); ``learned``, a ``fwmg.LearnedOrientation`` per segment fitted on the training
  demos' orientations (the frames' rigid predictions blended on SO(3), ``docs/multi_frame.md``).
- **Reference** (:data:`REFERENCE_RULES`), the same for every method: a method's candidate
  plans (``experiments.plan_choice.plan_candidates``) are what may vary in its executed plan
  without changing its positions: the reference demo per segment for the frame-weighted family
  (which transforms one), the demo the orientations come from for every other method (TP-GMM,
  augmented TP-GMM, DMP, plugged-in methods), nearest first. ``feasible`` (default) executes
  the first candidate that the robot's own IK can follow (``envs.check_ik``: the trial's IK
  over the plan, no physics, no contacts), and the nearest when none can; ``nearest`` executes
  the nearest candidate unchecked; ``first`` the one whose references are all demo 0, unchecked
  (what the authors' code does).

- **Re-generation** (:data:`REPLAN_RULES`): ``none`` (default) executes the chosen plan open
  loop; ``online`` re-generates it during the transport from the target frame observed in the
  simulation (``envs.sim.replanning``, at :data:`REPLAN_RATE_HZ`), with the same candidate (reference
  demos) and orientation rule; every method can be replanned (full re-generation).

- **Plan rules** (:data:`PLAN_RULES`, ``experiments.plan_rules``): ``shared`` (default): a
  candidate is one reference demo for every segment (positions and orientations from it) and
  one turn of the source frame to another grasp side of the object (the task's
  ``GRASP_YAW_STEP``, 22.5 degrees, the expert's), nearest the reference demo's yaw first; the plan goes on with the generated withdrawal after the
  release; ``feasible`` checks candidates with the one plan check of the expert and every
  method (``envs.sim.plan_check``: IK at 8 mm and clearance along the whole plan); in a task
  whose place is an insertion (``envs.registry.TaskSpec.place_holds_orientation``) the
  orientations come from each demo held from its place event on (the object's entry into the
  target), not from what the arm recorded while the contact pushed it.
  ``release-orientation``: the shared rules without that hold. ``paper``: the
  rules before them: candidates of one reference per segment with the transport reference's
  orientations, the situation's source frame as given, the plan ending at the release, the
  trial's fixed 8 cm retreat along the tool axis, and ``feasible`` by the IK alone.

A trial records the non-default rules as its ``variant``: ``"+"``-joined, ``""`` for the
defaults (e.g. ``"slerp"``, ``"nearest"``, ``"slerp+nearest"``, ``"online"``, ``"paper"``).
"""

from __future__ import annotations

from dataclasses import dataclass

from fwmg.orientation_names import ORIENTATION_RULES

REFERENCE_RULES = ("feasible", "nearest", "first")
"""Reference-demo rules of plans, the default first."""

REPLAN_RULES = ("none", "online")
"""Re-generation rules of plans, the default first."""

PLAN_RULES = ("shared", "release-orientation", "paper")
"""Rule sets of candidates, checks and withdrawal (``experiments.plan_rules``), the default
first."""

SHARED_RULES = ("shared", "release-orientation")
"""The rule sets with the shared candidates, check and withdrawal: ``release-orientation`` is
``shared`` without the entry hold (the orientations keyed on the demos' release, as the shared
rules were before it)."""

REPLAN_RATE_HZ = 50.0
"""Rate of the ``online`` rule's re-generation, Hz (``envs.sim.replanning`` allows 20-100)."""

SCENARIOS = ("static", "moving")
"""Scenarios of the trials (``experiments.situations``): the target stays where it is, or the
left arm moves it during the transport (``envs.target_motion``); the ``online`` re-generation
is their default for ``moving``."""

DEFAULT_ORIENTATION = ORIENTATION_RULES[0]
DEFAULT_REFERENCE = REFERENCE_RULES[0]
DEFAULT_REPLAN = REPLAN_RULES[0]
DEFAULT_PLAN_RULES = PLAN_RULES[0]


@dataclass(frozen=True)
class PlanOptions:
    """The rules that turn a method's output into an executed plan (see the module docstring).

    Raises:
        ValueError: an unknown rule (the message lists the valid ones).
    """

    orientation: str = DEFAULT_ORIENTATION
    reference: str = DEFAULT_REFERENCE
    replan: str = DEFAULT_REPLAN
    rules: str = DEFAULT_PLAN_RULES

    def __post_init__(self) -> None:
        for kind, value, valid in (
            ("orientation", self.orientation, ORIENTATION_RULES),
            ("reference", self.reference, REFERENCE_RULES),
            ("replan", self.replan, REPLAN_RULES),
            ("plan", self.rules, PLAN_RULES),
        ):
            if value not in valid:
                raise ValueError(f"unknown {kind} rule {value!r}; valid rules: {', '.join(valid)}.")

    @property
    def variant(self) -> str:
        """The trial ``variant``: the non-default rules, ``"+"``-joined (``""`` for defaults)."""
        parts = [self.orientation] if self.orientation != DEFAULT_ORIENTATION else []
        if self.reference != DEFAULT_REFERENCE:
            parts.append(self.reference)
        if self.replan != DEFAULT_REPLAN:
            parts.append(self.replan)
        if self.rules != DEFAULT_PLAN_RULES:
            parts.append(self.rules)
        return "+".join(parts)

    @classmethod
    def from_variant(cls, variant: str) -> PlanOptions:
        """The options a trial ``variant`` names (the inverse of :attr:`variant`)."""
        fields = {}
        for part in filter(None, variant.split("+")):
            if part in ORIENTATION_RULES:
                fields["orientation"] = part
            elif part in REFERENCE_RULES:
                fields["reference"] = part
            elif part in REPLAN_RULES:
                fields["replan"] = part
            elif part in PLAN_RULES:
                fields["rules"] = part
            else:
                valid = ", ".join(
                    (*ORIENTATION_RULES, *REFERENCE_RULES, *REPLAN_RULES, *PLAN_RULES)
                )
                raise ValueError(
                    f"unknown plan rule {part!r} in variant {variant!r}; valid rules: {valid}."
                )
        return cls(**fields)
