"""fwmg: frame-weighted motion generation, learning skills from few demonstrations.

Pure numpy/scipy: nothing in this package imports MuJoCo.
"""

from fwmg.demo_file import (
    SCHEMA_VERSION,
    DemoRecord,
    load_demo,
    load_demos,
    save_demo,
)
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
from fwmg.tpgmm import TPGMM, EMDiagnostics
from fwmg.trajectory import Demonstration, Trajectory

__all__ = [
    "SCHEMA_VERSION",
    "TPGMM",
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
    "NotFittedError",
    "Trajectory",
    "UnknownMethodError",
    "load_demo",
    "load_demos",
    "save_demo",
]
