"""The stage of a trial at which its first failure happened, from its reason, time and events.

Stages (:data:`STAGES`), bounded by the trial's events (``envs.sim.success.ContactHistory``):

- ``reach``: before the object is held (the approach, and the closing until the grasp);
- ``grasp``: the object was never held (``grasp_failed`` without a grasp);
- ``lift``: from the grasp until lift-off (including ``grasp_failed`` with a grasp: it slipped
  or never left the source);
- ``transport``: from lift-off until the object enters the target's opening (``place_time``);
- ``place``: from then until the release, and a final check that finds the object not placed;
- ``withdrawal``: after the release (the hand leaving, the trial's retreat, the settling).

The failure's time is that of the first offending contact, the loss of the object for
``dropped``, else the time the trial stopped.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

STAGES = ("reach", "grasp", "lift", "transport", "place", "withdrawal")
"""Stages of a trial, in order."""

FINAL_CHECK = "final check"
"""How a failure found by the final check starts its detail (``envs.sim.trial``)."""


def failure_stage(
    reason: str | None,
    time: float,
    events: Mapping[str, Any],
    contact_time: float | None = None,
    final_check: bool = False,
) -> str | None:
    """The stage (:data:`STAGES`) of a failure; None for a success (``reason`` None).

    Args:
        reason: the trial's failure reason, or None.
        time: when the trial stopped, s.
        events: the trial's events (``ContactHistory.to_dict()``: ``grasp_time``,
            ``lift_off_time``, ``place_time``, ``release_time``, ``lost_time``).
        contact_time: time of the first offending contact, if any.
        final_check: the failure was found by the final check after the settling.
    """
    if reason is None:
        return None
    grasp, lift_off = events.get("grasp_time"), events.get("lift_off_time")
    place, release = events.get("place_time"), events.get("release_time")
    if reason == "grasp_failed":
        return "grasp" if grasp is None else "lift"
    if final_check and reason == "not_placed":
        return "place"
    t = time
    if reason == "dropped" and events.get("lost_time") is not None:
        t = float(events["lost_time"])
    elif contact_time is not None:
        t = contact_time
    if grasp is None or t < grasp:
        return "reach"
    if lift_off is None or t < lift_off:
        return "lift"
    if release is not None and t >= release:
        return "withdrawal"
    if place is None or t < place:
        return "transport"
    return "place"


def row_stage(row: Mapping[str, Any]) -> str | None:
    """:func:`failure_stage` of a trial row (or ``TrialOutcome.to_dict()``)."""
    contact = row.get("contact") or {}
    return failure_stage(
        None if row.get("success") else row.get("reason"),
        float(row.get("sim_time_s") or 0.0),
        row.get("events") or {},
        contact.get("time"),
        str(row.get("detail") or "").startswith(FINAL_CHECK),
    )
