"""The trial's IK reachability rule: the arm cannot follow a plan when the IK stays off it.

The tolerances and the grace are ``ControlConfig``'s (``ik_position_tolerance``,
``ik_orientation_tolerance``, ``ik_grace_s``); ``envs.sim.control`` says why they are large.
"""

from __future__ import annotations

from envs.sim.control_config import ControlConfig


class ReachMonitor:
    """``ik_failed`` when the IK error stays above the tolerances for longer than the grace."""

    def __init__(self, config: ControlConfig) -> None:
        self.config = config
        self.bad_since: float | None = None

    def update(self, t: float, e_pos: float, e_rot: float) -> str | None:
        """The failure detail at time ``t`` given the IK errors, or None."""
        cfg = self.config
        if e_pos <= cfg.ik_position_tolerance and e_rot <= cfg.ik_orientation_tolerance:
            self.bad_since = None
            return None
        if self.bad_since is None:
            self.bad_since = t
        elif t - self.bad_since > cfg.ik_grace_s:
            return (
                f"the IK could not reach the plan from t = {self.bad_since:.3f} s "
                f"(error {e_pos:.3f} m, {e_rot:.3f} rad)"
            )
        return None
