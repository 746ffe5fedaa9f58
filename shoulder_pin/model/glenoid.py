"""The glenoid: its frame, the stability border (circle or ellipse) and where the reaction points.

Glenoid frame (it turns with the scapula): the columns of G = Rx(k theta) Rx(a) Ry(-b) are
``e_ap`` (anterior), ``e_si`` (superior) and ``n``, the outward normal (out of the fossa, towards
the humeral head; +z at rest, tilted by a inferiorly and b posteriorly, see
``reaction.glenoid_*_tilt_deg``).

R (Eq. 18) is the force of the scapula on the humerus; the humeral head presses on the glenoid
with -R. Its line through the joint centre meets the glenoid plane (normal n, at the distance d
medial to the centre) at ``-d R_t / R_n``, with R_n = R . n the compression and R_t the shear
(tangential part). The per-frame measures below describe that point, the direction the head
pushes in:

- ``si`` and ``ap`` angles: atan2(-R . e_si, R_n) and atan2(-R . e_ap, R_n), positive superior
  and anterior;
- the stability ratio |R_t| / R_n (shear over compression, the quantity of concavity-compression
  tests);
- the margin to the border: the border's angle in the point's azimuth minus the point's angle
  (negative outside).

The border is the cone |R_si / tan(alpha_si)|^2 + |R_ap / tan(alpha_ap)|^2 <= R_n^2 (an elliptic
cone of half angles alpha_si, alpha_ap; a circular one when they are equal): a second-order cone in
the glenoid-frame components of R, and so in the muscle forces, on which R is affine.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.model.kinematics import rot_x, rot_y
from shoulder_pin.model.stability_parameters import StabilityParameters

BORDER_TOL_RAD = float(np.radians(1e-3))
"""A reaction within this of the border counts as inside (the constraint mode holds the border to
1e-3 deg; its cutting planes stop far closer) [rad]."""


def glenoid_frame(
    q: np.ndarray, scapular_ratio: float, inferior_tilt_rad: float, posterior_tilt_rad: float
) -> np.ndarray:
    """The glenoid frame in the fixed frame, per frame.

    Args:
        q: (phi, theta, psi), shape (n, 3) [rad] (the scapula turns by k theta about x).
        scapular_ratio: rhythm k [-].
        inferior_tilt_rad, posterior_tilt_rad: inclination of the normal at rest [rad].

    Returns:
        G, shape (n, 3, 3): columns e_ap (anterior), e_si (superior), n (outward normal).
    """
    G0 = rot_x(inferior_tilt_rad) @ rot_y(-posterior_tilt_rad)
    a = scapular_ratio * np.atleast_2d(q)[:, 1]
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    G = np.empty((a.shape[0], 3, 3))  # Rx(k theta) G0, row by row
    G[:, 0] = G0[0]
    G[:, 1] = c * G0[1] - s * G0[2]
    G[:, 2] = s * G0[1] + c * G0[2]
    return G


@dataclasses.dataclass(frozen=True, eq=False)
class GlenoidMeasures:
    """Where the reaction points on the glenoid, per frame (see the module docstring).

    Attributes:
        si_rad: superior (+) / inferior (-) angle of the point, shape (n,) [rad].
        ap_rad: anterior (+) / posterior (-) angle of the point, shape (n,) [rad].
        angle_rad: angle between R and n, shape (n,) [rad].
        stability_ratio: shear / compression, shape (n,) [-]; +inf where R_n <= 0 (no
            compression) and the shear is not zero.
        margin_rad: the border's angle in the point's azimuth minus ``angle_rad``, shape (n,)
            [rad]; negative outside.
        point_glenoid_m: the point in the glenoid plane, (ap, si) coordinates at the distance d,
            shape (n, 2) [m]; NaN where R_n <= 0 (the line does not meet the glenoid).
    """

    si_rad: np.ndarray
    ap_rad: np.ndarray
    angle_rad: np.ndarray
    stability_ratio: np.ndarray
    margin_rad: np.ndarray
    point_glenoid_m: np.ndarray

    @property
    def inside(self) -> np.ndarray:
        """Whether the reaction lies within the border (margin >= -:data:`BORDER_TOL_RAD`), (n,)."""
        return self.margin_rad >= -BORDER_TOL_RAD


def glenoid_components(R: np.ndarray, G: np.ndarray) -> np.ndarray:
    """The reaction in the glenoid frame as (compression, push superior, push anterior).

    Args:
        R: force of the scapula on the humerus, shape (n, 3) [N], fixed frame.
        G: glenoid frames, shape (n, 3, 3) (see :func:`glenoid_frame`).

    Returns:
        shape (n, 3) [N]: (R . n, -R . e_si, -R . e_ap); the last two are the shear of the force
        of the head on the glenoid, signed as the point it pushes towards.
    """
    local = np.einsum("nij,ni->nj", G, R)  # (R . e_ap, R . e_si, R . n)
    return np.stack([local[:, 2], -local[:, 1], -local[:, 0]], axis=-1)


def border_angle_rad(azimuth_si: np.ndarray, azimuth_ap: np.ndarray, ratios: np.ndarray):
    """The border's angle from n in the azimuth (si, ap) of the glenoid plane.

    Args:
        azimuth_si, azimuth_ap: a direction in the glenoid plane (any length; zero gives the
            smallest half angle), shapes (n,).
        ratios: the border's stability ratios (si, ap), shape (2,).

    Returns:
        shape (n,) [rad]: atan of the border's ratio in that direction (the ellipse's radius).
    """
    norm = np.hypot(azimuth_si, azimuth_ap)
    safe = np.where(norm > 0, norm, 1.0)
    inv = np.hypot(azimuth_si / safe / ratios[0], azimuth_ap / safe / ratios[1])
    return np.where(
        norm > 0, np.arctan(1.0 / np.where(norm > 0, inv, 1.0)), np.arctan(ratios.min())
    )


def glenoid_measures(
    R: np.ndarray, G: np.ndarray, stability: StabilityParameters
) -> GlenoidMeasures:
    """Angles, stability ratio and margin to the border of the reaction, per frame.

    Args:
        R: force of the scapula on the humerus, shape (n, 3) [N], fixed frame.
        G: glenoid frames, shape (n, 3, 3).
        stability: the border (``shape`` and half angles) and the glenoid plane's distance.

    Returns:
        The measures (see :class:`GlenoidMeasures`).
    """
    c, s, a = glenoid_components(np.atleast_2d(R), G).T
    shear = np.hypot(s, a)
    angle = np.arctan2(shear, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(c > 0, shear / np.where(c > 0, c, 1.0), np.where(shear > 0, np.inf, 0.0))
        scale = np.where(c > 0, stability.glenoid_distance_m / np.where(c > 0, c, 1.0), np.nan)
    margin = border_angle_rad(s, a, stability.border_ratios) - angle
    return GlenoidMeasures(
        si_rad=np.arctan2(s, c),
        ap_rad=np.arctan2(a, c),
        angle_rad=angle,
        stability_ratio=ratio,
        margin_rad=margin,
        point_glenoid_m=np.stack([a * scale, s * scale], axis=-1),
    )


def border_points(stability: StabilityParameters, n_points: int = 64) -> np.ndarray:
    """The border drawn in the glenoid plane, in the glenoid frame.

    Returns:
        shape (n_points, 3) [m]: (ap, si, -d) points of the closed rim (first not repeated), the
        plane at the distance d medial to the joint centre along -n.
    """
    t = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
    d = stability.glenoid_distance_m
    r_si, r_ap = d * stability.border_ratios
    return np.stack([r_ap * np.cos(t), r_si * np.sin(t), np.full_like(t, -d)], axis=-1)


def cone_map(
    G: np.ndarray,
    directions: np.ndarray,
    r0: np.ndarray,
    stability: StabilityParameters,
) -> tuple[np.ndarray, np.ndarray]:
    """The border as a second-order cone in the muscle forces: z = C F + d, |z[1:]| <= z[0].

    R = r0 - sum_i F_i d_i (Eq. 18) is affine in F, so are its glenoid components; scaling the
    shear by the border's ratios makes the cone circular: z = (R_n, R_si / tan a_si,
    R_ap / tan a_ap).

    Args:
        G: glenoid frames, shape (n, 3, 3).
        directions: unit force directions on the humerus, shape (n, m, 3), fixed frame.
        r0: the reaction with every muscle force zero, m (a - g), shape (n, 3) [N].
        stability: the border.

    Returns:
        C, shape (n, 3, m) [-], and d, shape (n, 3) [N].
    """
    C, d = _component_map(G, directions, r0)
    scale = np.concatenate([[1.0], 1.0 / stability.border_ratios])
    return C * scale[None, :, None], d * scale


def _component_map(G, directions, r0):
    """(C, d) with glenoid_components(R) = C F + d for R = r0 - sum_i F_i d_i."""
    n, m, _ = directions.shape
    cols = glenoid_components(-directions.reshape(n * m, 3), np.repeat(G, m, axis=0))
    return np.swapaxes(cols.reshape(n, m, 3), 1, 2), glenoid_components(r0, G)


def shear_map(
    G: np.ndarray, directions: np.ndarray, r0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The shear (si, ap components of the head's push) as an affine map s = S F + s0.

    Args:
        G: glenoid frames, shape (n, 3, 3).
        directions: unit force directions on the humerus, shape (n, m, 3), fixed frame.
        r0: the reaction with every muscle force zero, shape (n, 3) [N].

    Returns:
        S, shape (n, 2, m) [-], and s0, shape (n, 2) [N].
    """
    C, d = _component_map(G, directions, r0)
    return C[:, 1:], d[:, 1:]
