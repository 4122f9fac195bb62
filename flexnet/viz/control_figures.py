"""Figures for control questions (presentation only): the Bode grid and
singular values of a square channel set, and maps of the bandwidth limit
that right-half-plane zeros impose.

Every function takes results computed elsewhere (:mod:`flexnet.analysis.transmission`,
:mod:`flexnet.analysis.limits`, :mod:`flexnet.studies.sweep`) and returns a matplotlib Figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from flexnet.viz.display import db_label
from flexnet.viz.figures import new_figure, parameter_label

__all__ = ["bode_matrix_figure", "band_limit_map_figure"]


def bode_matrix_figure(response, title: str = "", units: Sequence[Sequence[str]] | None = None):
    """Magnitude [dB re 1 unit of the entry] and phase [deg] of every entry of a p × p
    :class:`~flexnet.analysis.transmission.FrequencyResponseMatrix`, and its singular
    values in the bottom row.

    ``units`` are the entries' units, ``[output][input]``
    (:meth:`flexnet.model.quantities.Units.channels`; default m/N each).  When
    they differ, every panel names its own and the singular values, of a matrix
    of mixed units, are labelled so.
    """
    p = len(response.inputs)
    units = units or [["m/N"] * p for _ in range(p)]
    uniform = len({u for row in units for u in row}) == 1
    fig = new_figure((3.6 * p, 2.2 * (2 * p + 1.3)))
    grid = fig.add_gridspec(2 * p + 1, p, height_ratios=[1.0] * (2 * p) + [1.3])
    f = response.f_hz
    for i in range(p):
        for j in range(p):
            entry = response.response[:, i, j]
            mag = fig.add_subplot(grid[2 * i, j])
            phase = fig.add_subplot(grid[2 * i + 1, j], sharex=mag)
            mag.semilogx(f, 20 * np.log10(np.maximum(np.abs(entry), 1e-300)), lw=1.0)
            phase.semilogx(f, np.degrees(np.unwrap(np.angle(entry))), lw=1.0, color="tab:red")
            mag.set_title(f"{response.inputs[j]} → {response.outputs[i]}", fontsize="small")
            mag.tick_params(labelbottom=False)
            if j == 0 or not uniform:
                mag.set_ylabel(f"|G| [{db_label(units[i][j])}]", fontsize="small")
                phase.set_ylabel("phase [deg]", fontsize="small")
            for ax in (mag, phase):
                ax.grid(True, which="both", alpha=0.3)
                ax.tick_params(labelsize="x-small")
    sigma = fig.add_subplot(grid[2 * p, :])
    for k, values in enumerate(response.singular_values.T):
        sigma.semilogx(f, 20 * np.log10(np.maximum(values, 1e-300)), lw=1.2, label=f"σ{k + 1}")
    sigma.set_xlabel("frequency [Hz]")
    sigma.set_ylabel(
        f"singular values [{db_label(units[0][0])}]" if uniform else "singular values [dB, mixed units]"
    )
    sigma.grid(True, which="both", alpha=0.3)
    sigma.legend(fontsize="small")
    fig.suptitle(title or f"{', '.join(response.inputs)} → {', '.join(response.outputs)}")
    fig.tight_layout()
    return fig


def band_limit_map_figure(
    axes: dict,
    band_hz: np.ndarray,
    peak: float,
    epsilon: float,
    title: str = "",
    units: Mapping[str, str | None] | None = None,
):
    """Map of the largest band [Hz] over which |S| ≤ ε can hold with ‖S‖∞ ≤ MS,
    over two parameters (first on x); white where no right-half-plane zero
    limits the band.

    Parameters
    ----------
    axes
        Parameter → values (two entries, grid order).
    band_hz
        The band limit per grid point [Hz] (NaN: unlimited), shape of the grid.
    units
        The unit of a parameter where it is known (``{"th0": "rad"}``, see
        :func:`flexnet.viz.figures.parameter_label`).
    """
    (xn, xv), (yn, yv) = list(axes.items())
    units = units or {}
    (xl, xs), (yl, ys) = parameter_label(xn, units.get(xn)), parameter_label(yn, units.get(yn))
    fig = new_figure((7, 5.2))
    ax = fig.add_subplot()
    data = np.ma.masked_invalid(np.asarray(band_hz, float).T)
    mesh = ax.pcolormesh(np.asarray(xv) * xs, np.asarray(yv) * ys, data, shading="auto", cmap="magma")
    fig.colorbar(mesh, ax=ax, label=f"largest band with |S| ≤ {epsilon:g} and ‖S‖∞ ≤ {peak:g} [Hz]")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(title or "bandwidth limit from right-half-plane zeros (white: not limited)")
    return fig
