"""Tests of the glenoid's frame, its stability border and the measures of where R points."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.glenoid import (
    border_points,
    cone_map,
    glenoid_components,
    glenoid_frame,
    glenoid_measures,
    shear_map,
)
from shoulder_pin.model.joint_reaction import glenoid_normal, joint_reaction, params_glenoid_frame
from shoulder_pin.model.parameter_fields import tomllib
from shoulder_pin.model.parameters import (
    default_parameters_path,
    load_parameters,
    parameters_from_dict,
)


def _border(params, shape="circle", **angles_deg):
    st_ = params.stability
    changes = {k.replace("_deg", "_rad"): np.radians(v) for k, v in angles_deg.items()}
    return dataclasses.replace(st_, shape=shape, **changes)


def _reaction_at(G, si_rad, ap_rad, magnitude=300.0):
    """R whose head push points (si, ap) on the glenoid: tan components over compression."""
    push = np.stack([np.ones_like(si_rad), np.tan(si_rad), np.tan(ap_rad)], axis=-1)
    push /= np.linalg.norm(push, axis=1, keepdims=True)
    # components (R.n, -R.e_si, -R.e_ap) -> fixed frame
    local = np.stack([-push[:, 2], -push[:, 1], push[:, 0]], axis=-1)  # (e_ap, e_si, n)
    return magnitude * np.einsum("nij,nj->ni", G, local)


def test_glenoid_frame_is_a_rotation_whose_normal_is_the_glenoid_normal(params):
    """G is a rotation whose normal is glenoid_normal, tilted at rest, turned with the scapula."""
    q = np.array([[0.0, 0.0, 0.0], [0.3, -1.2, 0.2], [0.0, -np.pi / 2, 0.0]])
    G = params_glenoid_frame(params, q)
    assert np.allclose(np.einsum("nji,njk->nik", G, G), np.eye(3), atol=1e-14)
    assert np.allclose(np.linalg.det(G), 1.0)
    assert np.allclose(G[:, :, 2], glenoid_normal(params, q))
    n0 = G[0, :, 2]
    assert n0[1] < 0 and n0[0] < 0 and n0[2] > 0.98  # inferior, posterior, lateral
    turned = glenoid_frame(q[2:], 0.5, 0.0, 0.0)[0]
    # elevation (theta < 0) rotates the scapula upwards: the glenoid faces up
    assert np.allclose(turned[:, 2], [0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])


@settings(max_examples=200, deadline=None)
@given(
    si=st.floats(-1.4, 1.4),
    ap=st.floats(-1.4, 1.4),
    half_si=st.floats(2.0, 80.0),
    half_ap=st.floats(2.0, 80.0),
)
def test_margin_sign_is_the_elliptic_cone_inequality(si, ap, half_si, half_ap):
    """The margin is >= 0 exactly inside the elliptic cone; angles and ratio read back.

    Inside: (tan si / tan a_si)^2 + (tan ap / tan a_ap)^2 <= 1; the ratio is shear / compression.
    """
    params = load_parameters()
    G = params_glenoid_frame(params, np.array([[0.1, -0.7, 0.3]]))
    R = _reaction_at(G, np.array([si]), np.array([ap]))
    border = _border(params, "ellipse", half_angle_si_deg=half_si, half_angle_ap_deg=half_ap)
    m = glenoid_measures(R, G, border)
    assert m.si_rad[0] == pytest.approx(si, abs=1e-9)
    assert m.ap_rad[0] == pytest.approx(ap, abs=1e-9)
    lhs = (np.tan(si) / np.tan(np.radians(half_si))) ** 2 + (
        np.tan(ap) / np.tan(np.radians(half_ap))
    ) ** 2
    if abs(lhs - 1.0) > 1e-6:
        assert (m.margin_rad[0] >= 0) == (lhs < 1.0)
    assert m.stability_ratio[0] == pytest.approx(np.hypot(np.tan(si), np.tan(ap)), rel=1e-9)
    assert m.stability_ratio[0] == pytest.approx(np.tan(m.angle_rad[0]), rel=1e-9)


def test_circle_margin_is_half_angle_minus_angle(params):
    """For a circular border the margin is the half angle minus the angle of R to the normal."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.0, 0.0, (50, 3))
    G = params_glenoid_frame(params, q)
    R = rng.normal(size=(50, 3)) * 200.0
    border = _border(params, "circle", half_angle_deg=22.0)
    m = glenoid_measures(R, G, border)
    cos = np.sum(R * G[:, :, 2], axis=1) / np.linalg.norm(R, axis=1)
    angle = np.arccos(np.clip(cos, -1, 1))
    assert np.allclose(m.angle_rad, angle, atol=1e-7)
    assert np.allclose(m.margin_rad, np.radians(22.0) - angle, atol=1e-7)
    tensile = np.sum(R * G[:, :, 2], axis=1) <= 0
    assert np.all(np.isinf(m.stability_ratio[tensile])) and np.all(m.margin_rad[tensile] < 0)
    assert np.all(np.isnan(m.point_glenoid_m[tensile]))


def test_the_point_of_a_reaction_on_the_border_lies_on_the_drawn_rim(params):
    """A reaction on the border has margin zero and meets the glenoid plane on the drawn rim."""
    border = _border(params, "ellipse", half_angle_si_deg=30.0, half_angle_ap_deg=15.0)
    G = params_glenoid_frame(params, np.zeros((1, 3)))
    rim = border_points(border, 12)
    for ap, si, depth in rim:
        # the head pushes towards (ap, si) at depth d: R = -(push) in the fixed frame
        push_local = np.array([ap, si, depth])  # (e_ap, e_si, n) coordinates of the point
        R = -(G[0] @ push_local)[None]
        m = glenoid_measures(R, G, border)
        assert m.margin_rad[0] == pytest.approx(0.0, abs=1e-12)
        assert m.point_glenoid_m[0] == pytest.approx([ap, si], abs=1e-15)


def test_cone_and_shear_maps_are_the_reaction_in_the_glenoid_frame(params):
    """The cone map is R's glenoid components scaled by the border; the shear map is unscaled."""
    rng = np.random.default_rng(7)
    n, m = 20, params.n_muscles
    G = params_glenoid_frame(params, rng.uniform(-2, 0, (n, 3)))
    D = rng.normal(size=(n, m, 3))
    D /= np.linalg.norm(D, axis=2, keepdims=True)
    acc = rng.normal(size=(n, 3))
    F = rng.uniform(0, 500, (n, m))
    mass = 4.0
    R = joint_reaction(mass, acc, params.gravity_vector, F, D)
    r0 = joint_reaction(mass, acc, params.gravity_vector, np.zeros((n, m)), D)
    border = _border(params, "ellipse", half_angle_si_deg=31.0, half_angle_ap_deg=19.0)
    C, d = cone_map(G, D, r0, border)
    comp = glenoid_components(R, G)
    ratios = np.tan(np.radians([31.0, 19.0]))
    assert np.allclose(np.einsum("nim,nm->ni", C, F) + d, comp / np.r_[1.0, ratios], atol=1e-9)
    S, s0 = shear_map(G, D, r0)
    assert np.allclose(np.einsum("nim,nm->ni", S, F) + s0, comp[:, 1:], atol=1e-9)


def test_a_file_without_the_stability_section_gets_the_default_and_accepts_overrides():
    """[stability] is optional (mode off, the paper) and --set style overrides reach it."""
    raw = tomllib.loads(default_parameters_path().read_text(encoding="utf-8"))
    full = parameters_from_dict(raw)
    del raw["stability"]
    p = parameters_from_dict(raw)
    assert p.stability == full.stability and p.stability.mode == "off"
    q = p.with_overrides({"stability.mode": "constraint", "stability.shape": "ellipse"})
    assert (q.stability.mode, q.stability.shape) == ("constraint", "ellipse")
    assert q.stability.half_angles_rad == (
        full.stability.half_angle_si_rad,
        full.stability.half_angle_ap_rad,
    )


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("stability.mode", "always", "stability.mode"),
        ("stability.shape", "square", "stability.shape"),
        ("stability.half_angle_deg", 120.0, "stability.half_angle_deg"),
        ("stability.penalty_weight", -1.0, "stability.penalty_weight"),
        ("stability.glenoid_distance_mm", 0.024, "stability.glenoid_distance_mm"),
    ],
)
def test_bad_stability_values_name_the_key(params, key, value, needle):
    """A bad value in [stability] is a ParameterError naming its key."""
    with pytest.raises(ParameterError, match=needle):
        params.with_overrides({key: value})


def test_the_default_border_comes_from_the_stability_ratios(params):
    """The default half angles are atan of the published ratios (0.5; 0.61 and 0.34)."""
    st_ = params.stability
    assert np.tan(st_.half_angle_rad) == pytest.approx(0.5, abs=1e-4)
    assert np.tan(st_.half_angle_si_rad) == pytest.approx(0.61, abs=1e-3)
    assert np.tan(st_.half_angle_ap_rad) == pytest.approx(0.34, abs=1e-3)
