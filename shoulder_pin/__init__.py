"""shoulder_pin: the glenohumeral model of Terrier et al. (2010) on Pinocchio and PIQP."""

from shoulder_pin.errors import (
    InfeasibleRecruitmentError,
    ModelFileError,
    MotionError,
    MotionFileError,
    OutputError,
    OutputExistsError,
    ParameterError,
    ShoulderPinError,
    WrappingError,
)
from shoulder_pin.motions import Motion, builtin_motion, static_pose
from shoulder_pin.parameters import ModelParameters, MuscleParameters, load_parameters

__version__ = "0.1.0"

__all__ = [
    "InfeasibleRecruitmentError",
    "ModelFileError",
    "ModelParameters",
    "Motion",
    "MotionError",
    "MotionFileError",
    "MuscleParameters",
    "OutputError",
    "OutputExistsError",
    "ParameterError",
    "ShoulderPinError",
    "WrappingError",
    "__version__",
    "builtin_motion",
    "load_parameters",
    "static_pose",
]
