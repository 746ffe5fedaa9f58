"""Published data to set beside the model: the paper's reported figures and cadaveric moment arms.

``data/moment_arms_literature.csv``: cadaveric moment arms in scapular-plane abduction, scapula
fixed, in mm, abductor positive, as pooled and re-plotted by Hik & Ackland (2019, review of Kuechle
1997, Liu 1997, Ackland 2008, Hughes 1998), digitised to about +-1 mm. Secondary data: a band to
compare against, not a measurement. The angle there is glenohumeral (humerus relative to the
scapula); with the rhythm k the thoraco-humeral elevation is angle / (1 - k).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from importlib import resources
from types import MappingProxyType

import numpy as np


@dataclasses.dataclass(frozen=True)
class PaperNumbers:
    """What section 3 of the paper reports, as data (every table and message reads it from here).

    Attributes:
        max_R_bw_pct: maximal joint reaction per movement (by :data:`MOVEMENTS` name) [% BW].
        case_elevation_deg: the elevation of the loaded and unloaded cases (45 deg).
        load_mass_kg: the mass "in the hand" of the loaded case [kg].
        case_no_load_R_bw_pct, case_load_R_bw_pct: the model's reaction at 45 deg without and
            with the load [% BW].
        in_vivo_no_load_R_bw_pct, in_vivo_load_R_bw_pct: the in vivo values the paper quotes
            beside them [% BW].
        elevating_from_deg: elevation (humerothoracic, Fig. 3) from which AD and PD elevate [deg].
    """

    max_R_bw_pct: Mapping[str, float]
    case_elevation_deg: float
    load_mass_kg: float
    case_no_load_R_bw_pct: float
    case_load_R_bw_pct: float
    in_vivo_no_load_R_bw_pct: float
    in_vivo_load_R_bw_pct: float
    elevating_from_deg: Mapping[str, float]


PAPER = PaperNumbers(
    max_R_bw_pct=MappingProxyType(
        {
            "slow-abduction": 87.0,
            "slow-abduction-rotation": 99.0,
            "fast-abduction": 87.0,
            "invivo-abduction": 73.0,
        }
    ),
    case_elevation_deg=45.0,
    load_mass_kg=2.0,
    case_no_load_R_bw_pct=52.0,
    case_load_R_bw_pct=95.0,
    in_vivo_no_load_R_bw_pct=50.0,
    in_vivo_load_R_bw_pct=90.0,
    elevating_from_deg=MappingProxyType({"AD": 30.0, "PD": 110.0}),
)
"""Section 3 of the paper (3.1: Fig. 3; 3.2-3.5: the reactions)."""


def moment_arm_bands() -> dict[str, np.ndarray]:
    """The cadaveric moment-arm bands: columns muscle (str), angle_deg, low_mm, high_mm."""
    text = (resources.files("shoulder_pin") / "data" / "moment_arms_literature.csv").read_text()
    rows = [ln.split(",") for ln in text.splitlines() if ln and not ln.startswith("#")]
    header, body = rows[0], rows[1:]
    cols = {name: [r[i] for r in body] for i, name in enumerate(header)}
    out: dict[str, np.ndarray] = {"muscle": np.array(cols["muscle"])}
    for name in ("angle_deg", "low_mm", "high_mm"):
        out[name] = np.array(cols[name], dtype=float)
    return out
