"""An independent second-order-cone solve of the recruitment with the glenoid border (cvxpy).

The reference writes the problem from the definitions, not from shoulder_pin's cone map: R is
Eq. 18 (m (a - g) - sum_i F_i d_i), its components on the glenoid frame's axes give the
compression R . n and the shear, and the border is the elliptic cone
|(R . e_si / tan a_si, R . e_ap / tan a_ap)| <= R . n, solved by Clarabel (an interior-point
conic solver) through cvxpy.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

if os.environ.get("CI"):
    import cvxpy as cp  # CI must run these tests: a missing package is a failure
else:
    cp = pytest.importorskip("cvxpy")

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.joint_reaction import params_glenoid_frame
from shoulder_pin.model.muscle_paths import muscle_paths


def soc_reference(res, stability=None) -> tuple[np.ndarray, np.ndarray]:
    """Per frame of a Results: the SOC optimum (Clarabel) and whether it is feasible.

    Args:
        res: an analysis (its B, M, parameters and motion give the problem).
        stability: the border (default ``res.params.stability``).

    Returns:
        F, shape (n, m) [N] (NaN where infeasible), and feasible, shape (n,).
    """
    p = res.params
    st = stability or p.stability
    paths = muscle_paths(p, res.motion.q)
    D = paths.force_directions(p.force_side)
    r0 = ArmModel(p).mass_kg * (res.com_acceleration - p.gravity_vector)
    G = params_glenoid_frame(p, res.motion.q)
    t_si, t_ap = np.tan(st.half_angles_rad)
    e, lo, hi = p.cost_diagonal, p.f_min_vector_N, p.f_max_N
    n, m = res.F.shape
    F_out = np.full((n, m), np.nan)
    feasible = np.zeros(n, dtype=bool)
    for j in range(n):
        F = cp.Variable(m)
        R = r0[j] - D[j].T @ F
        e_ap, e_si, normal = G[j].T
        shear = cp.hstack([(e_si @ R) / t_si, (e_ap @ R) / t_ap])
        problem = cp.Problem(
            cp.Minimize(cp.sum(cp.multiply(e, cp.square(F)))),
            [res.B[j] @ F == res.M[j], F >= lo, F <= hi, cp.SOC(normal @ R, shear)],
        )
        problem.solve(solver="CLARABEL")
        if problem.status == "optimal":
            F_out[j], feasible[j] = F.value, True
        else:
            assert "infeasible" in problem.status, problem.status
    return F_out, feasible
