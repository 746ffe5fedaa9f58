"""The sampling designs: points in the unit hypercube, one row per model run.

- ``monte-carlo``: row i is drawn by
  ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i,)))`` (the i-th child of the seed),
  so it depends on the seed and i only.
- ``latin-hypercube``: SALib's Latin hypercube (``SALib.sample.latin``) of ``samples`` rows.
- ``sobol``: SALib's Saltelli/Sobol' scheme (``SALib.sample.sobol``, first and total
  order), N (G + 2) rows for G variables; a point jitter is one group of three coordinates.

The whole matrix is a function of the spec alone (seed, sample count, variables), computed once by
the client; each chunk of work receives its rows. So a sample's inputs never depend on the number of
workers, the chunking or the order in which chunks finish.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shoulder_pin.studies.spec import StudySpec


def salib_problem(spec: StudySpec) -> dict[str, Any]:
    """The SALib problem on the unit hypercube: one name per coordinate, grouped by variable."""
    names, groups = [], []
    for var in spec.variables:
        for col in var.columns:
            names.append(col)
            groups.append(var.name)
    return {
        "num_vars": len(names),
        "names": names,
        "bounds": [[0.0, 1.0]] * len(names),
        "groups": groups,
    }


def unit_design(spec: StudySpec) -> np.ndarray:
    """The design's points, shape (spec.n_runs, spec.n_dims), in [0, 1]."""
    d = spec.n_dims
    if spec.design == "monte-carlo":
        out = np.empty((spec.n_runs, d))
        for i in range(spec.n_runs):
            seq = np.random.SeedSequence(spec.seed, spawn_key=(i,))
            out[i] = np.random.default_rng(seq).random(d)
        return out
    problem = salib_problem(spec)
    if spec.design == "latin-hypercube":
        from SALib.sample import latin

        problem = {k: v for k, v in problem.items() if k != "groups"}
        return np.asarray(latin.sample(problem, spec.samples, seed=spec.seed), dtype=float)
    from SALib.sample import sobol

    return np.asarray(
        sobol.sample(problem, spec.samples, calc_second_order=False, seed=spec.seed), dtype=float
    )


def input_values(spec: StudySpec, u: np.ndarray) -> dict[str, np.ndarray]:
    """The variables' values at unit points ``u`` (rows of :func:`unit_design`).

    Returns:
        Column name -> values, shape (len(u),), in file units (a jitter: offsets dX, dY, dZ in mm).
    """
    out: dict[str, np.ndarray] = {}
    col = 0
    for var in spec.variables:
        x = var.distribution.ppf(u[:, col : col + var.dims])
        for j, name in enumerate(var.columns):
            out[name] = np.ascontiguousarray(x[:, j])
        col += var.dims
    return out
