"""Tests of the paper's cases: headline numbers that do not depend on the sampling."""

from __future__ import annotations

from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.cases import headline, moment_arm_crossings, run_movements
from shoulder_pin.paper.literature import PAPER

ROTATION = "slow-abduction-rotation"


def test_band_edge_limit_does_not_move_with_the_sampling(params):
    """The limit at an infeasible band's edge is the same at 400 and 4000 frames (0.5 % BW).

    With k = 1/3 the rotation movement has an infeasible band from about 125 deg; the maximum
    over solved frames alone moves with the sampling (143.6 against 150.7 % BW).
    """
    p = params.with_overrides(PRESETS["textbook-rhythm"].overrides)
    h = {n: headline(ROTATION, run_movements(p, n, (ROTATION,))[ROTATION]) for n in (400, 4000)}
    assert all(x.summary.n_infeasible > 0 and x.at_band_edge for x in h.values())
    assert abs(h[400].max_R_bw_pct - h[4000].max_R_bw_pct) <= 0.5
    assert h[400].max_R_bw_pct >= h[400].summary.max_R_bw_pct_solved
    assert abs(h[400].bands_deg[0][0] - h[4000].bands_deg[0][0]) < 1e-3


def test_default_rhythm_puts_the_crossings_where_the_paper_does(params):
    """With the packaged k, AD and PD start elevating within 1 deg of Fig. 3's 30 and 110 deg."""
    for c in moment_arm_crossings(params):
        assert abs(c.elevation_deg - PAPER.elevating_from_deg[c.muscle]) < 1.0
