"""fwmg: frame-weighted motion generation, learning skills from few demonstrations.

Pure numpy/scipy: nothing in this package imports MuJoCo.
"""

from fwmg.augment import AugmentedTPGMM, SituationSampler, perturbation_sampler
from fwmg.demo_file import (
    SCHEMA_VERSION,
    DemoRecord,
    load_demo,
    load_demos,
    save_demo,
)
from fwmg.dmp import DMPMethod
from fwmg.errors import (
    DemoFileError,
    FitError,
    FwmgError,
    InvalidDemonstrationError,
    InvalidFrameError,
    InvalidTrajectoryError,
    NotFittedError,
    UnknownMethodError,
)
from fwmg.frames import Frame
from fwmg.methods import (
    METHODS,
    Method,
    MethodSpec,
    get_method_spec,
    make_method,
    method_names,
    register_method,
)
from fwmg.tpgmm import TPGMM, EMDiagnostics
from fwmg.trajectory import Demonstration, Trajectory

__all__ = [
    "METHODS",
    "SCHEMA_VERSION",
    "TPGMM",
    "AugmentedTPGMM",
    "DMPMethod",
    "DemoFileError",
    "DemoRecord",
    "Demonstration",
    "EMDiagnostics",
    "FitError",
    "Frame",
    "FwmgError",
    "InvalidDemonstrationError",
    "InvalidFrameError",
    "InvalidTrajectoryError",
    "Method",
    "MethodSpec",
    "NotFittedError",
    "SituationSampler",
    "Trajectory",
    "UnknownMethodError",
    "get_method_spec",
    "load_demo",
    "load_demos",
    "make_method",
    "method_names",
    "perturbation_sampler",
    "register_method",
    "save_demo",
]
