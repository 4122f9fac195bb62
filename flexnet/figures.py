"""Figures of the dynamics (presentation only): Bode plots, pole–zero maps.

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

__all__ = ["bode_figure", "pole_zero_figure", "save"]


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
