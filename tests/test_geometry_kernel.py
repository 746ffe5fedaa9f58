"""Tests of the compiled muscle geometry (numba, the ``fast`` extra) against the NumPy path.

The compiled kernel fuses the rotations, the wrapping and B, W per frame; the NumPy path
(:func:`shoulder_pin.model.wrapping.wrap_sphere`, :func:`moment_arms`) is the reference. Where the
kernel does not apply (off-centre spheres, a collinear pose, a point inside its sphere) the NumPy
path must run instead, and the package must run without numba at all.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from shoulder_pin.errors import WrappingError
from shoulder_pin.model import geometry_kernel
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import load_parameters, parameters_from_dict
from shoulder_pin.paper.movements import MOVEMENTS, builtin_motion

if os.environ.get("CI"):
    import numba  # noqa: F401  (CI installs the fast extra: the compiled path must be tested)
else:
    pytest.importorskip("numba")


def _both(params, q):
    fast = muscle_paths(params, q, kernel="numba")
    ref = muscle_paths(params, q, kernel="numpy")
    return fast, ref


def _assert_equal_paths(fast, ref):
    assert fast.compiled is not None and ref.compiled is None
    assert np.array_equal(fast.wrapped, ref.wrapped)
    c = fast.compiled
    compiled = {"length": c.length, "arc_angle": c.arc, f"direction_{c.side}": c.direction}
    for name in compiled:
        a, b = compiled[name], getattr(ref.wrap, name)
        assert a.shape == b.shape, name
        scale = max(float(np.max(np.abs(b))), 1e-300)
        assert np.max(np.abs(a - b)) <= 1e-13 * scale, name
    assert np.max(np.abs(fast.lengths_m - ref.lengths_m)) <= 1e-13 * np.max(ref.lengths_m)
    for side in ("origin", "insertion"):
        assert np.allclose(
            fast.force_directions(side), ref.force_directions(side), rtol=0, atol=1e-15
        )
    arms_fast, arms_ref = moment_arms(fast), moment_arms(ref)
    for name in ("B", "W", "P"):
        a, b = getattr(arms_fast, name), getattr(arms_ref, name)
        assert a.shape == b.shape, name
        assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(b)), name
    # the full wrap (tangent points, normals) computed on demand is the NumPy path's
    for name in ("normal", "tangent_origin", "tangent_insertion", "origin", "insertion"):
        assert np.array_equal(getattr(fast.wrap, name), getattr(ref.wrap, name)), name
    end_fast, end_ref = fast.end_state(), ref.end_state()
    assert np.array_equal(end_fast.normal, end_ref.normal)
    assert np.array_equal(end_fast.wrapped, end_ref.wrapped)


@pytest.mark.parametrize("name", list(MOVEMENTS))
def test_compiled_geometry_equals_the_numpy_path_on_the_paper_movements(name):
    """On each paper movement every path field, B and W agree to 1e-13 (relative)."""
    params = load_parameters()
    _assert_equal_paths(*_both(params, builtin_motion(name, n_frames=400).q))


def test_compiled_geometry_equals_the_numpy_path_on_random_poses():
    """On 5 000 random poses (a rhythm of 1/3, either force side) the paths agree field by field."""
    rng = np.random.default_rng(7)
    q = np.column_stack(
        [rng.uniform(-np.pi, np.pi, 5000), rng.uniform(-np.pi, 0.0, 5000), rng.uniform(-2, 2, 5000)]
    )
    for params in (
        load_parameters(),
        load_parameters().with_overrides({"rhythm.scapular_ratio": 1 / 3}),
        load_parameters().with_overrides({"reaction.force_side": "insertion"}),
    ):
        _assert_equal_paths(*_both(params, q))


def test_off_centre_spheres_take_the_numpy_path():
    """A parameter set with an off-centre sphere is computed by the NumPy path (no kernel)."""
    raw = dict(load_parameters().raw)
    raw["muscles"] = {
        name: {**node, **({"wrap_centre_mm": [-5.0, 2.0, 4.0]} if name == "SS" else {})}
        for name, node in raw["muscles"].items()
    }
    off = parameters_from_dict(raw)
    q = builtin_motion("slow-abduction", n_frames=50).q
    fast = muscle_paths(off, q, kernel="numba")
    ref = muscle_paths(off, q, kernel="numpy")
    assert fast.compiled is None
    assert np.array_equal(fast.lengths_m, ref.lengths_m)


def test_a_frame_that_is_not_finite_is_named_whichever_kernel():
    """A NaN angle at frame 7 raises the same WrappingError, naming frame 7, from both kernels."""
    params = load_parameters()
    q = builtin_motion("slow-abduction", n_frames=20).q.copy()
    q[7, 1] = np.nan
    messages = []
    for kernel in ("numba", "numpy"):
        with pytest.raises(WrappingError, match=r"sample \(7, 0\)") as err:
            muscle_paths(params, q, kernel=kernel)
        messages.append(str(err.value))
    assert messages[0] == messages[1]


def test_without_numba_auto_runs_numpy_and_numba_is_refused(monkeypatch):
    """With numba missing, kernel="auto" gives the NumPy path and "numba" a clear error."""
    monkeypatch.setattr(geometry_kernel, "numba_available", lambda: False)
    q = builtin_motion("slow-abduction", n_frames=30).q
    params = load_parameters()
    assert muscle_paths(params, q, kernel="auto").compiled is None
    with pytest.raises(ValueError, match=r"shoulder-pin\[fast\]"):
        muscle_paths(params, q, kernel="numba")
    with pytest.raises(ValueError, match="kernel 'cuda'"):
        muscle_paths(params, q, kernel="cuda")
