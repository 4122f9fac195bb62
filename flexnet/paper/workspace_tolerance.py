"""P(CNMP) over the XY stage's workspace: the map, and its section of ``flexnet reproduce``.

The map is :func:`flexnet.studies.tolerance_grid` on ``mechanisms/xy_stage.yaml``
over :data:`GRID` (Xmso, Ymso from −5 % to 5 % of L), for both channels
(:data:`CHANNELS`), with the tolerance of the other Monte Carlo studies of the
report (every stage mass off by σ = ``MC_SIGMA``, normal, seed ``MC_SEED``,
:mod:`flexnet.paper.beyond`) and :data:`SAMPLES` samples per point.  It takes
minutes, so ``reproduce`` reads its counts from the package data
(``flexnet/paper/cached/workspace_tolerance.json``, written by
``python benchmarks/workspace_tolerance_study.py``) and never recomputes it.
Units: operating points as fractions of L, probabilities as fractions (both
shown in %).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from flexnet.model.mechanism import load
from flexnet.paper.beyond import MC_SEED, MC_SIGMA
from flexnet.paper.fe_cache import cached_data, provenance
from flexnet.studies.findings import Section, Table
from flexnet.studies.monte_carlo import ToleranceGrid, ToleranceOptions, tolerance_grid, wilson_interval

__all__ = [
    "WORKSPACE_TOLERANCE",
    "REGENERATE",
    "GRID",
    "SAMPLES",
    "CHANNELS",
    "workspace_options",
    "workspace_maps",
    "maps_from_cache",
    "map_findings",
    "workspace_tolerance_note",
    "workspace_tolerance_section",
]

#: The cached map (package data in ``flexnet/paper/cached``).
WORKSPACE_TOLERANCE = "workspace_tolerance.json"
#: The command that regenerates it.
REGENERATE = "python benchmarks/workspace_tolerance_study.py"
#: The workspace [fraction of L]: |Xmso|, |Ymso| ≤ 5 %, 41 values each (steps of 0.25 % of L).
GRID = {"Xmso": np.linspace(-0.05, 0.05, 41), "Ymso": np.linspace(-0.05, 0.05, 41)}
#: Monte Carlo samples per operating point.
SAMPLES = 1000
#: The channels mapped: (input, output).
CHANNELS = (("Fx", "Xms"), ("Fy", "Yms"))
#: The operating points [fraction of L] of the section's coarse table.
TABLE_AT = (-0.05, -0.025, 0.0, 0.025, 0.05)


def workspace_options(samples: int = SAMPLES) -> ToleranceOptions:
    """The tolerance of the map: every stage mass off by σ = ``MC_SIGMA``, normal, seed ``MC_SEED``."""
    return ToleranceOptions(mass_sigma=MC_SIGMA, samples=samples, seed=MC_SEED)


def workspace_maps(
    path: str | Path,
    grid: dict[str, np.ndarray] | None = None,
    samples: int = SAMPLES,
    backend: str = "local",
    scheduler: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[tuple[tuple[str, str], ToleranceGrid]]:
    """((input, output), map) of each of :data:`CHANNELS` over ``grid`` (:data:`GRID`)."""
    mech, options = load(path), workspace_options(samples)
    maps = []
    for channel in CHANNELS:
        t = tolerance_grid(mech, *channel, grid or GRID, options, backend=backend, scheduler=scheduler)
        maps.append((channel, t))
        if progress:
            progress(f"{channel[0]} → {channel[1]}: {maps[-1][1].elapsed_s:.1f} s")
    return maps


def maps_from_cache(cache: dict) -> list[tuple[tuple[str, str], ToleranceGrid]]:
    """The cached maps as :class:`~flexnet.studies.ToleranceGrid` (intervals recomputed from the counts)."""
    s = cache["settings"]
    options = ToleranceOptions(
        mass_sigma=s["mass_sigma"],
        stiffness_sigma=s["stiffness_sigma"],
        distribution=s["distribution"],
        samples=s["samples"],
        seed=s["seed"],
        confidence=s["confidence"],
    )
    maps = []
    for c in cache["channels"]:
        counts = np.asarray(c["counts"], int)
        lower, upper = wilson_interval(counts, options.samples, options.confidence)
        grid = ToleranceGrid(
            operating_params=list(s["operating_params"]),
            operating_values=[np.asarray(v, float) for v in s["operating_values"]],
            probability=counts / options.samples,
            lower=lower,
            upper=upper,
            counts=counts,
            options=options,
            elapsed_s=c["elapsed_s"],
            notes=list(c["notes"]),
        )
        maps.append(((c["input"], c["output"]), grid))
    return maps


def _channel_findings(t: ToleranceGrid) -> dict:
    """Where one map is high, its largest value and its symmetries [fractions]."""
    x, y = t.operating_values
    P = t.probability
    i, j = np.unravel_index(int(np.argmax(P)), P.shape)
    zero = np.argwhere(t.counts == 0)
    sign = np.sign(x)[:, None] * np.sign(y)[None, :]
    return {
        "largest": float(P[i, j]),
        "largest_interval": [float(t.lower[i, j]), float(t.upper[i, j])],
        "largest_at": [float(x[i]), float(y[j])],
        "mean": float(P.mean()),
        "share_above_half": float(np.mean(P >= 0.5)),
        "below_one_percent": int(np.count_nonzero(P < 0.01)),
        "mean_opposite_signs": float(P[sign < 0].mean()) if (sign < 0).any() else None,
        "mean_same_signs": float(P[sign > 0].mean()) if (sign > 0).any() else None,
        "zero_points": int(zero.shape[0]),
        "zero_at_x": sorted({float(x[k]) for k in zero[:, 0]}),
        "zero_at_y": sorted({float(y[k]) for k in zero[:, 1]}),
        "centre": float(P[np.argmin(np.abs(x)), np.argmin(np.abs(y))]),
        # symmetries: the largest difference [fraction] between P and its image
        "mirror_x": float(np.abs(P - P[::-1, :]).max()),
        "mirror_y": float(np.abs(P - P[:, ::-1]).max()),
        "rotation_180": float(np.abs(P - P[::-1, ::-1]).max()),
        "rotation_180_mean": float(np.abs(P - P[::-1, ::-1]).mean()),
    }


def map_findings(maps: list[tuple[tuple[str, str], ToleranceGrid]]) -> dict:
    """The findings of each channel's map, by ``"IN→OUT"``, and how far the second
    channel's map is the first's with Xmso and Ymso swapped (``swapped``)."""
    out = {f"{i}→{o}": _channel_findings(t) for (i, o), t in maps}
    if len(maps) == 2 and maps[0][1].shape == maps[1][1].shape[::-1]:
        a, b = maps[0][1].probability, maps[1][1].probability
        out["swapped"] = {"largest": float(np.abs(a - b.T).max()), "mean": float(np.abs(a - b.T).mean())}
    return out


def _pct(value: float) -> str:
    """A fraction in % to 0.1."""
    return f"{100 * value:.1f}"


def _signed(value: float, digits: int) -> str:
    """A fraction in % with its sign (none for 0), e.g. −2.50."""
    text = f"{100 * value:+.{digits}f}"
    return text[1:] if float(text) == 0 else text.replace("-", "−")


def _at(x: float, y: float) -> str:
    return f"Xmso = {_signed(x, 2)} %, Ymso = {_signed(y, 2)} %"


def _zero_text(f: dict) -> str:
    """Where P(CNMP) is 0 exactly (no sample of any point there has CNMP zeros)."""
    if not f["zero_points"]:
        return "nowhere 0"
    if f["zero_at_y"] == [0.0]:
        return f"0 exactly on the line Ymso = 0 ({f['zero_points']} points) and nowhere else"
    if f["zero_at_x"] == [0.0]:
        return f"0 exactly on the line Xmso = 0 ({f['zero_points']} points) and nowhere else"
    return f"0 at {f['zero_points']} points"


def _summary_table(cache: dict, findings: dict) -> Table:
    """One row per channel: largest P(CNMP) and where, the zero set, the mean, the symmetries."""
    rows = []
    for c in cache["channels"]:
        f = findings[f"{c['input']}→{c['output']}"]
        low, high = f["largest_interval"]
        rows.append(
            [
                f"{c['input']} → {c['output']}",
                f"{_pct(f['largest'])} [{_pct(low)}, {_pct(high)}]",
                _at(*f["largest_at"]),
                _zero_text(f),
                _pct(f["mean"]),
                _pct(f["share_above_half"]),
                f"{_pct(f['rotation_180'])} / {_pct(f['mirror_x'])} / {_pct(f['mirror_y'])}",
            ]
        )
    header = [
        "channel",
        "largest P(CNMP) [%, 95 % interval]",
        "at",
        "P(CNMP)",
        "mean over the map [%]",
        "share of the map with P ≥ 50 % [%]",
        "largest |P − image| [points of %]: 180° / mirror X / mirror Y",
    ]
    return Table(header, rows, left=4)


def _coarse_table(maps) -> Table:
    """P(CNMP) [%] of both channels at the operating points :data:`TABLE_AT`."""
    rows = []
    for (i, o), t in maps:
        x, y = t.operating_values
        cols = [int(np.argmin(np.abs(y - v))) for v in TABLE_AT]
        for v in TABLE_AT:
            k = int(np.argmin(np.abs(x - v)))
            rows.append([f"{i} → {o}", _signed(x[k], 1)] + [_pct(t.probability[k, m]) for m in cols])
    header = ["channel", "Xmso [% of L]", *[f"Ymso = {_signed(v, 1)} % [%]" for v in TABLE_AT]]
    return Table(header, rows, left=2)


def workspace_tolerance_note(cache: dict, findings: dict | None = None) -> str:
    """The section's findings in a few sentences, from the cached map."""
    findings = findings or map_findings(maps_from_cache(cache))
    s = cache["settings"]
    (x, y) = s["operating_values"]
    parts = [
        f"Cached: {cache['regenerate']}, computed {cache['computed_utc']} in {cache['wall_time_s']:.0f} s "
        f"({len(x)} × {len(y)} operating points, {s['samples']} samples each, {len(cache['channels'])} channels, "
        f"every stage mass off by σ = {100 * s['mass_sigma']:g} %, seed {s['seed']})."
    ]
    for c in cache["channels"]:
        f = findings[f"{c['input']}→{c['output']}"]
        quadrants = (
            f"; mean {_pct(f['mean_opposite_signs'])} % where Xmso and Ymso have opposite signs, "
            f"{_pct(f['mean_same_signs'])} % where they have the same sign"
            if f["mean_same_signs"] is not None and f["mean_opposite_signs"] is not None
            else ""
        )
        parts.append(
            f"{c['input']} → {c['output']}: P(CNMP) is {_zero_text(f)} (below 1 % at "
            f"{f['below_one_percent'] - f['zero_points']} more points); largest {_pct(f['largest'])} % at "
            f"{_at(*f['largest_at'])}{quadrants}; {_pct(f['share_above_half'])} % of the map has P ≥ 50 %."
        )
    rotation = [findings[f"{c['input']}→{c['output']}"] for c in cache["channels"]]
    parts.append(
        "Turned by 180° the stage maps onto itself but its actuators move (xl to xr, yb to yt): P(x, y) and "
        f"P(−x, −y) differ by {', '.join(_pct(f['rotation_180_mean']) for f in rotation)} points on average "
        f"(at most {', '.join(_pct(f['rotation_180']) for f in rotation)}); mirrored in X or Y by up to "
        f"{_pct(max(max(f['mirror_x'], f['mirror_y']) for f in rotation))} points: no mirror symmetry."
    )
    if "swapped" in findings:
        parts.append(
            "Reflected about the diagonal the stage maps onto itself with Fx → Xms as Fy → Yms: the second "
            f"channel's map is the first's with Xmso and Ymso swapped to within {_pct(findings['swapped']['mean'])} "
            f"points on average (at most {_pct(findings['swapped']['largest'])}), sampling noise: the binomial "
            f"standard deviation of a difference is up to {_pct(np.sqrt(0.5 / s['samples']))} points."
        )
    return " ".join(parts)


def workspace_tolerance_section(cache: dict | None = None) -> Section:
    """Beyond the paper: P(CNMP) over the XY stage's workspace.  From the cached map
    (``cache``: its JSON, read from the package data when None)."""
    cache = cache or cached_data(WORKSPACE_TOLERANCE)
    maps = maps_from_cache(cache)
    findings = map_findings(maps)
    note = workspace_tolerance_note(cache, findings)
    body = [
        "<p>P(CNMP) of <code>mechanisms/xy_stage.yaml</code> over the workspace |Xmso|, |Ymso| ≤ 5 % of L, "
        "both channels, under random stage-mass deviations (<code>flexnet.studies.tolerance_grid</code>). "
        f"Not recomputed here: <code>{REGENERATE}</code> regenerates it (figure: "
        "docs/workspace-tolerance.png).</p>",
        _summary_table(cache, findings),
        _coarse_table(maps),
        f"<p>{note}</p>",
    ]
    data = {
        **provenance(cache),
        "settings": cache["settings"],
        "findings": findings,
        "probability": {f"{i}→{o}": t.probability for (i, o), t in maps},
    }
    return Section(
        "workspace_tolerance", "Beyond the paper: P(CNMP) over the XY stage's workspace", body, note, data
    )
