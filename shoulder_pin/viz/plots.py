"""Figures in the style of the paper (matplotlib, the only importer of it).

- :func:`plot_moment_arms`: Fig. 3, the three rows of W over scapular-plane abduction, with the
  cadaveric bands of the literature on the elevation panel.
- :func:`plot_forces`: Fig. 4, muscle forces in % of F_max and the joint reaction in % BW for
  each movement, infeasible frames marked.
- :func:`plot_kinematics`: Fig. 2, the movements' elevation and axial rotation over time.

Each function writes a PNG atomically (a failed run leaves no half-written file) and returns its
path; with ``path=None`` it returns the matplotlib Figure instead (for notebooks). No pyplot
state or backend is touched.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from shoulder_pin.io.atomic import atomic_writer
from shoulder_pin.model.moment_arms import ROWS
from shoulder_pin.results import Results

MUSCLE_COLORS: dict[str, str] = {
    "MD": "#d62728",
    "AD": "#ff7f0e",
    "PD": "#8c564b",
    "SS": "#1f77b4",
    "SC": "#2ca02c",
    "IS": "#9467bd",
}
"""The colours of the paper's six muscles, shared by every figure."""

_EXTRA_COLOURS: tuple[str, ...] = (
    "#17becf",
    "#bcbd22",
    "#e377c2",
    "#7f7f7f",
    "#aec7e8",
    "#ffbb78",
    "#98df8a",
    "#ff9896",
    "#c5b0d5",
    "#c49c94",
    "#f7b6d2",
    "#dbdb8d",
    "#9edae5",
    "#393b79",
)
"""Colours for other muscles, in order (matplotlib's tab20 minus the six above)."""

_LINE_STYLES = ("-", "--", "-.", ":")


def muscle_styles(names: Sequence[str]) -> dict[str, dict[str, str]]:
    """A distinct (colour, line style) per muscle, for any muscle set.

    The paper's six muscles keep :data:`MUSCLE_COLORS`; the others take the unused colours in
    order, then the same colours again with another line style, so no two muscles of a figure
    look alike whatever their number.

    Args:
        names: the muscle names, in column order.

    Returns:
        name -> keyword arguments for matplotlib's ``plot`` (``color`` and ``linestyle``).
    """
    styles: dict[str, dict[str, str]] = {}
    k = 0
    for name in names:
        if name in MUSCLE_COLORS:
            styles[name] = {"color": MUSCLE_COLORS[name], "linestyle": "-"}
            continue
        colour = _EXTRA_COLOURS[k % len(_EXTRA_COLOURS)]
        line = _LINE_STYLES[(k // len(_EXTRA_COLOURS)) % len(_LINE_STYLES)]
        styles[name] = {"color": colour, "linestyle": line}
        k += 1
    return styles


_ROW_TITLES = {
    "phi": "plane of elevation (phi row)",
    "theta": "elevation (theta row; < 0 elevates)",
    "psi": "axial rotation (psi row)",
}


def _save(fig: Figure, path: str | Path | None, force: bool) -> Figure | Path:
    """Write the figure as a PNG (atomically) and return the path; with no path, return it."""
    if path is None:
        return fig
    with atomic_writer(path, force=force, mode="wb") as fh:
        fig.savefig(fh, format="png", dpi=120)
    return Path(path)


def plot_moment_arms(
    elevation_deg: np.ndarray,
    W: np.ndarray,
    names: Sequence[str],
    path: str | Path | None,
    *,
    literature: Mapping[str, np.ndarray] | None = None,
    scapular_ratio: float | None = None,
    force: bool = False,
) -> Path | Figure:
    """Fig. 3: the moment arms W over scapular-plane abduction.

    Args:
        elevation_deg: thoraco-humeral elevation, shape (n,) [deg].
        W: moment arms, shape (n, 3, m) [m] (the paper's sign).
        names: muscle names of W's columns.
        path: the PNG to write; None returns the Figure.
        literature: optional cadaveric data, columns ``muscle``, ``angle_deg`` (glenohumeral),
            ``low_mm``, ``high_mm`` (abductor positive), drawn on the elevation panel.
        scapular_ratio: rhythm k the moment arms were computed with, stated in the title and used
            to convert the literature's glenohumeral angle to thoraco-humeral elevation
            (elevation = angle / (1 - k)); needed with ``literature``.
        force: overwrite an existing file.
    """
    fig = Figure(figsize=(13, 4.2))
    axes = fig.subplots(1, 3, sharex=True)
    styles = muscle_styles(names)
    for r, row in enumerate(ROWS):
        ax = axes[r]
        for m, name in enumerate(names):
            ax.plot(elevation_deg, 1e3 * W[:, r, m], label=name, **styles[name])
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_title(_ROW_TITLES[row], fontsize=10)
        ax.set_xlabel("elevation [deg]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("moment arm W [mm]")
    if literature is not None and scapular_ratio is not None:
        ax = axes[1]
        for name in names:
            sel = literature["muscle"] == name
            if not sel.any():
                continue
            ang = literature["angle_deg"][sel] / (1.0 - scapular_ratio)
            lo, hi = -literature["high_mm"][sel], -literature["low_mm"][sel]
            ax.fill_between(ang, lo, hi, color=styles[name]["color"], alpha=0.18, lw=0)
            ax.plot(ang, 0.5 * (lo + hi), ls=":", color=styles[name]["color"], lw=1)
        ax.text(
            0.02,
            0.02,
            "dotted/shaded: cadaveric (Hik & Ackland 2019), sign flipped,\n"
            f"at glenohumeral angle / (1 - k), k = {scapular_ratio:.3g}",
            transform=ax.transAxes,
            fontsize=7,
            va="bottom",
        )
    axes[2].legend(loc="best", fontsize=8, ncol=1 + (len(names) - 1) // 8)
    rhythm = "" if scapular_ratio is None else f", rhythm k = {scapular_ratio:.4g}"
    fig.suptitle(
        f"Muscle moment arms in scapular-plane abduction (cf. Fig. 3 of the paper){rhythm}"
    )
    fig.tight_layout()
    return _save(fig, path, force)


def plot_forces(
    results: Mapping[str, Results], path: str | Path | None, *, force: bool = False
) -> Path | Figure:
    """Fig. 4: muscle forces (% F_max) and joint reaction (% BW) against elevation, per movement.

    Infeasible frames (best-effort forces) are shaded grey and their reaction drawn dashed.
    """
    n = len(results)
    fig = Figure(figsize=(4.2 * n, 7))
    axes = fig.subplots(2, n, sharex=True, squeeze=False)
    for j, (label, res) in enumerate(results.items()):
        elev = res.motion.elevation_deg()
        top, bottom = axes[0, j], axes[1, j]
        styles = muscle_styles(res.params.muscle_names)
        for m, name in enumerate(res.params.muscle_names):
            top.plot(elev, res.F_pct_max[:, m], label=name, **styles[name])
        infeasible = res.status != "solved"
        R = res.R_bw_pct
        bottom.plot(elev, np.where(infeasible, np.nan, R), color="k", label="solved")
        if infeasible.any():
            bottom.plot(
                elev, np.where(infeasible, R, np.nan), "k--", label="infeasible (best effort)"
            )
            for ax in (top, bottom):
                ax.fill_between(
                    elev,
                    0,
                    1,
                    where=infeasible,
                    transform=ax.get_xaxis_transform(),
                    color="0.85",
                    lw=0,
                )
        if infeasible.any():
            bottom.legend(fontsize=8, loc="upper left")
        k = int(np.argmax(R))
        bottom.annotate(
            f"max {R[k]:.0f} % BW at {elev[k]:.0f} deg",
            (elev[k], R[k]),
            textcoords="offset points",
            xytext=(-60, 8),
            fontsize=8,
        )
        top.set_title(label, fontsize=10)
        top.set_ylim(0, 105)
        bottom.set_ylim(0, max(110.0, 1.1 * float(np.nanmax(R))))
        bottom.set_xlabel("elevation [deg]")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("muscle force [% of F_max]")
    axes[1, 0].set_ylabel("joint reaction [% body weight]")
    n_muscles = max(r.params.n_muscles for r in results.values())
    axes[0, -1].legend(fontsize=8, loc="upper left", ncol=1 + (n_muscles - 1) // 8)
    fig.suptitle("Muscle forces and glenohumeral reaction (cf. Fig. 4 of the paper)")
    fig.tight_layout()
    return _save(fig, path, force)


def plot_kinematics(
    results: Mapping[str, Results], path: str | Path | None, *, force: bool = False
) -> Path | Figure:
    """Fig. 2: elevation and axial rotation against time for each movement."""
    n = len(results)
    fig = Figure(figsize=(3.6 * n, 3.2))
    axes = fig.subplots(1, n, squeeze=False)
    for j, (label, res) in enumerate(results.items()):
        ax = axes[0, j]
        t = res.motion.time_s
        ax.plot(t, res.motion.elevation_deg(), label="elevation [deg]")
        ax.plot(t, np.degrees(res.motion.q[:, 2]), label="axial rotation psi [deg]")
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("angle [deg]")
    axes[0, -1].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path, force)
