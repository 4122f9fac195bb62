"""Figures of the dynamics (presentation only): Bode plots, pole–zero maps,
CNMP maps, veering loci and tolerance studies.

Every function takes results computed by :mod:`flexnet.analysis` (or a
model and a channel) and returns a matplotlib Figure; nothing here computes
physics beyond evaluating the analysis functions it is given.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .analysis import FrequencyResponse  # noqa: E402

__all__ = [
    "bode_figure",
    "pole_zero_figure",
    "cnmp_map_figure",
    "veering_figure",
    "tolerance_figure",
    "parameter_label",
    "save",
]


def save(fig, path, dpi: int = 150) -> None:
    """Write ``fig`` to ``path`` (PNG) and close it."""
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)


def bode_figure(
    responses: Sequence[tuple[str, FrequencyResponse]],
    title: str = "",
    f_range: tuple[float, float] | None = None,
    axes=None,
):
    """Magnitude [m/N, dB re 1 m/N] and unwrapped phase [deg] of labelled responses.

    Parameters
    ----------
    responses
        ``(label, FrequencyResponse)`` pairs drawn on the same axes.
    f_range
        Frequency window [Hz] to show.
    axes
        Existing (magnitude, phase) axes to draw into.
    """
    if axes is None:
        fig, (ax_mag, ax_phase) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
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
    ax_mag.set_ylabel("magnitude [dB re 1 m/N]")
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


def pole_zero_figure(poles_hz: np.ndarray, zeros_hz: np.ndarray, labels: Sequence[str] = (), title: str = ""):
    """Pole–zero map in s/2π [Hz]: poles ×, zeros ○, right-half-plane zeros filled red."""
    fig, ax = plt.subplots(figsize=(6, 5))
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
#: Display label and scale of parameters that are fractions (shown in %).
PARAMETER_LABELS = {
    "Y1o": ("operating point Y1o [% of L]", 100.0),
    "Ymso": ("operating point Ymso [% of L]", 100.0),
    "dm23": ("mass asymmetry Δm23 = m2/m3 − 1 [%]", 100.0),
}


def parameter_label(name: str) -> tuple[str, float]:
    """(axis label, display scale) of a parameter: fractions in %, others as given."""
    if name in PARAMETER_LABELS:
        return PARAMETER_LABELS[name]
    if name.startswith("dm"):
        return (f"mass deviation {name} [%]", 100.0)
    return (f"{name} [file units]", 1.0)


def cnmp_map_figure(study, title: str = ""):
    """Fig. 6-style map: D (eq. 8) over two parameters, the CNMP region black.

    ``study`` is a :class:`flexnet.studies.CnmpMap` over two axes (first axis
    on x).  D > 0 is coloured by log₁₀ D (scaled D); D < 0 — one CNMP quartet —
    is black; the D = 0 contour is drawn.  Without D (not 4 DOF) the number of
    CNMP zeros is shown.
    """
    from matplotlib.patches import Patch

    names = list(study.axes)
    if len(names) != 2:
        raise ValueError("a CNMP map figure needs a two-parameter grid")
    (xl, xs), (yl, ys) = parameter_label(names[0]), parameter_label(names[1])
    x, y = study.axes[names[0]] * xs, study.axes[names[1]] * ys
    fig, ax = plt.subplots(figsize=(7, 5.2))
    region = study.region.astype(float).T
    if study.discriminant is not None:
        D = study.discriminant.T
        positive = np.where(D > 0, D, np.nan)
        floor = np.nanpercentile(positive, 1) if np.any(D > 0) else 1e-12
        levels = np.linspace(np.log10(floor), np.log10(np.nanmax(positive)), 15)
        cs = ax.contourf(
            x, y, np.log10(np.clip(positive, floor, None)), levels=levels, cmap="viridis", extend="min"
        )
        fig.colorbar(cs, ax=ax, label="log₁₀ D (scaled D of eq. 8, D > 0)")
        ax.contour(x, y, D, levels=[0.0], colors="white", linewidths=1.0)
    else:
        cs = ax.contourf(x, y, study.cnmp.T, cmap="Greys")
        fig.colorbar(cs, ax=ax, label="number of CNMP zeros")
    ax.contourf(x, y, region, levels=[0.5, 1.5], colors="black")
    ax.legend(handles=[Patch(color="black", label="CNMP zeros (D < 0)")], loc="upper left", fontsize="small")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(
        title or f"{study.result.mechanism}: CNMP region of {study.result.input} → {study.result.output}"
    )
    return fig


def veering_figure(study, title: str = ""):
    """Fig. 7-style plot: loci [Hz] of a MAC-tracked mode pair and their shape components.

    ``study`` is a :class:`flexnet.studies.Veering`.  Top: the two tracked
    loci and the refined closest approach.  Below: the unit-norm shape
    components of each tracked mode (signs continuous along the path).
    """
    label, scale = parameter_label(study.parameter)
    p = study.values * scale
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 9), gridspec_kw={"height_ratios": [1.3, 1, 1]})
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
        f"{' %' if scale == 100 else ''}, {study.minimum_frequency_hz:.2f} Hz, "
        f"gap {study.minimum_gap_hz:.3g} Hz",
    )
    axes[0].set_ylabel("natural frequency [Hz]")
    axes[0].legend(fontsize="small")
    styles = ["-", "--", "-.", ":"]
    for k, mode in enumerate(study.modes):
        ax = axes[k + 1]
        for c, name in enumerate(study.independent):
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


def tolerance_figure(studies, title: str = ""):
    """P(CNMP) with its confidence band versus operating point.

    ``studies`` is a sequence of ``(label, Tolerance)`` pairs drawn together.
    """
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, t in studies:
        xl, xs = parameter_label(t.operating_param)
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
