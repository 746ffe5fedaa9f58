"""An independent second-order-cone solve of the recruitment with the glenoid border (Clarabel).

The reference writes the problem from the definitions, not from shoulder_pin's cone map or its
cutting planes: R is Eq. 18 (r0 - sum_i F_i d_i with r0 = m (a - g)), its components on the
glenoid frame's axes give the compression R . n and the shear, and the border is the elliptic cone
|(R . e_si / tan a_si, R . e_ap / tan a_ap)| <= R . n, handed to Clarabel (an interior-point
conic solver) as a second-order cone beside the moment equations and the force bounds.
"""

from __future__ import annotations

import clarabel
import numpy as np
from reference import _VARIANTS
from scipy import sparse

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.joint_reaction import params_glenoid_frame
from shoulder_pin.model.muscle_paths import muscle_paths


def _settings(equilibrate: bool) -> clarabel.DefaultSettings:
    """Tolerances 1e-10: tight for the 0.1 N comparison, reachable with the cone (1e-13 is not)."""
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.max_iter = 400
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
    s.tol_infeas_abs = s.tol_infeas_rel = 1e-10
    s.tol_ktratio = 1e-8
    s.equilibrate_enable = equilibrate
    return s


def soc_reference(res, stability=None) -> tuple[np.ndarray, np.ndarray]:
    """Per frame of a Results: the cone-constrained optimum (Clarabel) and whether it exists.

    Args:
        res: an analysis in the body formulation (its B, M, parameters and motion give the
            problem).
        stability: the border (default ``res.params.stability``).

    Returns:
        F, shape (n, m) [N] (NaN where infeasible), and feasible, shape (n,).

    Raises:
        RuntimeError: Clarabel neither solves a frame nor proves it infeasible.
    """
    p = res.params
    st = stability or p.stability
    D = muscle_paths(p, res.motion.q).force_directions(p.force_side)  # (n, m, 3)
    r0 = ArmModel(p).mass_kg * (res.com_acceleration - p.gravity_vector)
    G = params_glenoid_frame(p, res.motion.q)
    ratios = np.tan(st.half_angles_rad)
    e, lo, hi = p.cost_diagonal, p.f_min_vector_N, p.f_max_N
    n, m = res.F.shape
    K, t = np.empty((n, 3, m)), np.empty((n, 3))
    for j in range(n):
        e_ap, e_si, normal = G[j].T
        # cone slack s = (R . n, R . e_si / tan a_si, R . e_ap / tan a_ap) = t - K F
        axes = np.stack([normal, e_si / ratios[0], e_ap / ratios[1]])
        K[j], t[j] = axes @ D[j].T, axes @ r0[j]
    return cone_qp_reference(res.B, res.M, e, lo, hi, -K, t)


def cone_qp_reference(A, b, e, lo, hi, C, d) -> tuple[np.ndarray, np.ndarray]:
    """Per frame: min F^T E F s.t. A F = b, lo <= F <= hi, z = C F + d in the cone |z[1:]| <= z[0].

    Args:
        A: (n, k, m); b: (n, k); e, lo, hi: (m,) or (n, m); C: (n, 1 + q, m); d: (n, 1 + q).

    Returns:
        F, shape (n, m) (NaN where infeasible), and feasible, shape (n,).

    Raises:
        RuntimeError: Clarabel neither solves a frame nor proves it infeasible.
    """
    n, k, m = A.shape
    e, lo, hi = (np.broadcast_to(x, (n, m)) for x in (e, lo, hi))
    F_out = np.full((n, m), np.nan)
    feasible = np.zeros(n, dtype=bool)
    for j in range(n):
        seen = []
        for scaling, equilibrate in _VARIANTS:  # F = scale * u, as reference_qp tries them
            scale = {
                "sqrt_e": 1.0 / np.sqrt(e[j]),
                "f_max": np.maximum(np.abs(hi[j]), 1.0),
                "one": np.ones(m),
            }[scaling]
            Pd = 2.0 * e[j] * scale**2
            rows = [A[j] * scale, np.eye(m), -np.eye(m), -C[j] * scale]
            rhs = [b[j], hi[j] / scale, -lo[j] / scale, d[j]]
            cones = [
                clarabel.ZeroConeT(k),
                clarabel.NonnegativeConeT(2 * m),
                clarabel.SecondOrderConeT(C.shape[1]),
            ]
            out = clarabel.DefaultSolver(
                sparse.csc_matrix(np.diag(Pd / Pd.max())),
                np.zeros(m),
                sparse.csc_matrix(np.concatenate(rows)),
                np.concatenate(rhs),
                cones,
                _settings(equilibrate),
            ).solve()
            seen.append(str(out.status))
            if out.status == clarabel.SolverStatus.Solved:
                F_out[j], feasible[j] = np.asarray(out.x) * scale, True
                break
            if out.status == clarabel.SolverStatus.PrimalInfeasible:
                break
        else:
            raise RuntimeError(f"frame {j}: Clarabel could not judge it ({', '.join(seen)})")
    return F_out, feasible
