"""Published data to set beside the model: the paper's reported figures and cadaveric moment arms.

``data/moment_arms_literature.csv``: cadaveric moment arms in scapular-plane abduction, scapula
fixed, in mm, abductor positive, as pooled and re-plotted by Hik & Ackland (2019, review of Kuechle
1997, Liu 1997, Ackland 2008, Hughes 1998), digitised to about +-1 mm. Secondary data: a band to
compare against, not a measurement. The angle there is glenohumeral (humerus relative to the
scapula); with the rhythm k the thoraco-humeral elevation is angle / (1 - k).
"""

from __future__ import annotations

from importlib import resources

import numpy as np

PAPER_RESULTS: dict[str, dict[str, float]] = {
    "slow-abduction": {"max_R_bw_pct": 87.0},
    "slow-abduction-rotation": {"max_R_bw_pct": 99.0},
    "fast-abduction": {"max_R_bw_pct": 87.0},
    "invivo-abduction": {"max_R_bw_pct": 73.0},
    "static_45deg": {
        "no_load_R_bw_pct": 52.0,
        "load_2kg_R_bw_pct": 95.0,
        "in_vivo_no_load_R_bw_pct": 50.0,
        "in_vivo_load_2kg_R_bw_pct": 90.0,
    },
}
"""Section 3 of the paper: maximal reaction per movement and the 45 deg static cases [% BW]."""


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
