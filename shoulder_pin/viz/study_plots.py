"""Figures of a population or sensitivity study (matplotlib; drawn from plain arrays).

- :func:`plot_reaction_bands`: the reaction over elevation, quantile bands of the population beside
  the model at the nominal (paper's) parameters and the paper's reported maximum.
- :func:`plot_sobol`: first- and total-order Sobol' indices with their confidence intervals.

Each writes a PNG atomically and returns its path; with ``path=None`` it returns the Figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from shoulder_pin.viz.plots import _save


def plot_reaction_bands(
    panels: Sequence[Mapping[str, object]],
    path: str | Path | None,
    *,
    force: bool = False,
) -> Path | Figure:
    """Quantile bands of the joint reaction over elevation, one panel per movement.

    Args:
        panels: per movement, a mapping with ``label`` (str), ``grid_deg`` (G,) [deg],
            ``quantiles`` (mapping of q in [0, 1] -> (G,) [% BW]; 0.05/0.95, 0.25/0.75 and 0.5
            are drawn), ``nominal`` ((G,) [% BW] or None: the model at the nominal parameters),
            ``paper_max`` (float or None: the paper's reported maximum [% BW]) and
            ``unsolved_fraction`` ((G,): share of samples with an unsolved frame there).
        path: the PNG to write; None returns the Figure.
        force: overwrite an existing file.
    """
    n = len(panels)
    fig = Figure(figsize=(4.6 * n, 4.2))
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, panel in zip(axes, panels, strict=True):
        grid = np.asarray(panel["grid_deg"])
        qs = panel["quantiles"]
        ax.fill_between(grid, qs[0.05], qs[0.95], color="#1f77b4", alpha=0.18, lw=0, label="5-95 %")
        ax.fill_between(
            grid, qs[0.25], qs[0.75], color="#1f77b4", alpha=0.35, lw=0, label="25-75 %"
        )
        ax.plot(grid, qs[0.5], color="#1f77b4", lw=1.8, label="median")
        if panel.get("nominal") is not None:
            ax.plot(grid, panel["nominal"], color="k", ls="--", lw=1.2, label="nominal parameters")
        if panel.get("paper_max") is not None:
            ax.axhline(panel["paper_max"], color="#d62728", ls=":", lw=1.2, label="paper: maximum")
        frac = np.asarray(panel.get("unsolved_fraction", np.zeros_like(grid)))
        if frac.any():
            twin = ax.twinx()
            twin.bar(
                grid,
                100 * frac,
                width=0.8 * (grid[1] - grid[0]) if grid.size > 1 else 1,
                color="0.6",
                alpha=0.35,
            )
            twin.set_ylim(0, 400)
            twin.set_ylabel("samples with an unsolved frame [%] (grey)", fontsize=8)
        ax.set_title(str(panel["label"]), fontsize=10)
        ax.set_xlabel("elevation [deg]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("joint reaction [% BW]")
    axes[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("Joint reaction over the population (quantile bands)")
    fig.tight_layout()
    return _save(fig, path, force)


def plot_sobol(
    names: Sequence[str],
    indices: Mapping[str, Mapping[str, Sequence[float | None]]],
    path: str | Path | None,
    *,
    force: bool = False,
) -> Path | Figure:
    """Sobol' indices as bars with confidence intervals, one panel per output.

    Args:
        names: the inputs (variables), in bar order.
        indices: output label -> ``{"S1": (k,), "S1_conf": (k,), "ST": (k,), "ST_conf": (k,)}``
            (None where not computed).
        path: the PNG to write; None returns the Figure.
        force: overwrite an existing file.
    """
    n = len(indices)
    k = len(names)
    fig = Figure(figsize=(max(4.5, 0.55 * k + 2.5) * n, 4.4))
    axes = fig.subplots(1, n, squeeze=False)[0]
    x = np.arange(k)

    def arr(values):
        return np.array([np.nan if v is None else v for v in values], dtype=float)

    for ax, (label, ind) in zip(axes, indices.items(), strict=True):
        ax.bar(
            x - 0.2,
            arr(ind["S1"]),
            0.4,
            yerr=arr(ind["S1_conf"]),
            label="first order S1",
            color="#1f77b4",
            capsize=2,
        )
        ax.bar(
            x + 0.2,
            arr(ind["ST"]),
            0.4,
            yerr=arr(ind["ST_conf"]),
            label="total order ST",
            color="#ff7f0e",
            capsize=2,
        )
        ax.set_xticks(x, list(names), rotation=60, ha="right", fontsize=7)
        ax.set_ylim(-0.1, 1.1)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    axes[0].set_ylabel("Sobol' index")
    axes[0].legend(fontsize=8)
    fig.suptitle("Which parameters matter (Sobol' indices, 95 % confidence intervals)")
    fig.tight_layout()
    return _save(fig, path, force)
