"""Figures of design statics: load–deflection and stress curves."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from flexnet.viz.figures import new_figure

__all__ = ["load_deflection_figure"]


def load_deflection_figure(
    x: np.ndarray,
    x_label: str,
    loads: Mapping[str, np.ndarray],
    load_label: str,
    stresses_pa: Mapping[str, np.ndarray],
    strengths_pa: Mapping[str, float | None] | None = None,
    title: str = "",
):
    """Two panels over one axis ``x`` (already in the units of ``x_label``):
    the load–deflection curves ``loads`` (in the units of ``load_label``) and
    each element's largest stress [shown in MPa], with its strength dashed.

    Curves that are NaN everywhere (no equilibrium, stress not known) are left out;
    a panel without any curve says so.
    """
    fig = new_figure((7.0, 6.4))
    top, bottom = fig.subplots(2, 1, sharex=True)
    drawn = 0
    for label, values in loads.items():
        if np.any(np.isfinite(values)):
            top.plot(x, values, marker=".", label=label)
            drawn += 1
    top.set_ylabel(load_label)
    top.grid(True, alpha=0.3)
    if drawn:
        top.legend(fontsize=8)
    if title:
        top.set_title(title)
    _stress_panel(bottom, x, stresses_pa, strengths_pa or {})
    bottom.set_xlabel(x_label)
    fig.tight_layout()
    return fig


def _stress_panel(ax, x, stresses_pa, strengths_pa) -> None:
    shown = 0
    for name, values in stresses_pa.items():
        if not np.any(np.isfinite(values)):
            continue
        (line,) = ax.plot(x, np.asarray(values) / 1e6, marker=".", label=name)
        strength = strengths_pa.get(name)
        if strength:
            ax.axhline(strength / 1e6, color=line.get_color(), linestyle="--", linewidth=0.8)
        shown += 1
    ax.set_ylabel("largest stress [MPa] (dashed: strength)")
    ax.grid(True, alpha=0.3)
    if shown:
        ax.legend(fontsize=8, ncol=2)
    else:
        ax.text(
            0.5,
            0.5,
            "no element's stress is known\n(the file gives no section)",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
