"""shoulder_pin: the glenohumeral model of Terrier et al. (2010) on Pinocchio and PIQP."""

from shoulder_pin.errors import (
    InfeasibleRecruitmentError,
    MissingExtraError,
    ModelFileError,
    MotionError,
    MotionFileError,
    OutputError,
    OutputExistsError,
    ParameterError,
    ShoulderPinError,
    StudySpecError,
    WrappingError,
)
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.moment_arms import MomentArms, moment_arms
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.muscle_paths import MusclePaths, muscle_paths
from shoulder_pin.model.parameters import ModelParameters, MuscleParameters, load_parameters
from shoulder_pin.model.wrapping import SphereWrap, wrap_sphere
from shoulder_pin.paper.movements import builtin_motion, static_pose
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results
from shoulder_pin.solve.recruitment import Recruitment, recruit
from shoulder_pin.studies import study

__version__ = "0.1.0"

__all__ = [
    "ArmModel",
    "InfeasibleRecruitmentError",
    "MissingExtraError",
    "ModelFileError",
    "ModelParameters",
    "MomentArms",
    "Motion",
    "MotionError",
    "MotionFileError",
    "MuscleParameters",
    "MusclePaths",
    "OutputError",
    "OutputExistsError",
    "ParameterError",
    "Recruitment",
    "Results",
    "ShoulderPinError",
    "SphereWrap",
    "StudySpecError",
    "WrappingError",
    "__version__",
    "analyze",
    "builtin_motion",
    "load_parameters",
    "moment_arms",
    "muscle_paths",
    "recruit",
    "static_pose",
    "study",
    "wrap_sphere",
]
