"""Tests of the parameter file, its frame mapping and its overrides."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.parameters import (
    MUSCLE_NAMES,
    TABLE_TO_MODEL,
    ModelParameters,
    default_parameters_path,
    load_parameters,
    parameters_from_dict,
    parse_override,
)


def test_table_to_model_is_a_proper_rotation():
    """The Table 1 -> model mapping x = Y, y = Z, z = X is a rotation (det +1), not a mirror."""
    assert np.allclose(TABLE_TO_MODEL @ TABLE_TO_MODEL.T, np.eye(3))
    assert np.linalg.det(TABLE_TO_MODEL) == pytest.approx(1.0)


def test_deltoid_insertion_is_down_the_shaft_and_lateral(params: ModelParameters):
    """The deltoid insertion lands 90 mm down the humeral shaft (-y) and 20 mm lateral (+z)."""
    for name in ("MD", "AD", "PD"):
        p = params.insertions_humerus_m[params.muscle_names.index(name)]
        assert p == pytest.approx([0.0, -0.090, 0.020])


def test_anatomy_of_the_mapping(params: ModelParameters):
    """SC inserts anteriorly, IS posteriorly; MD and SS lie in the scapular plane (x = 0)."""
    ins = dict(zip(params.muscle_names, params.insertions_humerus_m, strict=True))
    org = dict(zip(params.muscle_names, params.origins_scapula_m, strict=True))
    assert ins["SC"][0] > 0.015 and ins["IS"][0] < -0.015
    for name in ("MD", "SS"):
        assert ins[name][0] == 0.0 and org[name][0] == 0.0
    assert org["AD"][0] > 0 and org["PD"][0] < 0  # anterior and posterior deltoid


def test_units_are_si(params: ModelParameters):
    """PCSA in m^2, F_max = 40 N/cm^2 x PCSA, mass = 37.5 N / g, BW = 750 N, k = 1/2."""
    assert params.pcsa_m2 == pytest.approx([10e-4, 10e-4, 10e-4, 5e-4, 15e-4, 15e-4])
    assert params.f_max_N == pytest.approx([400, 400, 400, 200, 600, 600])
    assert params.arm_mass_kg * params.gravity_mps2 == pytest.approx(37.5)
    assert params.body_weight_N == 750.0
    assert params.scapular_ratio == pytest.approx(1 / 2)
    assert params.muscle_names == MUSCLE_NAMES


def test_cost_weightings(params: ModelParameters):
    """E is diag(1/PCSA^2) by default (Eq. 7); 1/PCSA and identity are the alternatives."""
    pcsa = params.pcsa_m2 * 1e4
    assert params.cost_diagonal == pytest.approx(pcsa**-2.0)
    alt = params.with_overrides({"recruitment.cost_weighting": "force_per_pcsa"})
    assert alt.cost_diagonal == pytest.approx(1.0 / pcsa)
    ident = params.with_overrides({"recruitment.cost_weighting": "force"})
    assert ident.cost_diagonal == pytest.approx(np.ones(6))


def test_overrides_change_only_their_key(params: ModelParameters):
    """with_overrides changes the named key, revalidates, and leaves the original untouched."""
    new = params.with_overrides({"rhythm.scapular_ratio": 0.4, "muscles.MD.pcsa_cm2": 12.0})
    assert new.scapular_ratio == 0.4
    assert new.pcsa_m2[0] == pytest.approx(12e-4)
    assert params.scapular_ratio == pytest.approx(1 / 2)
    assert params.pcsa_m2[0] == pytest.approx(10e-4)
    assert new.summary()["rhythm.scapular_ratio"] == 0.4


def test_arrays_are_read_only(params: ModelParameters):
    """The stacked parameter arrays cannot be modified in place."""
    with pytest.raises(ValueError):
        params.f_max_N[0] = 1.0


def test_parse_override():
    """KEY=VALUE parses TOML values (numbers, strings) and bare strings."""
    assert parse_override("rhythm.scapular_ratio=0.5") == ("rhythm.scapular_ratio", 0.5)
    assert parse_override("reaction.force_side=insertion") == ("reaction.force_side", "insertion")
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        parse_override("rhythm.scapular_ratio")


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("rhythm.scapular_ratio", -0.1, "rhythm.scapular_ratio"),
        ("muscles.SS.pcsa_cm2", 0.0, "muscles.SS.pcsa_cm2"),
        ("muscles.MD.wrap_radius_mm", -30.0, "muscles.MD.wrap_radius_mm"),
        ("muscles.SC.insertion_mm", [0.005, 0.021, 0.005], "were metres written"),
        ("muscles.SS.wrap_radius_mm", 30.0, "inside its wrapping sphere"),
        ("recruitment.cost_weighting", "energy", "recruitment.cost_weighting"),
        ("arm.weight_N", float("nan"), "arm.weight_N"),
        ("rhythm.ratio", 0.5, "unknown parameter key 'rhythm.ratio'"),
    ],
)
def test_bad_overrides_name_the_key(params: ModelParameters, key, value, match):
    """A bad override raises ParameterError whose message names the key at fault."""
    with pytest.raises(ParameterError, match=match):
        params.with_overrides({key: value})


def test_bad_file_names_file_and_key(tmp_path):
    """A parameter file whose muscle lacks a field names the file, the muscle and the field."""
    text = default_parameters_path().read_text()
    cut = text.replace("pcsa_cm2 = 15.0\ninsertion_mm = [5.0, -21.0, 8.0]", "pcsa_cm2 = 15.0")
    assert cut != text
    bad = tmp_path / "bad.toml"
    bad.write_text(cut)
    with pytest.raises(
        ParameterError, match=r"bad\.toml.*missing parameter\(s\) 'muscles\.IS\.insertion_mm'"
    ):
        load_parameters(bad)


EIGHT = default_parameters_path().with_name("eight_muscles.toml")


def test_any_number_and_names_of_muscles_in_file_order(params: ModelParameters):
    """A file may define any muscles: their names and order are the file's, arrays follow them."""
    raw = dict(params.raw)
    src = raw["muscles"]
    raw["muscles"] = {"cuff_b": src["SC"], "Deltoid": src["MD"], "z9": src["IS"]}
    three = parameters_from_dict(raw)
    assert three.muscle_names == ("cuff_b", "Deltoid", "z9")
    assert three.n_muscles == 3
    assert three.f_max_N == pytest.approx([600.0, 400.0, 600.0])
    assert three.insertions_humerus_m.shape == (3, 3)
    assert three.wrap_centres_humerus_m == pytest.approx(np.zeros((3, 3)))


def test_sphere_centre_is_mapped_like_the_points(params: ModelParameters):
    """wrap_centre_mm is read in Table 1 axes and mm, like the points: (X, Y, Z) -> (Y, Z, X) m."""
    new = params.with_overrides({})
    raw = dict(new.raw)
    raw["muscles"] = {
        **raw["muscles"],
        "SS": {**raw["muscles"]["SS"], "wrap_centre_mm": [-1, -2, 3]},
    }
    off = parameters_from_dict(raw)
    assert off.wrap_centres_humerus_m[off.muscle_names.index("SS")] == pytest.approx(
        [-0.002, 0.003, -0.001]
    )
    raw["muscles"]["SS"]["wrap_centre_mm"] = [0, 0, 0]  # the joint centre, written out
    assert not parameters_from_dict(raw).wrap_centres_humerus_m.any()


def test_eight_muscle_example_loads_with_its_muscles():
    """The eight-muscle example keeps Table 1's five muscles and adds ISP, TMIN and TMAJ."""
    eight = load_parameters(EIGHT)
    assert eight.muscle_names == ("MD", "AD", "PD", "SS", "SC", "ISP", "TMIN", "TMAJ")
    default = load_parameters()
    for name in MUSCLE_NAMES[:5]:
        a, b = (
            eight.muscles[eight.muscle_names.index(name)],
            default.muscles[default.muscle_names.index(name)],
        )
        assert a == b
    # the split keeps the paper's total PCSA of infraspinatus + teres minor
    pcsa = dict(zip(eight.muscle_names, eight.pcsa_m2, strict=True))
    assert pcsa["ISP"] + pcsa["TMIN"] == pytest.approx(default.pcsa_m2[MUSCLE_NAMES.index("IS")])


def test_eight_muscle_example_differs_from_the_default_only_in_its_muscles():
    """The eight-muscle example's sections other than [muscles] equal the default file's.

    [model].name aside, so comparisons of the two isolate the muscle set: change both together.
    """
    eight, default = load_parameters(EIGHT).summary(), load_parameters().summary()
    strip = {"model.name"}
    same = {k: v for k, v in eight.items() if not k.startswith("muscles.") and k not in strip}
    ref = {k: v for k, v in default.items() if not k.startswith("muscles.") and k not in strip}
    assert same == ref


def test_eight_muscle_example_states_the_provenance_of_every_value():
    """Every numeric value of the example's [muscles] states its provenance.

    "Table 1", "assumed" or "derived", on its line or in the comment block just above it.
    """
    lines = EIGHT.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("[muscles."))
    words = ("Table 1", "assumed", "derived")
    checked = 0
    for i in range(start, len(lines)):
        line = lines[i]
        if "=" not in line or line.lstrip().startswith("#") or "long_name" in line:
            continue
        j = i  # the comment block just above the line
        while lines[j - 1].lstrip().startswith("#"):
            j -= 1
        above = " ".join(lines[j:i])
        assert any(w in line.partition("#")[2] or w in above for w in words), line
        checked += 1
    assert checked == 8 * 4
