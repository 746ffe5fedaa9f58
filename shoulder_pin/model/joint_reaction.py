"""Glenohumeral joint reaction (Eq. 18), in newtons and % body weight, and its angle to the glenoid.

Newton's law for the arm (+ load): m a = sum_i F_i d_i + m g + R, so R = m a - m g - sum_i F_i d_i,
with R the force of the scapula on the humerus and d_i the unit direction of muscle i's force on
the humerus (fixed frame; see ``reaction.force_side``). The glenoid normal n points out of the
fossa (laterally, +z at rest, tilted inferiorly and posteriorly) and turns with the scapula; a
compressive reaction centred on the glenoid has R along +n (angle 0).
"""

from __future__ import annotations

import numpy as np

from shoulder_pin.model.glenoid import glenoid_frame
from shoulder_pin.model.parameters import ModelParameters


def joint_reaction(
    mass_kg: float,
    com_acceleration: np.ndarray,
    gravity: np.ndarray,
    forces_N: np.ndarray,
    directions: np.ndarray,
) -> np.ndarray:
    """R of Eq. 18.

    Args:
        mass_kg: moving mass (arm + load) [kg].
        com_acceleration: acceleration of its centre of mass, shape (n, 3) [m/s^2], fixed frame.
        gravity: gravity vector, shape (3,) [m/s^2].
        forces_N: muscle force magnitudes, shape (n, m) [N].
        directions: unit force directions on the humerus, shape (n, m, 3), fixed frame.

    Returns:
        R, shape (n, 3) [N], fixed frame: force of the scapula on the humerus.
    """
    muscle = np.einsum("nm,nmi->ni", forces_N, directions)
    return mass_kg * (np.asarray(com_acceleration) - np.asarray(gravity)) - muscle


def glenoid_normal(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Outward glenoid normal in the fixed frame, shape (n, 3): Rx(k theta) Rx(a) Ry(-b) e_z.

    a is the inferior and b the posterior inclination (``reaction.glenoid_*_tilt_deg``); the
    normal is the last column of :func:`shoulder_pin.model.glenoid.glenoid_frame`.
    """
    return params_glenoid_frame(params, q)[:, :, 2]


def params_glenoid_frame(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """The glenoid frame of :func:`shoulder_pin.model.glenoid.glenoid_frame` for these parameters.

    Args:
        params: the model (rhythm k and the glenoid's tilts).
        q: (phi, theta, psi), shape (n, 3) [rad].

    Returns:
        shape (n, 3, 3): columns anterior, superior, outward normal (fixed frame).
    """
    return glenoid_frame(
        q,
        params.scapular_ratio,
        params.glenoid_inferior_tilt_rad,
        params.glenoid_posterior_tilt_rad,
    )


def angle_to_glenoid_deg(R: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Angle between R and the outward glenoid normal, shape (n,) [deg]; 0 = centred compression."""
    norm = np.linalg.norm(R, axis=-1)
    cos = np.sum(R * normal, axis=-1) / np.where(norm > 0, norm, 1.0)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
