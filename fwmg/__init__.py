"""fwmg: frame-weighted motion generation, learning skills from few demonstrations.

Pure numpy/scipy: nothing in this package imports MuJoCo. The names below are imported on first
use (PEP 562), so ``import fwmg`` costs no more than numpy, a command line that only parses
its arguments never loads scipy.optimize or numba, and listing the methods
(:func:`method_names`, :func:`get_method_spec`) loads neither numpy nor scipy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fwmg.lazy_names import lazy_names

EXPORTS: dict[str, tuple[str, ...]] = {
    "fwmg.baselines.ablations": ("FixedF2Generator", "LinearF2Generator", "SwitchF2Generator"),
    "fwmg.baselines.augment": ("AugmentedTPGMM", "SituationSampler", "perturbation_sampler"),
    "fwmg.baselines.dmp": ("DMPMethod",),
    "fwmg.baselines.tpgmm": ("TPGMM", "EMDiagnostics", "TPGMMTuning"),
    "fwmg.demo_file": ("SCHEMA_VERSION", "DemoRecord", "load_demo", "load_demos", "save_demo"),
    "fwmg.dtw": ("DTWResult", "dtw_distance", "dtw_distance_and_gradient", "dtw_path"),
    "fwmg.errors": (
        "DemoFileError",
        "FitError",
        "FwmgError",
        "InvalidDemonstrationError",
        "InvalidFrameError",
        "InvalidTrajectoryError",
        "MethodImportError",
        "ModelFileError",
        "NotFittedError",
        "SingleDemoWarning",
        "UnknownMethodError",
    ),
    "fwmg.fit": ("PairwiseObjective", "fit_on_grid", "fit_relevance_weights"),
    "fwmg.fit_diagnostics": ("FitDiagnostics",),
    "fwmg.frames": ("Frame",),
    "fwmg.framogen": ("FramogenDemos", "load_framogen_demo", "load_framogen_flower"),
    "fwmg.generator": ("FrameWeightedGenerator",),
    "fwmg.method_plugins": (
        "PLUGIN_GROUP",
        "MethodOrigin",
        "get_method_spec",
        "load_method_path",
        "make_method",
        "method_names",
        "method_origin",
    ),
    "fwmg.method_protocol": ("Method", "ReferenceMethod", "method_settings"),
    "fwmg.method_registry": ("METHODS", "MethodSpec", "register_method"),
    "fwmg.orientation": (
        "ORIENTATION_MODES",
        "OrientationMode",
        "OrientationRule",
        "blended_orientations",
        "frame_weighted_orientations",
        "orientation_rule",
        "slerp_orientations",
    ),
    "fwmg.orientation_fit": ("LearnedOrientation", "aligned_orientation_error"),
    "fwmg.orientation_names": ("ORIENTATION_RULES",),
    "fwmg.preprocess": ("drop_close_points", "resample_arc_length"),
    "fwmg.progress": ("progress_index",),
    "fwmg.reference": ("REFERENCE_RULES", "check_reference_rule", "situation_distance"),
    "fwmg.relevance": ("basis_centres", "frame_relevances", "progress_grid", "rbf_basis"),
    "fwmg.segmentation": ("Segmented", "gripper_events", "split_at_gripper_events"),
    "fwmg.selection": ("Selection", "cross_validation_scores", "select_parameters"),
    "fwmg.synthetic": ("make_synthetic_demos", "make_synthetic_frame_demos", "synthetic_f2"),
    "fwmg.trajectory": (
        "GRIPPER_CLOSED_THRESHOLD",
        "Demonstration",
        "Trajectory",
        "gripper_closed",
    ),
    "fwmg.transform": (
        "SituationChange",
        "situation_change",
        "situation_changes",
        "transform_trajectory",
        "transform_trajectory_frames",
    ),
}
"""The public names, by the module that defines them (the imports under TYPE_CHECKING repeat
them for type checkers; a test keeps the two equal)."""

__getattr__, __dir__ = lazy_names("fwmg", EXPORTS, globals())


if TYPE_CHECKING:
    from fwmg.baselines.ablations import FixedF2Generator, LinearF2Generator, SwitchF2Generator
    from fwmg.baselines.augment import AugmentedTPGMM, SituationSampler, perturbation_sampler
    from fwmg.baselines.dmp import DMPMethod
    from fwmg.baselines.tpgmm import TPGMM, EMDiagnostics, TPGMMTuning
    from fwmg.demo_file import SCHEMA_VERSION, DemoRecord, load_demo, load_demos, save_demo
    from fwmg.dtw import DTWResult, dtw_distance, dtw_distance_and_gradient, dtw_path
    from fwmg.errors import (
        DemoFileError,
        FitError,
        FwmgError,
        InvalidDemonstrationError,
        InvalidFrameError,
        InvalidTrajectoryError,
        MethodImportError,
        ModelFileError,
        NotFittedError,
        SingleDemoWarning,
        UnknownMethodError,
    )
    from fwmg.fit import PairwiseObjective, fit_on_grid, fit_relevance_weights
    from fwmg.fit_diagnostics import FitDiagnostics
    from fwmg.frames import Frame
    from fwmg.framogen import FramogenDemos, load_framogen_demo, load_framogen_flower
    from fwmg.generator import FrameWeightedGenerator
    from fwmg.method_plugins import (
        PLUGIN_GROUP,
        MethodOrigin,
        get_method_spec,
        load_method_path,
        make_method,
        method_names,
        method_origin,
    )
    from fwmg.method_protocol import Method, ReferenceMethod, method_settings
    from fwmg.method_registry import METHODS, MethodSpec, register_method
    from fwmg.orientation import (
        ORIENTATION_MODES,
        OrientationMode,
        OrientationRule,
        blended_orientations,
        frame_weighted_orientations,
        orientation_rule,
        slerp_orientations,
    )
    from fwmg.orientation_fit import LearnedOrientation, aligned_orientation_error
    from fwmg.orientation_names import ORIENTATION_RULES
    from fwmg.preprocess import drop_close_points, resample_arc_length
    from fwmg.progress import progress_index
    from fwmg.reference import REFERENCE_RULES, check_reference_rule, situation_distance
    from fwmg.relevance import basis_centres, frame_relevances, progress_grid, rbf_basis
    from fwmg.segmentation import Segmented, gripper_events, split_at_gripper_events
    from fwmg.selection import Selection, cross_validation_scores, select_parameters
    from fwmg.synthetic import make_synthetic_demos, make_synthetic_frame_demos, synthetic_f2
    from fwmg.trajectory import GRIPPER_CLOSED_THRESHOLD, Demonstration, Trajectory, gripper_closed
    from fwmg.transform import (
        SituationChange,
        situation_change,
        situation_changes,
        transform_trajectory,
        transform_trajectory_frames,
    )

__all__ = [
    "GRIPPER_CLOSED_THRESHOLD",
    "METHODS",
    "ORIENTATION_MODES",
    "ORIENTATION_RULES",
    "PLUGIN_GROUP",
    "REFERENCE_RULES",
    "SCHEMA_VERSION",
    "TPGMM",
    "AugmentedTPGMM",
    "DMPMethod",
    "DTWResult",
    "DemoFileError",
    "DemoRecord",
    "Demonstration",
    "EMDiagnostics",
    "FitDiagnostics",
    "FitError",
    "FixedF2Generator",
    "Frame",
    "FrameWeightedGenerator",
    "FramogenDemos",
    "FwmgError",
    "InvalidDemonstrationError",
    "InvalidFrameError",
    "InvalidTrajectoryError",
    "LearnedOrientation",
    "LinearF2Generator",
    "Method",
    "MethodImportError",
    "MethodOrigin",
    "MethodSpec",
    "ModelFileError",
    "NotFittedError",
    "OrientationMode",
    "OrientationRule",
    "PairwiseObjective",
    "ReferenceMethod",
    "Segmented",
    "Selection",
    "SingleDemoWarning",
    "SituationChange",
    "SituationSampler",
    "SwitchF2Generator",
    "TPGMMTuning",
    "Trajectory",
    "UnknownMethodError",
    "aligned_orientation_error",
    "basis_centres",
    "blended_orientations",
    "check_reference_rule",
    "cross_validation_scores",
    "drop_close_points",
    "dtw_distance",
    "dtw_distance_and_gradient",
    "dtw_path",
    "fit_on_grid",
    "fit_relevance_weights",
    "frame_relevances",
    "frame_weighted_orientations",
    "get_method_spec",
    "gripper_closed",
    "gripper_events",
    "load_demo",
    "load_demos",
    "load_framogen_demo",
    "load_framogen_flower",
    "load_method_path",
    "make_method",
    "make_synthetic_demos",
    "make_synthetic_frame_demos",
    "method_names",
    "method_origin",
    "method_settings",
    "orientation_rule",
    "perturbation_sampler",
    "progress_grid",
    "progress_index",
    "rbf_basis",
    "register_method",
    "resample_arc_length",
    "save_demo",
    "select_parameters",
    "situation_change",
    "situation_changes",
    "situation_distance",
    "slerp_orientations",
    "split_at_gripper_events",
    "synthetic_f2",
    "transform_trajectory",
    "transform_trajectory_frames",
]
