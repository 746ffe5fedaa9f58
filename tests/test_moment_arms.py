"""Tests of the muscle paths and moment arms: W = -dL/dq, continuity, section 3.1 of the paper."""

from __future__ import annotations

import numpy as np
import pytest
from reference import sweep

from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion

ELEV = np.arange(0.0, 180.0 + 1e-9, 1.0)


def _fd_length_gradient(params, q, h=1e-6):
    """dL/dq by central differences with the scapula held at q."""
    grad = np.zeros((q.shape[0], 3, params.n_muscles))
    for i in range(3):
        dq = np.zeros(3)
        dq[i] = h
        Lp = muscle_paths(params, q + dq, continuous=False, scapula_q=q).lengths_m
        Lm = muscle_paths(params, q - dq, continuous=False, scapula_q=q).lengths_m
        grad[:, i, :] = (Lp - Lm) / (2 * h)
    return grad


@pytest.mark.parametrize("poses", ["random", "sweep"])
def test_w_equals_minus_dl_dq(params, poses):
    """W = P B equals -dL/dq by central differences (scapula held still) to 1e-6 relative."""
    if poses == "random":
        q = np.random.default_rng(2).uniform([-1.5, -2.8, -1.5], [1.5, -0.05, 1.5], (300, 3))
    else:
        q = sweep(ELEV[1:-1])
    W = moment_arms(muscle_paths(params, q, continuous=False)).W
    fd = _fd_length_gradient(params, q)
    scale = np.max(params.wrap_radii_m) * 3
    assert np.max(np.abs(W + fd)) < 1e-6 * scale


def test_rhythm_scales_the_theta_row_by_one_minus_k(params):
    """With the scapula following the rhythm, -dL/dtheta = (1 - k) W_theta for scapular elevation.

    Only the insertion-origin angle changes in the scapular plane, so moving the origins with
    k theta removes a fraction k of the elevation moment arm (DESIGN trap 4).
    """
    q = sweep(np.arange(5.0, 150.0, 5.0))
    h = 1e-6
    dq = np.array([0.0, h, 0.0])
    Lp = muscle_paths(params, q + dq, continuous=False).lengths_m
    Lm = muscle_paths(params, q - dq, continuous=False).lengths_m
    dL = (Lp - Lm) / (2 * h)
    W = moment_arms(muscle_paths(params, q, continuous=False)).W[:, 1, :]
    for m, name in enumerate(params.muscle_names):
        if name in ("MD", "SS"):  # in the scapular plane: exactly a rotation about x
            assert -dL[:, m] == pytest.approx((1 - params.scapular_ratio) * W[:, m], abs=1e-9)


def test_body_form_has_full_rank_at_gimbal_lock(params):
    """At theta = 0, W = P B has rank 2 but B has rank 3 (no singularity in the body form)."""
    arms = moment_arms(muscle_paths(params, np.zeros((1, 3))))
    assert np.linalg.matrix_rank(arms.W[0], tol=1e-9) == 2
    assert np.linalg.matrix_rank(arms.B[0], tol=1e-9) == 3


@pytest.mark.parametrize("name", list(BUILTIN_MOTIONS))
def test_lengths_and_moment_arms_are_continuous_along_the_movements(params, name):
    """No jumps: refining the sampling 4x shrinks the largest frame-to-frame change ~4x."""
    coarse, fine = builtin_motion(name, 200), builtin_motion(name, 797)
    for motion_pair in ((coarse, fine),):
        steps = []
        for mo in motion_pair:
            paths = muscle_paths(params, mo.q)
            W = moment_arms(paths).W
            steps.append(
                (
                    np.max(np.abs(np.diff(paths.lengths_m, axis=0)), axis=0),
                    np.max(np.abs(np.diff(W, axis=0)), axis=0),
                )
            )
        (dl_c, dw_c), (dl_f, dw_f) = steps
        assert np.all(dl_f <= 0.3 * dl_c + 1e-12)
        assert np.all(dw_f <= 0.3 * dw_c + 1e-9)


# Section 3.1 of the paper, checked on the scapular-plane sweep (theta row: negative elevates).


def _w(params, elev=ELEV):
    return moment_arms(muscle_paths(params, sweep(elev))).W


def test_md_has_the_largest_elevating_moment_arm(params):
    """In elevation (theta row), MD has the largest elevating moment arm from 0 to 150 deg."""
    W = _w(params, ELEV[ELEV <= 150])[:, 1, :]
    assert np.all(np.argmin(W, axis=1) == params.muscle_names.index("MD"))


def test_ss_follows_md_below_90_degrees(params):
    """SS has the second-largest elevating moment arm from 0 to 90 deg ("followed by the SS")."""
    W = _w(params, ELEV[ELEV <= 90])[:, 1, :]
    assert np.all(np.argsort(W, axis=1)[:, 1] == params.muscle_names.index("SS"))


def test_sc_and_is_elevation_moment_arms_are_much_lower(params):
    """SC and IS elevate with much smaller moment arms than MD and SS (under half of SS's)."""
    W = _w(params, ELEV[ELEV <= 150])[:, 1, :]
    n = params.muscle_names
    for name in ("SC", "IS"):
        assert np.all(W[:, n.index(name)] < 0)
        assert np.all(np.abs(W[:, n.index(name)]) < 0.5 * np.abs(W[:, n.index("SS")]))


def _crossing(W_row, elev):
    """First elevation where the theta-row moment arm becomes elevating (negative)."""
    neg = np.flatnonzero(W_row < 0)
    return elev[neg[0]]


def test_ad_depresses_at_low_angles_then_elevates_ever_more(params):
    """AD depresses (W_theta > 0) at low elevation, crosses near 30 deg and keeps increasing."""
    W = _w(params)[:, 1, params.muscle_names.index("AD")]
    assert W[0] > 0
    assert 15.0 <= _crossing(W, ELEV) <= 35.0
    assert np.all(np.diff(W[ELEV <= 150]) < 0)  # "constantly increasing" elevating moment arm


def test_pd_depresses_up_to_high_elevation(params):
    """PD depresses at low elevation and becomes elevating only at high elevation (> 60 deg)."""
    W = _w(params)[:, 1, params.muscle_names.index("PD")]
    assert np.all(W[ELEV <= 60] > 0)
    assert 60.0 <= _crossing(W, ELEV) <= 120.0


def test_rhythm_one_half_puts_the_crossings_where_the_paper_reports(params):
    """With k = 1/2 the AD and PD crossings fall at the paper's 30 and 110 deg (within 3 deg).

    With the default k = 1/3 they fall near 23 and 83 deg: the crossings measure the rhythm.
    """
    p = params.with_overrides({"rhythm.scapular_ratio": 0.5})
    W = _w(p)[:, 1, :]
    n = p.muscle_names
    assert _crossing(W[:, n.index("AD")], ELEV) == pytest.approx(30.0, abs=3.0)
    assert _crossing(W[:, n.index("PD")], ELEV) == pytest.approx(110.0, abs=3.0)


@pytest.mark.parametrize("row", [0, 2])
def test_plane_and_rotation_rows_ad_pd_and_sc_is_are_antagonists(params, row):
    """In the phi and psi rows MD and SS are zero; AD vs PD and SC vs IS have opposite signs.

    With the textbook rhythm (k = 1/3) over 0-150 deg; with k = 1/2 SC and IS stop being
    antagonists in the phi row near the end of the range (the scapula has turned further).
    """
    params = params.with_overrides(PRESETS["textbook-rhythm"].overrides)
    W = _w(params, ELEV[(ELEV > 0) & (ELEV <= 150)])[:, row, :]
    n = params.muscle_names
    assert np.max(np.abs(W[:, [n.index("MD"), n.index("SS")]])) < 1e-15
    assert np.all(W[:, n.index("AD")] * W[:, n.index("PD")] < 0)
    assert np.all(W[:, n.index("SC")] * W[:, n.index("IS")] < 0)


def test_off_centre_sphere_w_equals_minus_dl_dq(params):
    """With wrapping spheres off the joint centre (on the humerus), W = -dL/dq still holds.

    The spheres' centres are moved by 5-7 mm in the humerus frame and the poses are random,
    so wrapped and straight paths both occur; W from the moment on the humerus (insertion plus
    the contact force through the sphere's centre) matches the length gradient to 1e-6 relative.
    """
    centres = {"IS": [-4.0, 3.0, -3.0], "SS": [-5.0, 2.0, 4.0], "SC": [-3.0, -4.0, 0.0]}
    shifted = params.with_overrides({})
    raw = dict(shifted.raw)
    raw["muscles"] = {
        name: {**node, **({"wrap_centre_mm": centres[name]} if name in centres else {})}
        for name, node in raw["muscles"].items()
    }
    from shoulder_pin.model.parameters import parameters_from_dict

    off = parameters_from_dict(raw)
    assert np.count_nonzero(np.any(off.wrap_centres_humerus_m != 0.0, axis=1)) == len(centres)
    q = np.random.default_rng(7).uniform([-1.5, -2.8, -1.5], [1.5, -0.05, 1.5], (300, 3))
    paths = muscle_paths(off, q, continuous=False)
    for name in centres:
        assert paths.wrapped[:, off.muscle_names.index(name)].any()
    W = moment_arms(paths).W
    fd = _fd_length_gradient(off, q)
    scale = np.max(off.wrap_radii_m) * 3
    assert np.max(np.abs(W + fd)) < 1e-6 * scale
    # and the moment arms did change: the centre is not ignored
    W0 = moment_arms(muscle_paths(params, q, continuous=False)).W
    moved = [off.muscle_names.index(n) for n in centres]
    assert np.max(np.abs(W[:, :, moved] - W0[:, :, moved])) > 1e-3


def test_off_centre_moment_equals_moment_at_origin_tangent(params):
    """For an off-centre sphere the moment on the humerus equals T_O x d_O (absolute T_O)."""
    from shoulder_pin.model.parameters import parameters_from_dict

    raw = dict(params.raw)
    raw["muscles"] = {  # the deltoids' origins pass 3 mm from their sphere: leave them centred
        n: {**node, **({} if n in ("MD", "AD", "PD") else {"wrap_centre_mm": [-3.0, -2.0, -4.0]})}
        for n, node in raw["muscles"].items()
    }
    off = parameters_from_dict(raw)
    q = np.random.default_rng(3).uniform([-1.5, -2.8, -1.5], [1.5, -0.05, 1.5], (200, 3))
    paths = muscle_paths(off, q, continuous=False)
    w = paths.wrap
    contact = np.where(w.wrapped[..., None], w.tangent_origin, w.insertion) + paths.centres
    expected = np.cross(contact, w.direction_origin)
    assert np.allclose(paths.moments_about_joint(), expected, rtol=0, atol=1e-12)
    # the drawn polyline starts at the origin and ends at the insertion, in the fixed frame
    pts = paths.points(8)
    from shoulder_pin.model.muscle_paths import insertions_fixed, origins_fixed

    assert np.allclose(pts[:, :, 0], origins_fixed(off, q), atol=1e-15)
    assert np.allclose(pts[:, :, -1], insertions_fixed(off, q), atol=1e-15)
