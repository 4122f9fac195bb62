"""Figures of the dynamics (presentation only): Bode plots, pole–zero maps,
CNMP maps, veering loci and tolerance studies.

Every function takes results computed by :mod:`flexnet.analysis` (or a
model and a channel) and returns a matplotlib Figure; nothing here computes
physics beyond evaluating the analysis functions it is given.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flexnet.viz.display import db_label, labelled_coordinates, shown_unit

if TYPE_CHECKING:
    from flexnet.analysis.response import FrequencyResponse

__all__ = [
    "new_figure",
    "bode_figure",
    "pole_zero_figure",
    "bode_panels_figure",
    "cnmp_map_figure",
    "cnmp_line_figure",
    "cnmp_comparison_figure",
    "veering_figure",
    "tolerance_figure",
    "tolerance_map_figure",
    "parameter_label",
    "save",
]


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure on its own non-interactive (Agg) canvas: no pyplot state, and
    the global matplotlib backend is left as the user set it."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path, dpi: int = 150) -> None:
    """Write ``fig`` to ``path`` (a file name or a binary file; PNG unless the name says otherwise)."""
    fig.savefig(path, dpi=dpi, bbox_inches="tight")


def bode_figure(
    responses: Sequence[tuple[str, FrequencyResponse]],
    title: str = "",
    f_range: tuple[float, float] | None = None,
    axes=None,
    unit: str = "m/N",
):
    """Magnitude [dB re 1 ``unit``] and unwrapped phase [deg] of labelled responses.

    Parameters
    ----------
    responses
        ``(label, FrequencyResponse)`` pairs drawn on the same axes.
    f_range
        Frequency window [Hz] to show.
    axes
        Existing (magnitude, phase) axes to draw into.
    unit
        The channels' unit (:meth:`flexnet.model.quantities.Units.channel`): m/N for
        a force to a displacement, rad/(N m) for a moment to a rotation, …
    """
    if axes is None:
        fig = new_figure((7, 6))
        ax_mag, ax_phase = fig.subplots(2, 1, sharex=True)
    else:
        ax_mag, ax_phase = axes
        fig = ax_mag.figure
    for label, fr in responses:
        keep = slice(None)
        if f_range is not None:
            keep = (fr.f_hz >= f_range[0]) & (fr.f_hz <= f_range[1])
        phase = fr.phase_deg
        ax_mag.semilogx(fr.f_hz[keep], 20 * np.log10(fr.magnitude[keep]), label=label, lw=1.2)
        ax_phase.semilogx(fr.f_hz[keep], phase[keep], label=label, lw=1.2)
    ax_mag.set_ylabel(f"magnitude [{db_label(unit)}]")
    ax_phase.set_ylabel("phase [deg]")
    ax_phase.set_xlabel("frequency [Hz]")
    for ax in (ax_mag, ax_phase):
        ax.grid(True, which="both", alpha=0.3)
    ax_mag.legend(fontsize="small", ncol=2)
    if title:
        ax_mag.set_title(title)
    if f_range is not None:
        ax_phase.set_xlim(*f_range)
    return fig


def bode_panels_figure(panels, f_range=(100.0, 200.0)):
    """Bode plots side by side, one panel per (title, curves) of ``panels``
    (curves as for :func:`bode_figure`), magnitude above phase, over ``f_range`` [Hz]."""
    fig = new_figure((6 * len(panels), 6))
    axes = fig.subplots(2, len(panels), sharex=True, squeeze=False)
    for col, (title, curves) in enumerate(panels):
        bode_figure(curves, title=title, f_range=f_range, axes=(axes[0, col], axes[1, col]))
    return fig


def pole_zero_figure(poles_hz: np.ndarray, zeros_hz: np.ndarray, labels: Sequence[str] = (), title: str = ""):
    """Pole–zero map in s/2π [Hz]: poles ×, zeros ○, right-half-plane zeros filled red."""
    fig = new_figure((6, 5))
    ax = fig.subplots()
    ax.plot(poles_hz.real, poles_hz.imag, "x", color="k", ms=8, label="poles")
    zeros_hz = np.asarray(zeros_hz)
    lhp = zeros_hz.real <= 0
    ax.plot(
        zeros_hz.real[lhp],
        zeros_hz.imag[lhp],
        "o",
        mfc="none",
        color="tab:blue",
        ms=8,
        label="zeros (LHP / axis)",
    )
    if np.any(~lhp):
        ax.plot(zeros_hz.real[~lhp], zeros_hz.imag[~lhp], "o", color="tab:red", ms=8, label="zeros (RHP)")
    ax.axvline(0, color="0.5", lw=0.8)
    ax.set_xlabel("real part σ/2π [Hz]")
    ax.set_ylabel("imaginary part ω/2π [Hz]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    if title:
        ax.set_title(title)
    return fig


# ------------------------------------------------------------- studies
#: Axis label and display scale of the parameters of the shipped mechanisms
#: whose meaning is known: operating points as a fraction of the beam length L
#: and mass asymmetries, both shown in %.
PARAMETER_LABELS = {
    "Y1o": ("operating point Y1o [% of L]", 100.0),
    "Xmso": ("operating point Xmso [% of L]", 100.0),
    "Ymso": ("operating point Ymso [% of L]", 100.0),
    "Yo": ("operating point Yo [% of L]", 100.0),
    "dm23": ("mass asymmetry Δm23 = m2/m3 − 1 [%]", 100.0),
}


def parameter_label(name: str, unit: str | None = None) -> tuple[str, float]:
    """(axis label with its unit, display scale) of a parameter of SI ``unit``.

    A parameter that prescribes a rotation (``unit`` rad) is shown in mrad; the
    paper's operating points and mass asymmetry (:data:`PARAMETER_LABELS`) and
    ``dm…`` mass deviations as fractions in %; another dimensionless parameter
    (``unit`` empty) as a fraction [-]; a length in mm; any other in its SI unit
    (:meth:`flexnet.model.quantities.Units.parameter` gives it from the file's
    dimensions); and one whose dimension nothing fixes (``unit`` None) as the
    bare SI number it is.

    >>> parameter_label("dm23", "")
    ('mass asymmetry Δm23 = m2/m3 − 1 [%]', 100.0)
    >>> parameter_label("J", "kg*m^2"), parameter_label("nu", ""), parameter_label("L", "m")
    (('J [kg*m^2]', 1.0), ('nu [-]', 1.0), ('L [mm]', 1000.0))
    >>> parameter_label("th0", "rad"), parameter_label("k")
    (('th0 [mrad]', 1000.0), ('k [SI units]', 1.0))
    """
    if unit == "rad":
        scale, shown = shown_unit(unit)
        return (f"{name} [{shown}]", scale)
    if name in PARAMETER_LABELS:
        return PARAMETER_LABELS[name]
    if name.startswith("dm") and unit in (None, ""):
        return (f"mass deviation {name} [%]", 100.0)
    if unit == "":
        return (f"{name} [-]", 1.0)
    if unit is not None:
        scale, shown = shown_unit(unit)
        return (f"{name} [{shown}]", scale)
    return (f"{name} [SI units]", 1.0)


def _map_title(study, title: str) -> str:
    return title or f"{study.result.mechanism}: CNMP region of {study.result.input} → {study.result.output}"


def _edges(values: np.ndarray) -> np.ndarray:
    """Cell edges around grid values (midpoints; a single value gets a cell of ±5 % of it, or ±1)."""
    if values.size == 1:
        half = 0.05 * abs(float(values[0])) or 1.0
        return np.array([values[0] - half, values[0] + half])
    mid = 0.5 * (values[1:] + values[:-1])
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _cells(ax, x, y, C, **style):
    """Grid values drawn as cells, for grids too coarse to contour (2 × 2, 1 × N)."""
    return ax.pcolormesh(_edges(x), _edges(y), C, shading="flat", **style)


def _colour_discriminant(fig, ax, x, y, D, smooth: bool) -> None:
    """log₁₀ D where D > 0 (nothing to colour when D ≤ 0 everywhere), and the D = 0 contour."""
    positive = np.where(D > 0, D, np.nan)
    if not np.any(D > 0):
        return
    floor = float(np.nanpercentile(positive, 1))
    top = max(float(np.nanmax(positive)), 10 * floor)
    shown = np.log10(np.clip(positive, floor, None))
    if smooth:
        levels = np.linspace(np.log10(floor), np.log10(top), 15)
        cs = ax.contourf(x, y, shown, levels=levels, cmap="viridis", extend="min")
    else:
        cs = _cells(ax, x, y, shown, cmap="viridis", vmin=np.log10(floor), vmax=np.log10(top))
    fig.colorbar(cs, ax=ax, label="log₁₀ D (scaled D of eq. 8, D > 0)")
    if smooth and np.any(D < 0):
        ax.contour(x, y, D, levels=[0.0], colors="white", linewidths=1.0)


def cnmp_map_figure(study, title: str = "", units: Mapping[str, str | None] | None = None):
    """Fig. 6-style map: D (eq. 8) over two parameters, the CNMP region black.

    ``study`` is a :class:`flexnet.studies.CnmpMap` over two axes (first axis
    on x).  D > 0 is coloured by log₁₀ D (scaled D); points with CNMP zeros
    (D < 0 for 4 DOF) are black; the D = 0 contour is drawn.  Without D (not
    4 DOF) the number of CNMP zeros is shown.  Grids with fewer than three
    values on an axis (2 × 2, 1 × N) are drawn as cells instead of contours;
    a map without CNMP points says so across it.  ``units`` gives the unit
    of a parameter where it is known (``{"th0": "rad"}``, see :func:`parameter_label`).
    """
    from matplotlib.patches import Patch

    names = list(study.axes)
    if len(names) != 2:
        raise ValueError("a CNMP map figure needs a two-parameter grid")
    units = units or {}
    (xl, xs), (yl, ys) = (parameter_label(n, units.get(n)) for n in names)
    x, y = study.axes[names[0]] * xs, study.axes[names[1]] * ys
    smooth = min(x.size, y.size) >= 3
    fig = new_figure((7, 5.2))
    ax = fig.subplots()
    region = study.region.T
    if study.discriminant is not None:
        _colour_discriminant(fig, ax, x, y, study.discriminant.T, smooth)
    elif region.any():
        cs = _cells(ax, x, y, study.cnmp.T, cmap="Greys")
        fig.colorbar(cs, ax=ax, label="number of CNMP zeros")
    if not region.any():  # say so: a flat field with a colour bar about nothing would not
        if study.discriminant is None:
            ax.set_xlim(*_edges(x)[[0, -1]])
            ax.set_ylim(*_edges(y)[[0, -1]])
        ax.text(
            0.5,
            0.5,
            f"no CNMP zeros at any of the {study.cnmp.size} points",
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize="large",
            bbox={"facecolor": "white", "alpha": 0.8},
        )
    if region.any():
        black = np.where(region, 1.0, np.nan)
        _cells(ax, x, y, black, cmap="Greys", vmin=0, vmax=1)
        label = "CNMP zeros (D < 0)" if study.discriminant is not None else "CNMP zeros"
        ax.legend(handles=[Patch(color="black", label=label)], loc="upper left", fontsize="small")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(_map_title(study, title))
    return fig


#: Cell colours of :func:`cnmp_comparison_figure`: neither map, only the
#: first, only the second, both.
COMPARISON_COLOURS = ("white", "tab:blue", "tab:orange", "black")


def cnmp_comparison_figure(axes: dict, panels, title: str = ""):
    """Two CNMP regions over the same two-parameter grid, cell by cell.

    Parameters
    ----------
    axes
        Parameter → values (two entries, grid order; the first on x).
    panels
        One panel per ``(title, first_label, first_region, second_label,
        second_region)``; the regions are booleans of the grid's shape (True:
        CNMP zeros).  Cells are black where both maps have CNMP zeros, blue
        or orange where only the first or only the second has them, white
        where neither does; the legend counts the cells of each kind.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    (xn, xv), (yn, yv) = list(axes.items())
    (xl, xs), (yl, ys) = parameter_label(xn), parameter_label(yn)
    x, y = np.asarray(xv, float) * xs, np.asarray(yv, float) * ys
    fig = new_figure((6.2 * len(panels), 5.2))
    for ax, (name, first_label, first, second_label, second) in zip(
        np.atleast_1d(fig.subplots(1, len(panels), squeeze=False)[0]), panels
    ):
        first, second = np.asarray(first, bool), np.asarray(second, bool)
        kind = first.astype(int) + 2 * second.astype(int)
        _cells(ax, x, y, kind.T, cmap=ListedColormap(COMPARISON_COLOURS), vmin=-0.5, vmax=3.5)
        labels = ("neither", f"only {first_label}", f"only {second_label}", "both")
        handles = [
            Patch(facecolor=c, edgecolor="0.5", label=f"{label} ({np.count_nonzero(kind == k)})")
            for k, (c, label) in enumerate(zip(COMPARISON_COLOURS, labels))
            if k > 0
        ]
        ax.legend(handles=handles, loc="upper left", fontsize="small", title="CNMP zeros (cells)")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(name, fontsize="medium")
    if title:
        fig.suptitle(title)
    return fig


def cnmp_line_figure(study, title: str = "", units: Mapping[str, str | None] | None = None):
    """D (eq. 8) — or the number of CNMP zeros without D — along a one-parameter
    grid, with the points that have CNMP zeros shaded (``units`` as for :func:`cnmp_map_figure`)."""
    ((name, values),) = study.axes.items()
    label, scale = parameter_label(name, (units or {}).get(name))
    fig = new_figure((7, 4))
    ax = fig.subplots()
    x = values * scale
    if study.discriminant is not None:
        ax.plot(x, study.discriminant, "-o", ms=2, label="scaled D (eq. 8)")
        ax.set_yscale("symlog", linthresh=1e-6)
        ax.set_ylabel("D [-, symmetric log]")
    else:
        ax.step(x, study.cnmp, where="mid", label="CNMP zeros")
        ax.set_ylabel("number of CNMP zeros")
    shade = "CNMP zeros" if study.region.any() else "no CNMP zeros on this grid"
    ax.fill_between(
        x, 0, 1, where=study.region, color="black", alpha=0.3, transform=ax.get_xaxis_transform(), label=shade
    )
    ax.set_xlabel(label)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(_map_title(study, title))
    return fig


def veering_figure(study, title: str = "", unit: str | None = None):
    """Fig. 7-style plot: loci [Hz] of a MAC-tracked mode pair and their shape components.

    ``study`` is a :class:`flexnet.studies.Veering`.  Top: the two tracked
    loci and the refined closest approach.  Below: the unit-norm shape
    components of each tracked mode (signs continuous along the path), each
    coordinate with its unit when rotations are among them.  ``unit`` is the
    path parameter's where it is known (see :func:`parameter_label`).
    """
    label, scale = parameter_label(study.parameter, unit)
    shown = "" if unit is None else f" {shown_unit(unit)[1]}"
    p = study.values * scale
    fig = new_figure((7, 9))
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1.3, 1, 1]})
    colors = ["tab:blue", "tab:red"]
    for k, mode in enumerate(study.modes):
        axes[0].plot(
            p,
            study.frequencies_hz[:, mode - 1],
            "-o",
            ms=3,
            color=colors[k],
            label=f"mode {mode} (tracked by MAC)",
        )
    axes[0].plot(
        study.minimum_parameter * scale,
        study.minimum_frequency_hz,
        "k*",
        ms=10,
        label=f"{study.kind} at {study.parameter} = {study.minimum_parameter * scale:.3f}"
        f"{' %' if scale == 100 and unit is None else shown}, {study.minimum_frequency_hz:.2f} Hz, "
        f"gap {study.minimum_gap_hz:.3g} Hz",
    )
    axes[0].set_ylabel("natural frequency [Hz]")
    axes[0].legend(fontsize="small")
    styles = ["-", "--", "-.", ":"]
    for k, mode in enumerate(study.modes):
        ax = axes[k + 1]
        for c, name in enumerate(labelled_coordinates(study.independent)):
            ax.plot(p, study.components[:, c, k], styles[c % 4], lw=1.5, label=name)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(f"mode {mode} shape [-, unit norm]")
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), title="coordinate")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.axvline(study.minimum_parameter * scale, color="0.4", lw=0.8, ls=":")
    axes[-1].set_xlabel(label)
    axes[0].set_title(title or f"eigenvalue loci of modes {study.modes[0]} and {study.modes[1]}")
    return fig


def tolerance_figure(studies, title: str = "", unit: str | None = None):
    """P(CNMP) with its confidence band versus operating point.

    ``studies`` is a sequence of ``(label, Tolerance)`` pairs drawn together;
    ``unit`` is their operating parameter's where it is known (see :func:`parameter_label`).
    """
    fig = new_figure((7, 4.5))
    ax = fig.subplots()
    for label, t in studies:
        xl, xs = parameter_label(t.operating_param, unit)
        x = t.operating_values * xs
        (line,) = ax.plot(x, 100 * t.probability, "-o", ms=3, label=label)
        ax.fill_between(
            x,
            100 * t.lower,
            100 * t.upper,
            color=line.get_color(),
            alpha=0.25,
            label=f"{100 * t.confidence:.0f} % Wilson interval",
        )
        ax.set_xlabel(xl)
    ax.set_ylabel("P(CNMP zeros) [%]")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title or "probability of CNMP zeros under manufacturing tolerances")
    return fig


def tolerance_map_figure(panels, title: str = "", units: Mapping[str, str | None] | None = None):
    """P(CNMP) [%] over a grid of two operating-point parameters, one panel per study.

    ``panels`` is a sequence of ``(label, ToleranceGrid)`` pairs
    (:class:`flexnet.studies.ToleranceGrid` of two parameters, the first on
    x), drawn side by side on one colour scale; the P(CNMP) = 1 % and 50 %
    contours are drawn where the grid is fine enough, and the largest value is
    marked.  ``units`` gives the SI unit of a parameter where it is known (see
    :func:`parameter_label`).
    """
    from matplotlib.colors import Normalize

    units = units or {}
    fig = new_figure((5.2 * len(panels) + 1.2, 4.6))
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True, squeeze=False)[0])
    norm = Normalize(0.0, max(100.0 * max(float(t.probability.max()) for _, t in panels), 1.0))
    for ax, (label, t) in zip(axes, panels):
        if len(t.operating_params) != 2:
            raise ValueError("a tolerance map needs a grid of two operating-point parameters")
        (xl, xs), (yl, ys) = (parameter_label(n, units.get(n)) for n in t.operating_params)
        x, y = t.operating_values[0] * xs, t.operating_values[1] * ys
        P = 100.0 * t.probability.T
        cells = _cells(ax, x, y, P, cmap="magma", norm=norm)
        if min(x.size, y.size) >= 3 and P.max() > 1.0:
            lines = ax.contour(x, y, P, levels=[v for v in (1.0, 50.0) if v < P.max()], colors="cyan")
            ax.clabel(lines, fmt="%g %%", fontsize="small")
        j, i = np.unravel_index(int(np.argmax(P)), P.shape)
        ax.plot(x[i], y[j], "c+", ms=10, mew=1.5)
        ax.set_title(f"{label}: largest {P[j, i]:.1f} %" if label else f"largest {P[j, i]:.1f} %")
        ax.set_xlabel(xl)
        ax.set_aspect("auto")
    axes[0].set_ylabel(yl)
    fig.colorbar(cells, ax=list(axes), label=f"P(CNMP zeros) [%], {panels[0][1].samples} samples per point")
    fig.suptitle(title or "probability of CNMP zeros under manufacturing tolerances")
    return fig
