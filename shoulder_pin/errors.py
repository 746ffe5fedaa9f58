"""The exception hierarchy of shoulder_pin: one root, specific children.

Every error names the file, field, muscle or frame at fault and what would be valid.
"""

from __future__ import annotations


class ShoulderPinError(Exception):
    """Root of every error raised on purpose by shoulder_pin."""


class ParameterError(ShoulderPinError, ValueError):
    """A model parameter (file, field or override) is missing, malformed or out of range."""


class MotionError(ShoulderPinError, ValueError):
    """A motion (built-in or read from a file) is malformed or out of physical range."""


class MotionFileError(MotionError):
    """A recorded motion file cannot be read: names the file and the line or column at fault."""


class WrappingError(ShoulderPinError, ValueError):
    """A muscle path cannot be computed, e.g. an origin or insertion inside its wrapping sphere."""


class ModelFileError(ShoulderPinError, ValueError):
    """A URDF or model file cannot be loaded or does not have the expected structure."""


class InfeasibleRecruitmentError(ShoulderPinError):
    """No bounded set of muscle forces produces the required moment (raised only when strict).

    Attributes:
        frames: indices of the infeasible frames.
        residual_Nm: the least moment violation of each of those frames [N m].
    """

    def __init__(self, message: str, frames: list[int], residual_Nm: list[float]) -> None:
        super().__init__(message)
        self.frames = frames
        self.residual_Nm = residual_Nm


class OutputError(ShoulderPinError, OSError):
    """An output file cannot be written; names the file and the reason.

    E.g. a file where a directory is needed, no permission, or the disk full.
    """


class OutputExistsError(OutputError, FileExistsError):
    """An output file exists already and overwriting was not asked for (``--force``)."""


class StudySpecError(ShoulderPinError, ValueError):
    """A study spec (TOML or dict) is malformed: names the file and the key at fault."""


class MissingExtraError(ShoulderPinError, ImportError):
    """An optional part needs an extra that is not installed; names the extra to install."""
