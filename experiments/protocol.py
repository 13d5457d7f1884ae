"""Compatibility re-export of the protocol's parts, which live in their own modules:

- :mod:`experiments.demos`: recording and loading the protocol's demos;
- :mod:`experiments.segments`: the reach and transport segments;
- :mod:`experiments.situations`: situation sets and their frames;
- :mod:`experiments.motion`: method wiring, fitting per segment, J_DTW;
- :mod:`experiments.orientations`: the plan's orientation rules;
- :mod:`experiments.plan_choice`: plan candidates and the choice among them;
- :mod:`experiments.trial_pipeline`: the simulated trials' pipeline and specs.

New code imports from those modules.
"""

from experiments.demos import (
    DEMO_SETS,
    MIN_POINT_DISTANCE,
    ProtocolDemos,
    dataset_files,
    load_demonstration,
    load_demonstrations,
    record_demo_set,
    record_protocol_demos,
)
from experiments.motion import (
    PAPER_METHODS,
    SEEDED_METHODS,
    WHOLE_DEMO_METHODS,
    FittedMotion,
    fit_segment_model,
    fit_segmented,
    fit_transport,
    generate_transport,
    jdtw,
    make_method,
    segment_factories,
)
from experiments.orientations import (
    orientation_reference_order,
    with_orientations,
)
from experiments.plan_choice import (
    ChosenPlan,
    PlanCandidate,
    PlanCheck,
    choose_plan,
    generate_motion,
    plan_candidates,
    release_dwell,
    with_release_dwell,
)
from experiments.plan_rules import ik_check
from experiments.segments import (
    SEGMENT_FRAMES,
    TRANSPORT,
    segment_slices,
    segments,
    transport_part,
    transport_segment,
)
from experiments.situations import (
    SITUATION_SETS,
    SimSituationSampler,
    situation_frames,
    situation_from_dict,
    situations_of,
    start_frame,
)
from experiments.trial_pipeline import TRIAL_FIELDS, SimPipeline, choose_spec_plan, trial_specs

__all__ = [
    "DEMO_SETS",
    "MIN_POINT_DISTANCE",
    "PAPER_METHODS",
    "SEEDED_METHODS",
    "SEGMENT_FRAMES",
    "SITUATION_SETS",
    "TRANSPORT",
    "TRIAL_FIELDS",
    "WHOLE_DEMO_METHODS",
    "ChosenPlan",
    "FittedMotion",
    "PlanCandidate",
    "PlanCheck",
    "ProtocolDemos",
    "SimPipeline",
    "SimSituationSampler",
    "choose_plan",
    "choose_spec_plan",
    "dataset_files",
    "fit_segment_model",
    "fit_segmented",
    "fit_transport",
    "generate_motion",
    "generate_transport",
    "ik_check",
    "jdtw",
    "load_demonstration",
    "load_demonstrations",
    "make_method",
    "orientation_reference_order",
    "plan_candidates",
    "record_demo_set",
    "record_protocol_demos",
    "release_dwell",
    "segment_factories",
    "segment_slices",
    "segments",
    "situation_frames",
    "situation_from_dict",
    "situations_of",
    "start_frame",
    "transport_part",
    "transport_segment",
    "trial_specs",
    "with_orientations",
    "with_release_dwell",
]
