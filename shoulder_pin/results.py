"""The results of an analysis: one tidy table per movement, with a status per frame.

Columns (see :data:`BASE_COLUMNS` and :meth:`Results.columns`): time and angles, generalized
forces Q, moment arms W in mm (the paper's sign: a negative theta row elevates), muscle forces in N
and in % of F_max, the joint reaction R in N (fixed frame) and in % body weight, and the status of
the frame (``solved`` or ``infeasible``; see :mod:`shoulder_pin.solve.recruitment`).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shoulder_pin.errors import InfeasibleRecruitmentError
from shoulder_pin.model.glenoid import GlenoidMeasures, glenoid_measures
from shoulder_pin.model.joint_reaction import params_glenoid_frame
from shoulder_pin.model.moment_arms import ROWS
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.model.stability_parameters import StabilityParameters
from shoulder_pin.solve.cone import ConeReport
from shoulder_pin.solve.recruitment import INFEASIBLE, METHODS, SOLVED, STATUSES, Recruitment
from shoulder_pin.summary import (
    Summary,
    format_frame_ranges,
    frame_ranges,
    summarize,
)

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

BASE_COLUMNS: tuple[str, ...] = (
    "time_s",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "elevation_deg",
    "Q_phi_Nm",
    "Q_theta_Nm",
    "Q_psi_Nm",
)

TEXT_COLUMN_VALUES: dict[str, tuple[str, ...]] = {
    "status": tuple(sorted(STATUSES)),
    "method": tuple(sorted(METHODS)),
    "constraint_form": ("body", "euler"),
}
"""The text columns of :meth:`Results.columns` and every value each can take (sorted)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Results:
    """Everything computed along one motion.

    Attributes:
        motion: the input motion.
        params: the parameters used.
        formulation: ``"body"`` (M = B F) or ``"euler"`` (Q = W F), the constraint solved.
        Q: generalized forces, shape (n, 3) [N m]: RNEA on the Euler chain (``euler``) or P M
            (``body``; the two are equal to 1e-9 N m, see tests/test_arm_model.py).
        M: muscle moment in the humerus frame by RNEA on the spherical joint, shape (n, 3) [N m].
        W: moment arms P B, shape (n, 3, m) [m]; B: body-frame moment arms, shape (n, 3, m) [m].
        lengths_m: path lengths, shape (n, m) [m]; wrapped: wrap state, shape (n, m).
        recruitment: forces and per-frame status.
        R: joint reaction (scapula on humerus, fixed frame), shape (n, 3) [N].
        glenoid_angle_deg: angle of R to the outward glenoid normal, shape (n,) [deg].
        glenoid: where R points on the glenoid (angles, stability ratio, margin to the border of
            ``params.stability``), per frame.
        com_acceleration: of arm + load, shape (n, 3) [m/s^2].
        constraint_form: per frame, the constraint solved: ``"body"`` (B F = M) or ``"euler"``
            (W F = Q), shape (n,).
        wrap_end_state: the muscle paths' state at the last frame (to continue the sequence in
            the next chunk, see :func:`shoulder_pin.pipeline.analyze_chunks`); None if unknown.
        tau_elbow: a segmented arm's joint torques (elbow_flexion, pro_sup), shape (n, 2)
            [N m], by RNEA over the chain: what the elbow's muscles (not in the model) provide;
            None for the rigid arm.
        arm_notes: how the arm's dynamics were computed (the elbow's source, external loads),
            for the metadata.
        cone: in ``stability.mode = "constraint"``, how the border was met (cuts per frame,
            frames infeasible only with the border); else None.
    """

    motion: Motion
    params: ModelParameters
    formulation: str
    Q: np.ndarray
    M: np.ndarray
    W: np.ndarray
    B: np.ndarray
    lengths_m: np.ndarray
    wrapped: np.ndarray
    recruitment: Recruitment
    R: np.ndarray
    glenoid_angle_deg: np.ndarray
    glenoid: GlenoidMeasures
    com_acceleration: np.ndarray
    constraint_form: np.ndarray
    wrap_end_state: Any = None
    tau_elbow: np.ndarray | None = None
    arm_notes: tuple[str, ...] = ()
    cone: ConeReport | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return self.motion.n_frames

    @property
    def F(self) -> np.ndarray:
        """Muscle forces, shape (n, m) [N]."""
        return self.recruitment.F

    @property
    def status(self) -> np.ndarray:
        """Per-frame status, shape (n,)."""
        return self.recruitment.status

    @property
    def F_pct_max(self) -> np.ndarray:
        """Muscle forces in % of F_max, shape (n, m) [%]."""
        return 100.0 * self.F / self.params.f_max_N

    @property
    def R_bw_pct(self) -> np.ndarray:
        """|R| in % body weight, shape (n,) [%]."""
        return 100.0 * np.linalg.norm(self.R, axis=1) / self.params.body_weight_N

    def columns(self) -> dict[str, np.ndarray]:
        """The results table as ordered columns (the CSV schema), SI units with degrees labelled."""
        names = self.params.muscle_names
        base = (self.motion.time_s, *self.motion.q.T, self.motion.elevation_deg(), *self.Q.T)
        cols: dict[str, np.ndarray] = dict(zip(BASE_COLUMNS, base, strict=True))
        for r, row in enumerate(ROWS):
            for m, name in enumerate(names):
                cols[f"W_{row}_{name}_mm"] = 1e3 * self.W[:, r, m]
        for m, name in enumerate(names):
            cols[f"F_{name}_N"] = self.F[:, m]
        for m, name in enumerate(names):
            cols[f"F_{name}_pct_max"] = self.F_pct_max[:, m]
        for i, axis in enumerate("xyz"):
            cols[f"R_{axis}_N"] = self.R[:, i]
        cols["R_bw_pct"] = self.R_bw_pct
        cols["status"] = self.status.astype(str)
        # Extra columns: diagnostics and the body-frame quantities.
        cols["R_glenoid_angle_deg"] = self.glenoid_angle_deg
        cols["R_glenoid_si_deg"] = np.degrees(self.glenoid.si_rad)
        cols["R_glenoid_ap_deg"] = np.degrees(self.glenoid.ap_rad)
        cols["stability_ratio"] = self.glenoid.stability_ratio
        cols["stability_margin_deg"] = np.degrees(self.glenoid.margin_rad)
        for i, axis in enumerate("xyz"):
            cols[f"M_{axis}_Nm"] = self.M[:, i]
        cols["residual_Nm"] = self.recruitment.residual_norm_Nm
        cols["method"] = self.recruitment.solution_kind
        cols["constraint_form"] = self.constraint_form.astype(str)
        for m, name in enumerate(names):
            cols[f"L_{name}_mm"] = 1e3 * self.lengths_m[:, m]
        for m, name in enumerate(names):
            cols[f"wrapped_{name}"] = self.wrapped[:, m].astype(float)
        if self.tau_elbow is not None:
            elbow = self.motion.q_elbow
            for j, joint in enumerate(("elbow_flexion", "pro_sup")):
                angle = np.zeros(self.n_frames) if elbow is None else elbow[:, j]
                cols[f"{joint}_deg"] = np.degrees(angle)
                cols[f"tau_{joint}_Nm"] = self.tau_elbow[:, j]
        return cols

    def to_dataframe(self, long: bool = False) -> pd.DataFrame:
        """The results as a pandas DataFrame (needs the ``pandas`` extra).

        Args:
            long: False: the wide table of :meth:`columns` (one row per frame). True: a tidy table,
                one row per frame and muscle, with ``frame``, ``time_s``, ``elevation_deg``,
                ``status``, ``R_bw_pct``, ``muscle`` and the muscle's ``F_N``, ``F_pct_max``,
                ``L_mm``, ``W_phi_mm``, ``W_theta_mm``, ``W_psi_mm``, ``wrapped``.

        Returns:
            The DataFrame, units in the column names; ``attrs["metadata"]`` holds the provenance
            (:meth:`metadata`) and ``attrs["codes"]`` the values of the text columns.
        """
        import pandas as pd

        if not long:
            df = pd.DataFrame(self.columns())
        else:
            n, m = self.n_frames, self.params.n_muscles
            per_frame = {
                "frame": np.arange(n),
                "time_s": self.motion.time_s,
                "elevation_deg": self.motion.elevation_deg(),
                "status": self.status.astype(str),
                "R_bw_pct": self.R_bw_pct,
            }
            df = pd.DataFrame({k: np.repeat(v, m) for k, v in per_frame.items()})
            df["muscle"] = np.tile(np.array(self.params.muscle_names), n)
            df["F_N"] = self.F.reshape(-1)
            df["F_pct_max"] = self.F_pct_max.reshape(-1)
            df["L_mm"] = 1e3 * self.lengths_m.reshape(-1)
            for r, row in enumerate(ROWS):
                df[f"W_{row}_mm"] = 1e3 * self.W[:, r, :].reshape(-1)
            df["wrapped"] = self.wrapped.reshape(-1).astype(bool)
        df.attrs["metadata"] = self.metadata()
        df.attrs["codes"] = {k: list(v) for k, v in TEXT_COLUMN_VALUES.items()}
        return df

    def to_csv(self, path: str | os.PathLike[str], *, force: bool = False) -> Path:
        """Write :meth:`columns` as a plain CSV, the provenance in ``<path>.json`` beside it.

        ``pandas.read_csv(path)`` reads it with default options; the numbers are exact (repr).

        Raises:
            OutputExistsError: a file exists and ``force`` is False (nothing written).
        """
        from shoulder_pin.io.csv_table import write_table_csv

        return write_table_csv(
            path, self.columns(), metadata=self.metadata(), codes=TEXT_COLUMN_VALUES, force=force
        )

    def to_sto(self, path: str | os.PathLike[str], *, force: bool = False) -> Path:
        """Write :meth:`columns` as an OpenSim Storage file (radians), provenance in ``.json``.

        Text columns become ``X_code`` columns with the fixed codes of
        :data:`TEXT_COLUMN_VALUES` (the same in every file); OpenSim reads every header value back
        unchanged; the full provenance is in ``<path>.json``.

        Raises:
            OutputExistsError: a file exists and ``force`` is False (nothing written).
        """
        from shoulder_pin.io.storage import write_sto

        return write_sto(
            path,
            self.columns(),
            name=Path(path).stem,
            in_degrees=False,
            metadata=self.metadata(),
            levels=TEXT_COLUMN_VALUES,
            force=force,
        )

    def __repr__(self) -> str:
        s = self.summary()
        return (
            f"Results(motion={self.motion.name!r}, frames={self.n_frames},"
            f" muscles={list(self.params.muscle_names)}, solved={s.n_solved},"
            f" infeasible={s.n_infeasible}, failed={s.n_failed},"
            f" max_R={s.max_R_bw_pct:.1f} % BW at {s.elevation_at_max_deg:.0f} deg)"
        )

    @property
    def unstable(self) -> np.ndarray:
        """Frames feasible without the glenoid border but not with it (best effort), shape (n,)."""
        if self.cone is None:
            return np.zeros(self.n_frames, dtype=bool)
        return self.cone.cone_infeasible & (self.status == INFEASIBLE)

    def glenoid_measures_for(self, stability: StabilityParameters) -> GlenoidMeasures:
        """Where R points relative to another border (e.g. a free run's R against a cone)."""
        frame = params_glenoid_frame(self.params, self.motion.q)
        return glenoid_measures(self.R, frame, stability)

    def summary(self) -> Summary:
        """Headline numbers: maximum reaction (all frames, and solved frames only) and counts."""
        out = summarize(
            self.R_bw_pct,
            self.motion.elevation_deg(),
            self.motion.time_s,
            self.status,
            self.recruitment.residual_norm_Nm,
            self.recruitment.n_qp,
        )
        margin = np.degrees(self.glenoid.margin_rad)
        return dataclasses.replace(
            out,
            stability_mode=self.params.stability.mode,
            n_unstable=int(self.unstable.sum()),
            n_outside_border=int(np.sum(~self.glenoid.inside)),
            n_towards_glenoid=int(np.sum(self.glenoid.angle_rad < np.pi / 2)),
            min_stability_margin_deg=float(margin.min()),
        )

    def unsolved_error(self) -> InfeasibleRecruitmentError | None:
        """The error that strict callers raise when some frames are not solved, else None.

        Its message names the motion, the infeasible and failed frames, their elevation range and
        the largest residual; ``frames`` and ``residual_Nm`` list every such frame.
        """
        bad = np.flatnonzero(self.status != SOLVED)
        if bad.size == 0:
            return None
        elev = self.motion.elevation_deg()
        res = self.recruitment.residual_norm_Nm
        parts = []
        border = self.unstable
        for label, sel in (
            ("infeasible", (self.status == INFEASIBLE) & ~border),
            ("infeasible only with the glenoid border", (self.status == INFEASIBLE) & border),
            ("failed (not verified)", (self.status != SOLVED) & (self.status != INFEASIBLE)),
        ):
            if sel.any():
                where = format_frame_ranges(frame_ranges(np.flatnonzero(sel)))
                parts.append(
                    f"{int(sel.sum())} {label} ({where},"
                    f" elevation {elev[sel].min():.0f}-{elev[sel].max():.0f} deg)"
                )
        worst = float(np.degrees(self.glenoid.margin_rad[border].min())) if border.any() else 0.0
        return InfeasibleRecruitmentError(
            f"motion {self.motion.name!r}: {bad.size} of {self.n_frames} frames not solved,"
            f" {' and '.join(parts)}: no muscle forces within [F_min, F_max] were found that"
            " produce the required moment"
            + (" with the reaction inside the glenoid border" if border.any() else "")
            + f" (max residual {res[bad].max():.3g} N m"
            + (f", worst margin to the border {worst:.3g} deg" if border.any() else "")
            + "); without strict the best-effort forces are returned with their status",
            frames=[int(k) for k in bad],
            residual_Nm=[float(res[k]) for k in bad],
        )

    def metadata(self) -> dict[str, Any]:
        """Provenance for files: motion, formulation and every parameter in force."""
        return run_metadata(self.motion, self.params, self.formulation, self.arm_notes)


def run_metadata(
    motion: Motion, params: ModelParameters, formulation: str, arm_notes: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Provenance for files: motion (and its metadata), formulation, every parameter in force.

    ``arm_notes`` (:func:`shoulder_pin.pipeline.arm_notes`: the elbow's source, external loads)
    are added as ``arm_notes`` when there are any.
    """
    return {
        "motion": motion.name,
        "motion_metadata": dict(motion.metadata),
        "formulation": formulation,
        "parameters_source": params.source,
        "parameters": params.summary(),
        **({"arm_notes": list(arm_notes)} if arm_notes else {}),
    }
