"""The qualitative statements of sections 3.2-3.5 of the paper, each checked with its evidence."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from shoulder_pin.results import Results


def _at_elevations(res: Results, values: np.ndarray, elev: np.ndarray) -> np.ndarray:
    e = res.motion.elevation_deg()
    return np.interp(elev, e, values)


def _check(section: str, statement: str, passed: bool, evidence: str) -> dict[str, Any]:
    """One check; ``passed`` is None where its evidence could not be computed (a nan in it)."""
    if "nan" in evidence:
        return {
            "section": section,
            "statement": statement,
            "passed": None,
            "evidence": f"not evaluated (too few frames, or no solved frames): {evidence}",
        }
    return {
        "section": section,
        "statement": statement,
        "passed": bool(passed),
        "evidence": evidence,
    }


def _not_applicable(
    section: str, statement: str, missing: Sequence[str], names: Sequence[str]
) -> dict[str, Any]:
    """A statement about muscles the model lacks: ``passed`` None, said so in the evidence."""
    return {
        "section": section,
        "statement": statement,
        "passed": None,
        "evidence": f"not applicable: no muscle named {' or '.join(missing)} in this model"
        f" ({len(names)} muscles)",
    }


def _max(values: np.ndarray) -> float:
    """The maximum, or nan for an empty selection (few frames, no solved frame)."""
    return float(np.max(values)) if np.size(values) else math.nan


def qualitative_checks(runs: Mapping[str, Results]) -> list[dict[str, Any]]:
    """The qualitative statements of sections 3.2-3.5, each checked with its evidence.

    A statement whose evidence cannot be computed (``--frames 2``, or no solved frame) is
    reported with ``passed`` None, never as a crash. A statement about named muscles applies when
    the model has every muscle it names (by name); otherwise ``passed`` is None too and its
    evidence starts with "not applicable" (never a pass or a fail).

    Returns:
        One dict per statement: ``section``, ``statement``, ``passed`` (True, False or None) and
        ``evidence`` (text).
    """
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # corrcoef of a constant: nan, said so
        return _qualitative_checks(runs)


def _qualitative_checks(runs: Mapping[str, Results]) -> list[dict[str, Any]]:
    slow, rot = runs["slow-abduction"], runs["slow-abduction-rotation"]
    fast, vivo = runs["fast-abduction"], runs["invivo-abduction"]
    names = slow.params.muscle_names
    ix = {n: i for i, n in enumerate(names)}
    checks = []

    def muscle_check(
        section: str,
        statement: str,
        needed: tuple[str, ...],
        body: Callable[[], tuple[bool, str]],
    ) -> None:
        """Append the check, or "not applicable" when the model lacks a muscle it names."""
        missing = [n for n in needed if n not in ix]
        if missing:
            checks.append(_not_applicable(section, statement, missing, names))
        else:
            checks.append(_check(section, statement, *body()))

    e = slow.motion.elevation_deg()
    moving = e > 5.0
    below = e < 90.0
    arm_moment = np.sin(np.radians(e))

    def md_dominates() -> tuple[bool, str]:
        top = np.argmax(slow.F[moving], axis=1)
        share = float(np.mean(top == ix["MD"])) if top.size else math.nan
        return (
            share >= 0.8,
            f"MD has the largest force on {100 * share:.0f} % of frames above 5 deg",
        )

    def adpd_inactive() -> tuple[bool, str]:
        adpd = _max(slow.F_pct_max[below][:, [ix["AD"], ix["PD"]]])
        return (
            adpd < 15.0,
            f"max AD/PD force below 90 deg: {adpd:.1f} % of F_max (threshold 15 %)",
        )

    def cuff_sinusoidal() -> tuple[bool, str]:
        corr = {
            n: float(np.corrcoef(slow.F[:, ix[n]], arm_moment)[0, 1]) for n in ("SS", "SC", "IS")
        }
        return min(corr.values()) > 0.9, "correlation with sin(elevation): " + ", ".join(
            f"{n} {c:.2f}" for n, c in corr.items()
        )

    muscle_check("3.2", "In slow abduction the MD is the dominant muscle", ("MD",), md_dominates)
    muscle_check("3.2", "AD and PD are almost inactive below 90 deg", ("AD", "PD"), adpd_inactive)
    muscle_check(
        "3.2",
        "SS, SC and IS follow the sinusoidal shape of the arm-weight moment",
        ("SS", "SC", "IS"),
        cuff_sinusoidal,
    )
    c_r = float(np.corrcoef(slow.R_bw_pct, arm_moment)[0, 1])
    checks.append(
        _check(
            "3.2",
            "The reaction follows the sinusoidal shape of the arm-weight moment",
            c_r > 0.9,
            f"correlation of |R| with sin(elevation): {c_r:.2f}",
        )
    )

    def peak(res: Results, n: str) -> float:
        return _max(res.F[res.status == "solved", ix[n]])

    e_rot = rot.motion.elevation_deg()

    def sc_less_active() -> tuple[bool, str]:
        sc_after = _max(rot.F_pct_max[(e_rot > 90.0) & (rot.status == "solved"), ix["SC"]])
        return (
            peak(rot, "SC") < peak(slow, "SC") and sc_after < 2.0,
            f"peak SC {peak(rot, 'SC'):.0f} N vs {peak(slow, 'SC'):.0f} N; max SC above 90 deg"
            f" {sc_after:.1f} % of F_max (threshold 2 %)",
        )

    def pd_inactive() -> tuple[bool, str]:
        pd_max = _max(rot.F_pct_max[rot.status == "solved", ix["PD"]])
        return (
            pd_max < 1.0,
            f"max PD force {pd_max:.1f} % of F_max on solved frames (threshold 1 %)",
        )

    muscle_check(
        "3.3",
        "With conjunct rotation the IS is much more active",
        ("IS",),
        lambda: (
            peak(rot, "IS") > 1.5 * peak(slow, "IS"),
            f"peak IS {peak(rot, 'IS'):.0f} N vs {peak(slow, 'IS'):.0f} N without rotation"
            " (solved frames)",
        ),
    )
    muscle_check(
        "3.3",
        "The IS activation goes with AD activation",
        ("IS", "AD"),
        lambda: (
            peak(rot, "AD") > peak(slow, "AD"),
            f"peak AD {peak(rot, 'AD'):.0f} N vs {peak(slow, 'AD'):.0f} N without rotation",
        ),
    )
    muscle_check(
        "3.3", "The SC is less active, even inactive after 90 deg", ("SC",), sc_less_active
    )
    muscle_check("3.3", "The PD is completely inactive", ("PD",), pd_inactive)
    s_slow, s_fast = slow.summary(), fast.summary()
    diff = s_fast.max_R_bw_pct - s_slow.max_R_bw_pct
    checks.append(
        _check(
            "3.4",
            "Fast abduction does not change the maximal reaction",
            abs(diff) < 5.0,
            f"max R {s_fast.max_R_bw_pct:.1f} vs {s_slow.max_R_bw_pct:.1f} % BW"
            f" ({diff:+.1f}; threshold 5 % BW)",
        )
    )
    low = np.linspace(0.0, 30.0, 31)
    r_fast = _at_elevations(fast, fast.R_bw_pct, low)
    r_slow = _at_elevations(slow, slow.R_bw_pct, low)
    checks.append(
        _check(
            "3.4",
            "Fast abduction raises the joint force at low abduction angles",
            bool(np.mean(r_fast - r_slow) > 5.0),
            f"mean R over 0-30 deg: {r_fast.mean():.1f} (fast) vs {r_slow.mean():.1f} % BW (slow)",
        )
    )
    s_vivo = vivo.summary()
    checks.append(
        _check(
            "3.5",
            "The in vivo-like movement lowers the maximal reaction",
            s_vivo.max_R_bw_pct < s_fast.max_R_bw_pct,
            f"max R {s_vivo.max_R_bw_pct:.1f} vs {s_fast.max_R_bw_pct:.1f} % BW (fast);"
            " our substitute curve, not the recorded one",
        )
    )
    r0_vivo, r0_fast = float(vivo.R_bw_pct[0]), float(fast.R_bw_pct[0])
    checks.append(
        _check(
            "3.5",
            "... and the reaction is much lower at the beginning of the movement",
            r0_vivo < 0.5 * r0_fast,
            f"R at the start (0 deg, t = 0): {r0_vivo:.1f} vs {r0_fast:.1f} % BW (fast)",
        )
    )
    return checks
