"""The study spec, its distributions and designs (studies.spec, .distributions, .design)."""

from __future__ import annotations

import copy
import importlib
import os
import sys

import numpy as np
import pytest
from scipy import special

from shoulder_pin.errors import StudySpecError
from shoulder_pin.studies import example_spec_text, load_spec, spec_from_dict
from shoulder_pin.studies.distributions import Distribution

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _need(name: str):
    """Under CI the studies extra is installed and its tests must run; elsewhere they may skip."""
    if os.environ.get("CI"):
        return importlib.import_module(name)
    return pytest.importorskip(name)


BASE = {
    "study": {"samples": 8, "seed": 3, "chunk_size": 3},
    "movements": [{"name": "slow-abduction", "frames": 30}],
    "parameters": {
        "body.weight_N": {"distribution": "uniform", "min": 600.0, "max": 900.0},
        "muscles.*.pcsa_cm2": {
            "distribution": "lognormal",
            "median": 1.0,
            "sigma": 0.1,
            "relative": True,
        },
        "muscles.MD.origin_mm": {"distribution": "jitter", "sd_mm": 1.0},
    },
}


def _spec(**changes):
    raw = copy.deepcopy(BASE)
    for path, value in changes.items():
        node = raw
        *parents, last = path.split("__")
        for p in parents:
            node = node[int(p)] if isinstance(node, list) else node.setdefault(p, {})
        if value is None:
            del node[last]
        else:
            node[last] = value
    return raw


def test_the_example_spec_is_valid_and_commented():
    """The spec printed by --example loads as is, and explains its keys in comments."""
    text = example_spec_text()
    spec = spec_from_dict(tomllib.loads(text))
    assert spec.samples >= 1 and spec.variables and spec.movements
    assert text.count("#") > 10


def test_muscle_shorthands_expand_per_muscle_or_in_common(params):
    """muscles.*.KEY is one variable per muscle; muscles.all.KEY is one variable on every muscle."""
    spec = spec_from_dict(BASE)
    names = [v.name for v in spec.variables]
    assert names[1 : 1 + params.n_muscles] == [f"muscles.{m}.pcsa_cm2" for m in params.muscle_names]
    common = _spec(**{"parameters__muscles.*.pcsa_cm2": None})
    common["parameters"]["muscles.all.pcsa_cm2"] = BASE["parameters"]["muscles.*.pcsa_cm2"]
    spec = spec_from_dict(common)
    (var,) = [v for v in spec.variables if v.name == "muscles.all.pcsa_cm2"]
    assert var.targets == tuple(f"muscles.{m}.pcsa_cm2" for m in params.muscle_names)
    over = var.overrides(np.array([2.0]), spec.params)
    assert over["muscles.SC.pcsa_cm2"] == pytest.approx(2.0 * params.pcsa_m2[4] * 1e4)


def test_a_point_jitter_offsets_the_point_in_the_files_axes(params):
    """A jitter adds its offset [mm] to the point as written in the parameter file."""
    spec = spec_from_dict(BASE)
    var = spec.variables[-1]
    assert var.columns == tuple(f"muscles.MD.origin_mm.{a}" for a in ("dX", "dY", "dZ"))
    base = params.raw["muscles"]["MD"]["origin_mm"]
    over = var.overrides(np.array([1.0, -2.0, 0.5]), spec.params)
    assert over["muscles.MD.origin_mm"] == [base[0] + 1.0, base[1] - 2.0, base[2] + 0.5]


BAD = [
    ({"study__samples": 0}, "study.samples"),
    ({"study__sample": 3}, "study.sample"),
    ({"study__design": "grid"}, "study.design"),
    ({"study__design": "sobol", "study__samples": 12}, "study.samples"),
    ({"study__chunk_size": 2.5}, "study.chunk_size"),
    ({"study__angles_deg": [45, "x"]}, "study.angles_deg"),
    ({"movements": []}, "movements"),
    ({"movements__0__name": "cartwheel"}, "movements[0].name"),
    ({"movements__0__frames": 1}, "movements[0].frames"),
    (
        {"parameters__body.weight_N__distribution": "beta"},
        'parameters."body.weight_N".distribution',
    ),
    ({"parameters__body.weight_N__max": 500.0}, 'parameters."body.weight_N".max'),
    ({"parameters__body.weight_N__mean": 5.0}, 'parameters."body.weight_N".mean'),
    ({"parameters__body.weight_N__min": 1.0}, 'parameters."body.weight_N"'),
    ({"parameters__muscles.*.pcsa_cm2__sigma": -0.1}, 'parameters."muscles.*.pcsa_cm2".sigma'),
    ({"parameters__muscles.MD.origin_mm__distribution": "uniform"}, "muscles.MD.origin_mm"),
    ({"parameters__arm.colour": {"distribution": "uniform", "min": 0, "max": 1}}, "arm.colour"),
    ({"parameters__model.name": {"distribution": "uniform", "min": 0, "max": 1}}, "model.name"),
    (
        {"parameters__muscles.MD.pcsa_cm2": {"distribution": "uniform", "min": 5, "max": 9}},
        "muscles.MD.pcsa_cm2",
    ),
    (
        {
            "parameters__load.mass_kg": {"distribution": "uniform", "min": 0, "max": 2},
            "movements__0__load_kg": 1.0,
        },
        'parameters."load.mass_kg"',
    ),
    ({"base__rhythm.scapular_ratio": 5.0}, "base.rhythm.scapular_ratio"),
    ({"study__angles_deg": [170.0]}, "study.angles_deg"),
]


@pytest.mark.parametrize(("change", "key"), BAD, ids=[k for _, k in BAD])
def test_a_bad_spec_is_a_one_line_error_naming_the_key(change, key):
    """Each malformed spec raises StudySpecError, one line, naming the key at fault."""
    _need("pyarrow")  # angles are checked against the motions when the study's plan is made
    from shoulder_pin.studies.run import make_plan

    with pytest.raises(StudySpecError) as err:
        make_plan(spec_from_dict(_spec(**change), source="bad.toml"))
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith("bad.toml: ")
    assert key in message


def test_a_spec_file_that_is_not_toml_is_named(tmp_path):
    """An unreadable or non-TOML spec file is an error naming the file."""
    path = tmp_path / "s.toml"
    path.write_text("[study\n")
    with pytest.raises(StudySpecError, match=r"s\.toml"):
        load_spec(path)
    with pytest.raises(StudySpecError, match=r"missing\.toml"):
        load_spec(tmp_path / "missing.toml")


@pytest.mark.parametrize(
    "dist",
    [
        Distribution("uniform", {"min": 2.0, "max": 5.0}),
        Distribution("normal", {"mean": 1.0, "sd": 2.0, "min": -1.0, "max": 6.0}),
        Distribution("lognormal", {"median": 3.0, "sigma": 0.4}),
        Distribution("lognormal", {"median": 3.0, "sigma": 0.4, "min": 2.0, "max": 4.0}),
    ],
    ids=lambda d: d.describe(),
)
def test_inverse_cdfs_are_monotone_and_stay_in_their_support(dist):
    """The inverse CDF is non-decreasing on [0, 1], finite, within [min, max] when bounded."""
    u = np.linspace(0.0, 1.0, 2001)
    x = dist.ppf(u)
    assert np.all(np.isfinite(x)) and np.all(np.diff(x) >= 0)
    lo, hi = dist.args.get("min", 0.0), dist.args.get("max", np.inf)
    assert np.all((x >= lo) & (x <= hi))
    if dist.kind == "lognormal" and "min" not in dist.args:
        assert dist.ppf(np.array([0.5]))[0] == pytest.approx(3.0, rel=1e-12)
    if dist.kind == "uniform":
        np.testing.assert_allclose(x[1:-1], 2.0 + 3.0 * u[1:-1], rtol=1e-14)


def test_a_truncated_normal_has_the_truncated_mean():
    """The mean of ppf over a fine grid equals the truncated normal's mean (closed form)."""
    d = Distribution("normal", {"mean": 1.0, "sd": 2.0, "min": -1.0, "max": 6.0})
    x = d.ppf((np.arange(20_000) + 0.5) / 20_000)
    a, b = -1.0, 2.5  # the bounds in standard deviations from the mean

    def pdf(z):
        return np.exp(-0.5 * z * z) / np.sqrt(2 * np.pi)

    exact = 1.0 + 2.0 * (pdf(a) - pdf(b)) / (special.ndtr(b) - special.ndtr(a))
    assert x.mean() == pytest.approx(exact, rel=1e-4)


def test_monte_carlo_rows_depend_only_on_seed_and_index():
    """Sample i's inputs are the same whatever the sample count; another seed changes them."""
    from shoulder_pin.studies.design import unit_design

    a = unit_design(spec_from_dict(_spec(study__samples=5)))
    b = unit_design(spec_from_dict(_spec(study__samples=11)))
    c = unit_design(spec_from_dict(_spec(study__samples=5, study__seed=4)))
    assert np.array_equal(a, b[:5])
    assert not np.any(a == c)


def test_latin_hypercube_puts_one_sample_in_each_stratum():
    """Each coordinate of SALib's Latin hypercube has exactly one point per 1/N stratum."""
    _need("SALib")
    from shoulder_pin.studies.design import unit_design

    u = unit_design(spec_from_dict(_spec(study__samples=16, study__design="latin-hypercube")))
    assert u.shape == (16, 1 + 6 + 3)
    for j in range(u.shape[1]):
        assert sorted(np.floor(u[:, j] * 16).astype(int)) == list(range(16))


def test_sobol_design_has_saltelli_structure():
    """N (G + 2) rows; the AB_j block equals A except in group j's columns, taken from B."""
    _need("SALib")
    from shoulder_pin.studies.design import unit_design

    spec = spec_from_dict(_spec(study__samples=8, study__design="sobol"))
    u = unit_design(spec)
    groups = len(spec.variables)
    assert u.shape == (8 * (groups + 2), spec.n_dims)
    blocks = u.reshape(8, groups + 2, spec.n_dims)
    A, B = blocks[:, 0], blocks[:, -1]
    col = 0
    for j, var in enumerate(spec.variables):
        AB = blocks[:, 1 + j]
        own = slice(col, col + var.dims)
        assert np.array_equal(AB[:, own], B[:, own])
        rest = np.ones(spec.n_dims, bool)
        rest[own] = False
        assert np.array_equal(AB[:, rest], A[:, rest])
        col += var.dims


def test_the_cli_prints_the_example_spec(capsys):
    """`shoulder-pin study --example` prints the packaged example, which is a valid spec."""
    from shoulder_pin.cli import main

    assert main(["study", "--example"]) == 0
    out = capsys.readouterr().out
    assert out == example_spec_text()
    spec_from_dict(tomllib.loads(out))


def test_the_cli_reports_a_bad_spec_in_one_line(tmp_path, capsys):
    """A bad spec file exits with 2 and one stderr line naming the file and the key; no output."""
    _need("distributed")
    _need("pyarrow")
    _need("SALib")
    from shoulder_pin.cli import main

    path = tmp_path / "bad.toml"
    path.write_text(
        '[study]\nsamples = 4\n[[movements]]\nname = "slow-abduction"\n'
        '[parameters."body.weight_N"]\ndistribution = "uniform"\nmin = 900.0\nmax = 600.0\n'
    )
    assert main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "bad.toml" in err and 'parameters."body.weight_N".max' in err
    assert not (tmp_path / "out").exists()
    assert main(["study", str(path)]) == 2
    assert "--out" in capsys.readouterr().err
