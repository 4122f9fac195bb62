"""The figure of an identification: measured frequency responses against the
fitted model's, with the relative residual (presentation only).

The responses come from :func:`flexnet.format.frf.read_frf` and from the
fitted model evaluated at the measured frequencies; nothing here fits.  Save
the figure with :func:`flexnet.viz.figures.save`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from flexnet.viz.display import db_label
from flexnet.viz.figures import new_figure

__all__ = ["FitCurve", "fit_figure", "relative_residual"]


@dataclass(frozen=True, eq=False)
class FitCurve:
    """One measured response and the fitted model's at the same frequencies.

    Attributes
    ----------
    label
        What the curve is, for the legend: the operating point ``"Ymso = 1.5 mm"``.
    frequency_hz
        Frequencies [Hz], positive.
    measured, fitted
        Complex responses at those frequencies, in ``unit``.
    unit
        The responses' unit: ``"m/N"``, ``"rad/(N m)"``, ...
    """

    label: str
    frequency_hz: np.ndarray
    measured: np.ndarray
    fitted: np.ndarray
    unit: str = "m/N"

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency_hz", np.asarray(self.frequency_hz, dtype=float))
        for name in ("measured", "fitted"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=complex))
        shapes = {a.shape for a in (self.frequency_hz, self.measured, self.fitted)}
        if len(shapes) != 1 or self.frequency_hz.ndim != 1:
            raise ValueError(f"curve {self.label!r}: frequency_hz, measured and fitted need one 1-D shape")


def relative_residual(measured: np.ndarray, fitted: np.ndarray) -> np.ndarray:
    """|measured − fitted| / |measured| at each frequency [1] (NaN where measured is 0).

    >>> relative_residual(np.array([2.0, 1j]), np.array([1.0, 1j]))
    array([0.5, 0. ])
    """
    measured = np.asarray(measured, dtype=complex)
    magnitude = np.abs(measured)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(magnitude > 0, np.abs(measured - np.asarray(fitted)) / magnitude, np.nan)


def _phase_deg(measured: np.ndarray, fitted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unwrapped phases [deg], the fitted one on the measured one's branch at the first frequency."""
    measured_deg = np.degrees(np.unwrap(np.angle(measured)))
    fitted_deg = np.degrees(np.unwrap(np.angle(fitted)))
    if measured_deg.size:
        fitted_deg += 360.0 * np.round((measured_deg[0] - fitted_deg[0]) / 360.0)
    return measured_deg, fitted_deg


def _decibels(values: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(values))


def fit_figure(curves: list[FitCurve], title: str | None = None) -> Figure:
    """Measured against fitted responses: three panels over one logarithmic frequency axis [Hz].

    * magnitude [dB re 1 unit]: measured as markers, fitted as a line, one colour per curve;
    * phase [deg], unwrapped, the same way;
    * relative residual |measured − fitted| / |measured| [1], on a logarithmic axis
      (0.01 is a 1 % misfit), as markers joined by a thin line.

    Curves of different units share the axes, each labelled with its unit.

    Raises
    ------
    ValueError
        When ``curves`` is empty.
    """
    if not curves:
        raise ValueError("fit_figure needs at least one curve")
    units = sorted({c.unit for c in curves})
    fig = new_figure((7.0, 8.0))
    ax_mag, ax_phase, ax_res = fig.subplots(3, 1, sharex=True)
    for k, curve in enumerate(curves):
        colour = f"C{k % 10}"
        label = curve.label if len(units) == 1 else f"{curve.label} [{curve.unit}]"
        f = curve.frequency_hz
        ax_mag.semilogx(f, _decibels(curve.measured), "o", ms=3, color=colour, mfc="none")
        ax_mag.semilogx(f, _decibels(curve.fitted), "-", lw=1.2, color=colour, label=label)
        measured_deg, fitted_deg = _phase_deg(curve.measured, curve.fitted)
        ax_phase.semilogx(f, measured_deg, "o", ms=3, color=colour, mfc="none")
        ax_phase.semilogx(f, fitted_deg, "-", lw=1.2, color=colour)
        ax_res.semilogx(f, relative_residual(curve.measured, curve.fitted), ".-", lw=0.6, color=colour)
    unit = units[0] if len(units) == 1 else "unit of each curve"
    ax_mag.set_ylabel(f"magnitude [{db_label(unit)}]")
    ax_phase.set_ylabel("phase [deg]")
    ax_res.set_ylabel("|measured − fitted| / |measured| [1]")
    ax_res.set_xlabel("frequency [Hz]")
    if not any(np.any(line.get_ydata() > 0) for line in ax_res.get_lines()):
        ax_res.set_ylim(1e-16, 1.0)  # exact fits only: a log axis would have nothing to scale to
    ax_res.set_yscale("log")
    for ax in (ax_mag, ax_phase, ax_res):
        ax.grid(True, which="both", alpha=0.3)
    kinds = [
        Line2D([], [], ls="none", marker="o", ms=3, mfc="none", color="0.3", label="measured"),
        Line2D([], [], ls="-", color="0.3", label="fitted"),
    ]
    ax_mag.legend(handles=ax_mag.get_legend_handles_labels()[0] + kinds, fontsize="small", ncol=2)
    if title:
        ax_mag.set_title(title)
    fig.tight_layout()
    return fig
