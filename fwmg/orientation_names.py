"""The names of the orientation rules, without the rules (``fwmg.orientation``) or scipy, so
that a command line can offer them before it loads anything heavy."""

from __future__ import annotations

ORIENTATION_RULES: tuple[str, ...] = ("paced-slerp", "slerp", "authors", "method", "learned")
"""Orientation rules of generated motions, the default (``paced-slerp``) first.

Every rule slerps from ``Â1 A1^T R_0`` to ``Â2 A2^T R_end``
(:func:`fwmg.orientation.slerp_orientations`) of a reference segment demo; they differ in the
schedule: ``slerp`` at the generated path's progress index ``d`` (the paper's), ``paced-slerp``
at the reference's rotation profile at the same progress (:func:`fwmg.orientation.rotation_profile`:
the hand turns when, along the path, the demonstrator turned, e.g. not during a straight
insertion), ``authors`` by sample index (:func:`fwmg.orientation.authors_schedule`). ``method``
keeps what the method generated (``slerp`` where it generated none). ``learned`` blends the
frames' rigid predictions of the reference's orientation at the same progress ``d`` with
relevances fitted on the demos' orientations (:class:`fwmg.LearnedOrientation`).
"""
