"""The sections of ``flexnet reproduce`` that go beyond the paper: the
beams' own mass (beside the cached beam finite-element figures), stages that
rotate on beams that stretch, and what CNMP zeros cost a controller.

Presentation only, like :mod:`flexnet.viz.report`: every number comes from
:mod:`flexnet.analysis`, :mod:`flexnet.studies`, :mod:`flexnet.studies.sweep`,
:mod:`flexnet.analysis.limits`, :mod:`flexnet.analysis.transmission`,
:mod:`flexnet.analysis.cnmp_physics`, the mode pairing of :mod:`flexnet.checks.fe.compare`
and the band-edge refinement of :mod:`flexnet.checks.fe.maps`, or from the FE
results shipped as package data (``flexnet/paper/cached``; the report runs without
OpenSeesPy).  Units: frequencies in Hz, operating points and mass
asymmetries as fractions (shown in %), rotations in rad (shown in µrad).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from flexnet import analysis
from flexnet.model.mechanism import Mechanism, load
from flexnet.paper import published as paper
from flexnet.paper.fe_cache import FE_TABLE1, cached_cnmp_map, cached_data, provenance
from flexnet.studies.findings import Figure, Section, Table

__all__ = [
    "RHO",
    "EDGES_AT",
    "EDGE_TOLERANCE",
    "PEAK",
    "EPSILON",
    "BAND_HZ",
    "band_edges",
    "describe_mode",
    "beam_mass_section",
    "rotating_beams_section",
    "control_section",
]

#: Aluminium beams [kg/m³] (docs/theory.md, section 12): 4.0 g per parallelogram.
RHO = 2700.0
#: Mass asymmetries dm23 at which band edges are refined (those of the FE cache).
EDGES_AT = (0.01, 0.02, 0.05)
#: Bracket of a refined band edge in Y1o [fraction of L]: 0.01 % of L, as in the FE cache.
EDGE_TOLERANCE = 1e-4
#: Sensitivity peak ‖S‖∞ ≤ MS and level |S| ≤ ε over the band of the bandwidth limit.
PEAK, EPSILON = 2.0, 0.5
#: The band [Hz] whose smallest possible ‖S‖∞ is shown (just above the SR4DOF's CNMP pairs).
BAND_HZ = 160.0
#: Monte Carlo of manufacturing tolerances: samples, σ of every stage mass, seed.
MC_SAMPLES, MC_SIGMA, MC_SEED = 4000, 0.02, 2017
#: The XY stage of real beams: operating points Ymso [fraction of L].
XY_OPERATING_POINTS = (0.03, 0.063)
#: The lever amplifier: a small and a large input stroke [m].
LEVER_STROKES = (0.05e-3, 0.5e-3)
FE_TABLE1_SCRIPT = "python benchmarks/fe_table1.py"

Step = Callable[[str], None]


def _pct(value: float, digits: int = 2) -> str:
    """A fraction as a percentage, e.g. 0.0424 → '4.24'."""
    return f"{100 * value:.{digits}f}"


def _signed_pct(value: float, digits: int = 3) -> str:
    text = f"{100 * value:+.{digits}f}"
    return text.replace("-", "−")


def _beam_mass_kg(mech: Mechanism) -> float:
    """The beam mass of one parallelogram of ``mech`` [kg] (the SR4DOF's are all equal)."""
    return max((e.own_mass for e in mech.elements), default=0.0)


# ------------------------------------------------------------------ band edges
def _cnmp_count(mech: Mechanism, input: str, output: str, first: str, second: str, at: float):
    def count(value: float) -> int:
        model = mech.with_parameters(**{first: float(value), second: at}).linearize()
        return analysis.zeros(model, input, output).classes["CNMP"]

    return count


def band_edges(
    mech: Mechanism,
    input: str,
    output: str,
    study,
    at: Sequence[float] = EDGES_AT,
    tolerance: float = EDGE_TOLERANCE,
) -> dict[str, list[tuple[float, float]]]:
    """The CNMP bands along the first axis of a two-parameter
    :class:`~flexnet.studies.CnmpMap` at values ``at`` of the second (which
    must be on its grid), each edge bisected to ``tolerance`` by
    :func:`flexnet.checks.fe.maps.cnmp_bands`: ``{f"{value:g}": [(low, high), ...]}``."""
    from flexnet.checks.fe.maps import cnmp_bands

    (first, values), (second, others) = study.axes.items()
    edges = {}
    for value in at:
        column = int(np.argmin(np.abs(others - value)))
        if abs(others[column] - value) > 1e-9:
            raise ValueError(f"{second} = {value:g} is not on the map's grid")
        count = _cnmp_count(mech, input, output, first, second, value)
        edges[f"{value:g}"] = cnmp_bands(values, study.cnmp[:, column], count, tolerance)
    return edges


def _bands_text(bands: list, end: float) -> str:
    """Bands in % of L: '4.24–7.65', an edge at the grid's end marked."""
    if not bands:
        return "none"
    parts = []
    for low, high in bands:
        top = f"{100 * end:g} (end of the grid)" if high >= end else _pct(high)
        parts.append(f"{_pct(low)}–{top}")
    return ", ".join(parts)


def _edge_shifts(before: dict, after: dict, end: float) -> dict[str, dict[str, float | None]]:
    """Shift of the lower and upper edge [fraction of L] per dm23 where both have one band
    (None for an edge at the grid's end or where a band is missing)."""
    shifts = {}
    for key, old in before.items():
        new = after.get(key, [])
        if len(old) != 1 or len(new) != 1:
            shifts[key] = {"lower": None, "upper": None}
            continue
        (a, b), (c, d) = old[0], new[0]
        shifts[key] = {"lower": c - a, "upper": None if max(b, d) >= end else d - b}
    return shifts


def _shift_text(shifts: dict) -> str:
    def side(name: str) -> str:
        known = [(k, v[name]) for k, v in shifts.items() if v[name] is not None]
        if not known:
            return f"the {name} edge is beyond the grid"
        values = ", ".join(f"{100 * v:+.2f}" for _, v in known)
        where = ", ".join(f"{100 * float(k):g}" for k, _ in known)
        return f"the {name} edge by {values} % of L (dm23 = {where} %)"

    return f"{side('lower')} and {side('upper')}"


def _edges_table(edges: dict[str, dict], labels: dict[str, str], end: float) -> str:
    """CNMP bands in Y1o: rows dm23, one column per model (``labels``: model key → column title)."""
    keys = list(next(iter(edges.values())))
    rows = [[f"{100 * float(k):g} %", *(_bands_text(edges[n][k], end) for n in labels)] for k in keys]
    return Table(["dm23", *(f"{title}: CNMP band [% of L]" for title in labels.values())], rows)


# ------------------------------------------------------------------ veering
def _veering_cases(cases: dict[str, tuple[str, Mechanism]], values: np.ndarray) -> dict[str, dict]:
    """Closest approach of modes 3 and 4 along Y1o for each ``key: (label, mechanism)``."""
    from flexnet.studies.mode_tracking import veering

    out = {}
    for key, (label, mech) in cases.items():
        v = veering(mech, "Y1o", values, (3, 4))
        out[key] = {
            "label": label,
            "kind": v.kind,
            "Y1o": v.minimum_parameter,
            "frequency_hz": v.minimum_frequency_hz,
            "gap_hz": v.minimum_gap_hz,
        }
    return out


def _veering_html(cases: dict[str, dict]) -> str:
    rows = [
        [c["label"], c["kind"], f"{100 * c['Y1o']:.2f}", f"{c['frequency_hz']:.2f}", f"{c['gap_hz']:.3g}"]
        for c in cases.values()
    ]
    return Table(["model (dm23 = 0)", "kind", "closest Y1o [% of L]", "frequency [Hz]", "gap [Hz]"], rows)


def _veering_text(cases: dict[str, dict]) -> str:
    a, b = list(cases.values())[:2]
    return (
        f"modes 3 and 4 at dm23 = 0 meet ({a['kind']}) at Y1o = {100 * a['Y1o']:.2f} % and "
        f"{a['frequency_hz']:.1f} Hz {a['label']}, {b['kind']} at {100 * b['Y1o']:.2f} % and "
        f"{b['frequency_hz']:.1f} Hz {b['label']} ({100 * (b['Y1o'] - a['Y1o']):+.2f} % of L, "
        f"{b['frequency_hz'] - a['frequency_hz']:+.1f} Hz)"
    )


# ------------------------------------------------------------------ 1. beam mass
def _table1_rows(path: Path, dm23: float, fe_case: dict) -> tuple[list, dict]:
    massless = analysis.modes(load(path, Y1o=paper.TABLE1_Y1O, dm23=dm23).linearize()).frequencies_hz
    heavy = analysis.modes(load(path, Y1o=paper.TABLE1_Y1O, dm23=dm23, rho=RHO).linearize()).frequencies_hz
    fe = np.array(fe_case["fe_hz"])
    published = np.array(paper.TABLE1[dm23].frequencies_hz)
    rows = [
        ["lumped, massless beams (the paper's model)", *map(float, massless)],
        [f"lumped, beam mass (ρ = {RHO:g} kg/m³)", *map(float, heavy)],
        ["FE, distributed beam mass (cached)", *map(float, fe)],
        ["FE / lumped with beam mass − 1 [%]", *(_signed_pct(d) for d in fe / heavy - 1)],
        ["beam mass: with / without − 1 [%]", *(_signed_pct(d, 2) for d in heavy / massless - 1)],
        ["paper (massless beams)", *map(float, published)],
    ]
    data = {
        "massless_hz": massless,
        "beam_mass_hz": heavy,
        "fe_hz": fe,
        "paper_hz": published,
        "fe_minus_lumped": fe / heavy - 1,
        "beam_mass_shift": heavy / massless - 1,
        "cache_lumped_hz": fe_case["lumped_hz"],
        "cache_current": bool(np.allclose(fe_case["lumped_hz"], heavy, rtol=1e-6, atol=0)),
    }
    return rows, data


def _table1_with_beam_mass(path: Path) -> tuple[list[str], dict, str]:
    cache = cached_data(FE_TABLE1)
    cases = {c["dm23"]: c for c in cache["cases"]}
    body, data = [], {}
    for dm23 in paper.TABLE1:
        rows, data[f"dm23={dm23}"] = _table1_rows(path, dm23, cases[dm23])
        header = [f"Y1o = {paper.TABLE1_Y1O:.0%}, Δm23 = {dm23:.0%}", *(f"f{k} [Hz]" for k in range(1, 5))]
        body.append(Table(header, rows))
    worst = max(float(np.max(np.abs(d["fe_minus_lumped"]))) for d in data.values())
    drop = min(float(np.min(d["beam_mass_shift"])) for d in data.values())
    stale = [k for k, d in data.items() if not d["cache_current"]]
    text = (
        f"With aluminium beams the modes that make the CNMP zeros drop by up to {-100 * drop:.1f} %; "
        f"the lumped model with beam mass is within {100 * worst:.3f} % of the beam FE with distributed mass. "
        f"The FE column is cached: flexnet/paper/cached/{FE_TABLE1}, computed {cache['computed_utc']} with "
        f"OpenSeesPy {cache['settings']['versions'].get('openseespy', '?')}, "
        f"{cache['settings']['elements_per_beam']} elements per beam, in {cache['wall_time_s']:.1f} s; "
        f"regenerate it with <code>{FE_TABLE1_SCRIPT}</code>."
    )
    if stale:
        text += (
            f" <span class='bad'>The cache's lumped frequencies differ from today's model at {', '.join(stale)}: "
            "regenerate it.</span>"
        )
    return body, {"cases": data, "cache": _cache_summary(cache, FE_TABLE1_SCRIPT)}, text


def _cache_summary(cache: dict, command: str) -> dict:
    settings = cache["settings"]
    return {
        **provenance(cache, command),
        "versions": settings.get("versions", {}),
        "elements_per_beam": settings.get("elements_per_beam"),
    }


def _beam_mass_maps(path: Path, grid: dict, massless) -> tuple[list, dict, str]:
    from flexnet.studies.maps import cnmp_map

    mech = load(path, rho=RHO)
    heavy = cnmp_map(mech, "P", "X1", grid)
    end = float(grid["Y1o"][-1])
    edges = {
        "massless": band_edges(load(path), "P", "X1", massless),
        "beam_mass": band_edges(mech, "P", "X1", heavy),
    }
    shifts = _edge_shifts(edges["massless"], edges["beam_mass"], end)
    fig = Figure(
        "cnmp_comparison",
        (heavy.axes, [("SR4DOF P → X1", "massless beams", massless.region, "beam mass", heavy.region)]),
        alt="CNMP map with and without beam mass",
        name="beam-mass-map",
    )
    labels = {"massless": "massless beams", "beam_mass": "beam mass"}
    body = [fig, _edges_table(edges, labels, end)]
    data = {
        "axes": heavy.axes,
        "cnmp_massless": massless.cnmp,
        "cnmp_beam_mass": heavy.cnmp,
        "band_edges": edges,
        "edge_shifts": shifts,
        "points_differing": int(np.count_nonzero(massless.region != heavy.region)),
    }
    text = (
        f"On the Fig. 6 grid ({heavy.result.points} points) the two maps differ at "
        f"{data['points_differing']} points; none has CNMP zeros for dm23 ≤ 0. "
        f"Beam mass moves {_shift_text(shifts)}."
    )
    return body, data, text


def _fe_map_figure(axes: dict, regions: dict) -> Figure:
    """The cached FE CNMP region against the lumped ones, with and without beam mass."""
    fe = regions["fe_cnmp"]
    panels = [
        ("FE against lumped, both with beam mass", "FE", fe, "lumped", regions["lumped_cnmp"]),
        (
            "FE with beam mass against massless lumped",
            "FE",
            fe,
            "lumped, massless",
            regions["lumped_massless_cnmp"],
        ),
    ]
    return Figure("cnmp_comparison", (axes, panels), alt="cached FE CNMP map", name="fe-map")


def _fe_map(edges_live: dict) -> tuple[list, dict, str]:
    """The cached FE CNMP map beside the lumped maps it holds; ``edges_live``: today's lumped
    band edges with beam mass."""

    cache = cached_cnmp_map()
    axes = {k: np.asarray(v, float) for k, v in cache["axes"].items()}
    shape = tuple(v.size for v in axes.values())
    regions = {
        key: np.array([p[key] for p in cache["points"]]).reshape(shape) > 0
        for key in ("fe_cnmp", "lumped_cnmp", "lumped_massless_cnmp")
    }
    fig = _fe_map_figure(axes, regions)
    labels = {
        "fe": "FE, beam mass",
        "lumped_with_beam_mass": "lumped, beam mass",
        "fe_massless": "FE, massless beams",
        "lumped_massless": "lumped, massless beams",
    }
    cached_edges = {key: {k: v[key] for k, v in cache["band_edges"].items()} for key in labels}
    summary = _cache_summary(cache, cache["regenerate"].split(" (")[0])
    summary.update(fe_map_time_s=cache.get("fe_map_time_s"), points=len(cache["points"]))
    fe = regions["fe_cnmp"]
    data = {
        "cache": summary,
        "axes": axes,
        "fe_cnmp": fe,
        "band_edges": cached_edges,
        "same_state_as_fe": {
            "lumped_with_beam_mass": int(np.count_nonzero(fe == regions["lumped_cnmp"])),
            "lumped_massless": int(np.count_nonzero(fe == regions["lumped_massless_cnmp"])),
        },
        "live_lumped_edge_difference": _largest_edge_difference(
            cached_edges["lumped_with_beam_mass"], edges_live
        ),
    }
    body = [fig, _edges_table(cached_edges, labels, float(axes["Y1o"][-1]))]
    return body, data, _fe_map_text(summary, data)


def _largest_edge_difference(cached: dict, live: dict) -> float | None:
    """Largest |cached − live| of corresponding band edges [fraction of L] (None if the bands differ in number)."""
    worst = 0.0
    for key, bands in cached.items():
        other = live.get(key, [])
        if len(other) != len(bands):
            return None
        for a, b in zip(bands, other):
            worst = max(worst, abs(a[0] - b[0]), abs(a[1] - b[1]))
    return worst


def _fe_map_text(summary: dict, data: dict) -> str:
    points = summary["points"]
    versions = summary["versions"]
    when = f"computed {summary['computed']}" if summary["computed"] else "computed"
    stamp = (
        f"{when} with flexnet {versions.get('flexnet', '?')} and OpenSeesPy {versions.get('openseespy', '?')}"
        + ("" if summary["computed"] else " (the file records the versions, not the date)")
    )
    drift = data["live_lumped_edge_difference"]
    same = data["same_state_as_fe"]
    return (
        f"The FE map is cached, not computed here: flexnet/paper/cached/fe_cnmp_sr4dof.json, {stamp}, "
        f"{summary['elements_per_beam']} elements per beam; its {points} FE points took "
        f"{summary['fe_map_time_s']:.0f} s and the whole run {summary['wall_time_s']:.0f} s. Regenerate it with "
        f"<code>{summary['regenerate']}</code>. The lumped model with beam mass has the FE's CNMP state at "
        f"{same['lumped_with_beam_mass']} of {points} points, the massless one at {same['lumped_massless']}: "
        "the beams' mass, not the lumped kinematics, moves the band. "
        + (
            f"Today's lumped band edges with beam mass (refined above) are within {100 * drift:.3f} % of L of the "
            "cache's."
            if drift is not None
            else "<span class='bad'>Today's lumped bands differ in number from the cache's: regenerate it.</span>"
        )
    )


def _beam_mass_summary(data: dict) -> str:
    table = data["table1"]["cases"].values()
    drops = [-100 * float(d["beam_mass_shift"][k]) for d in table for k in (2, 3)]
    worst = max(100 * float(np.max(np.abs(d["fe_minus_lumped"]))) for d in table)
    shifts = [v for edge in data["cnmp_map"]["edge_shifts"].values() for v in edge.values() if v is not None]
    veer = data["veering"]
    same = data["fe_map"]["same_state_as_fe"]
    return (
        f"Aluminium beams ({1e3 * data['beam_mass_per_parallelogram_kg']:.2f} g per parallelogram) lower f3 and f4 "
        f"at Y1o = 5 % by {min(drops):.1f}–{max(drops):.1f} %, and the lumped model with beam mass is within "
        f"{worst:.3f} % of the beam FE (cached). They move the CNMP band's edges up by "
        f"{100 * min(shifts):.2f}–{100 * max(shifts):.2f} % of L and the crossing of modes 3 and 4 at dm23 = 0 "
        f"from Y1o = {100 * veer['massless']['Y1o']:.2f} % to {100 * veer['beam_mass']['Y1o']:.2f} %. The cached FE "
        f"CNMP map has the lumped model's state at {same['lumped_with_beam_mass']} of {data['fe_map']['cache']['points']} "
        f"points with beam mass, at {same['lumped_massless']} without."
    )


def beam_mass_section(path: Path, grid: dict, massless, step: Step) -> Section:
    """Beyond the paper: the SR4DOF with aluminium beams (Table 1, CNMP map and
    band edges, veering) beside the cached beam FE (Table 1, CNMP map).

    ``massless`` is the CNMP map of the paper's model (massless beams) on ``grid``.
    """
    step("beam mass: Table 1")
    body = ["<h3>Table 1 with beam mass</h3>"]
    table_body, table, table_text = _table1_with_beam_mass(path)
    body += [*table_body, f"<p>{table_text}</p>"]
    step("beam mass: CNMP map and band edges")
    map_body, maps, map_text = _beam_mass_maps(path, grid, massless)
    body += ["<h3>The CNMP map with beam mass</h3>", *map_body, f"<p>{map_text}</p>"]
    step("beam mass: veering")
    cases = _veering_cases(
        {
            "massless": ("without beam mass", load(path, dm23=0.0)),
            "beam_mass": ("with beam mass", load(path, dm23=0.0, rho=RHO)),
        },
        np.linspace(0.0, 0.10, 41),
    )
    body += [
        "<h3>The veering point</h3>",
        _veering_html(cases),
        f"<p>The veering point: {_veering_text(cases)}.</p>",
    ]
    step("beam mass: cached FE map")
    fe_body, fe_map, fe_text = _fe_map(maps["band_edges"]["beam_mass"])
    body += ["<h3>The FE CNMP map (cached)</h3>", *fe_body, f"<p>{fe_text}</p>"]
    data = {
        "rho_kg_m3": RHO,
        "beam_mass_per_parallelogram_kg": _beam_mass_kg(load(path, rho=RHO)),
        "table1": table,
        "cnmp_map": maps,
        "veering": cases,
        "fe_map": fe_map,
    }
    section = Section(
        "beam_mass", "Beyond the paper: the beams' own mass", body, _beam_mass_summary(data), data
    )
    return section


# ------------------------------------------------------------------ 2. rotating stages, real beams
#: Unit vectors of the translational coordinates.
_AXIS_VECTORS = {"x": np.array([1.0, 0.0]), "y": np.array([0.0, 1.0])}
#: Share of a mode's kinetic energy the coordinates naming it must cover.
NAMING_SHARE = 0.8


def _motion_word(mech: Mechanism, stages: list[str], axis: str) -> str:
    """'yaw', 'axial on their beams', 'transverse on their flexures' or 'in x'."""
    if axis == "theta":
        return "yaw"
    attached = [e for e in mech.elements if e.beam_direction is not None and set(e.stages) & set(stages)]
    if attached:
        cosines = [abs(float(np.asarray(e.beam_direction) @ _AXIS_VECTORS[axis])) for e in attached]
        nouns = {e.noun for e in attached}
        what = nouns.pop() if len(nouns) == 1 else "flexures"
        whose = "its" if len(stages) == 1 else "their"
        if min(cosines) > 0.99:
            return f"axial on {whose} {what}"
        if max(cosines) < 0.01:
            return f"transverse on {whose} {what}"
    return f"in {axis}"


def _stage_list(stages: list[str]) -> str:
    return f"stage{'s' if len(stages) > 1 else ''} {', '.join(stages)}"


def describe_mode(mech: Mechanism, shape: np.ndarray, weights: np.ndarray) -> str:
    """What moves in a mode, from its shape: the coordinates that carry
    :data:`NAMING_SHARE` of its kinetic energy (share wᵢφᵢ², w the stage mass
    [kg] or inertia [kg m²]), grouped by direction, e.g. "stage 1 yaw",
    "stages 2, 3 axial on their beams (opposed)".

    Parameters
    ----------
    shape
        The mode over ``mech.coordinates`` (any normalization).
    weights
        Mass or inertia of each coordinate (:func:`flexnet.checks.fe.compare.coordinate_weights`).
    """
    share = weights * shape**2
    share = share / share.sum()
    order = np.argsort(-share)
    count = int(np.searchsorted(np.cumsum(share[order]), NAMING_SHARE) + 1)
    groups: dict[str, list[int]] = {}
    for index in order[:count]:
        groups.setdefault(mech.coordinates[index].rpartition(".")[2], []).append(int(index))
    parts = []
    for axis, indices in groups.items():
        stages = [mech.coordinates[i].rpartition(".")[0] for i in indices]
        lead = np.sign(shape[indices[0]])
        together = sorted(s for s, i in zip(stages, indices) if np.sign(shape[i]) == lead)
        against = sorted(s for s, i in zip(stages, indices) if np.sign(shape[i]) != lead)
        stages = sorted(stages)
        word = _motion_word(mech, stages, axis)
        if len(against) == 0:
            parts.append(f"{_stage_list(stages)} {word}" + (" (together)" if len(stages) > 1 else ""))
        elif len(together) == 1 and len(against) == 1:
            parts.append(f"{_stage_list(stages)} {word} (opposed)")
        else:
            parts.append(f"{_stage_list(together)} against {', '.join(against)}, {word}")
    return "; ".join(parts)


def _paired_modes(ideal: Mechanism, beams: Mechanism) -> dict:
    """Modes of both models and each beams mode's ideal partner (mass-weighted MAC over the
    ideal model's coordinates, :func:`flexnet.checks.fe.compare.match_modes`)."""
    from flexnet.checks.fe.compare import coordinate_weights, lumped_modes, match_modes

    ideal_hz, ideal_shapes = lumped_modes(ideal.linearize())
    beams_hz, beams_shapes = lumped_modes(beams.linearize())
    rows = [beams.coordinates.index(c) for c in ideal.coordinates]
    match = match_modes(ideal_shapes, beams_shapes[rows], beams_hz, coordinate_weights(ideal))
    partner: list[int | None] = [None] * beams_hz.size
    for k, rank in enumerate(match.rank):
        partner[int(rank)] = k + 1
    return {
        "beams_hz": beams_hz,
        "ideal_hz": ideal_hz,
        "partner": partner,
        "mac": match.mac,
        "shapes": beams_shapes,
    }


def _mode_table(ideal_path: Path, beams_path: Path, levels: Sequence[float]) -> tuple[list[str], dict]:
    from flexnet.checks.fe.compare import coordinate_weights

    paired = {y: _paired_modes(load(ideal_path, Y1o=y), load(beams_path, Y1o=y)) for y in levels}
    middle = paired[levels[len(levels) // 2]]
    beams = load(beams_path, Y1o=levels[len(levels) // 2])
    weights = coordinate_weights(beams)
    names = [describe_mode(beams, middle["shapes"][:, k], weights) for k in range(middle["beams_hz"].size)]
    rows = []
    for k, name in enumerate(names):
        cells = []
        for y in levels:
            p = paired[y]
            i = p["partner"][k]
            cells.append(f"{p['beams_hz'][k]:.2f}" + (f" / {p['ideal_hz'][i - 1]:.2f}" if i else " (new)"))
        partner = middle["partner"][k]
        rows.append([str(k + 1), name, f"mode {partner}" if partner else "new", *cells])
    header = [
        "mode",
        f"what moves (Y1o = {100 * levels[len(levels) // 2]:g} %)",
        "ideal model",
        *(f"Y1o = {100 * y:g} %: beams / ideal [Hz]" for y in levels),
    ]
    data = {
        "what_moves": names,
        "new_modes": [k + 1 for k, p in enumerate(middle["partner"]) if p is None],
        "levels": list(levels),
        "cases": {f"Y1o={y}": {k: v for k, v in p.items() if k != "shapes"} for y, p in paired.items()},
    }
    new = data["new_modes"]
    text = (
        f"Of the {len(names)} modes of sr4dof_beams, {len(new)} are new (modes {', '.join(map(str, new))}): "
        + "; ".join(f"{k} {names[k - 1]}" for k in new)
        + "; the others are the ideal model's, paired by shape."
    )
    return [Table(header, rows, left=3), f"<p>{text}</p>"], data


def _region_text(ideal, beams, label: str) -> tuple[str, dict]:
    """Does the CNMP region survive in ``beams``, and where did it move?"""
    a, b = ideal.region, beams.region
    dm23 = beams.axes["dm23"]
    stats = {
        "ideal_points": int(a.sum()),
        "beams_points": int(b.sum()),
        "common_points": int((a & b).sum()),
        "beams_points_at_nonpositive_dm23": int(b[:, dm23 <= 0].sum()),
    }
    survives = stats["beams_points"] > 0
    text = (
        f"The CNMP region {'survives' if survives else 'does not survive'} in {label}: CNMP zeros at "
        f"{stats['beams_points']} of {a.size} points (ideal {stats['ideal_points']}, "
        f"{stats['common_points']} in common), "
        + (
            "still none for dm23 ≤ 0"
            if stats["beams_points_at_nonpositive_dm23"] == 0
            else f"{stats['beams_points_at_nonpositive_dm23']} of them at dm23 ≤ 0"
        )
    )
    return text, stats


def _beams_map(ideal_path: Path, beams_path: Path, grid: dict, ideal_map) -> tuple[list, dict, str]:
    from flexnet.studies.maps import cnmp_map

    beams_mech = load(beams_path)
    beams = cnmp_map(beams_mech, "P", "X1", grid)
    end = float(grid["Y1o"][-1])
    edges = {
        "ideal": band_edges(load(ideal_path), "P", "X1", ideal_map),
        "beams": band_edges(beams_mech, "P", "X1", beams),
    }
    labels = {"ideal": "ideal (sr4dof)", "beams": "real beams (sr4dof_beams)"}
    shifts = _edge_shifts(edges["ideal"], edges["beams"], end)
    survives, stats = _region_text(ideal_map, beams, "the SR4DOF of real beams")
    text = f"{survives}; real beams move {_shift_text(shifts)}."
    fig = Figure(
        "cnmp_comparison",
        (beams.axes, [("SR4DOF P → X1", "ideal", ideal_map.region, "real beams", beams.region)]),
        alt="CNMP map of the SR4DOF of real beams",
        name="beams-map",
    )
    body = [
        fig,
        _edges_table(edges, labels, end),
        f"<p>{text}</p>",
    ]
    data = {"axes": beams.axes, "cnmp": beams.cnmp, "band_edges": edges, "edge_shifts": shifts, **stats}
    return body, data, text


def _xy_beams(ideal_path: Path, beams_path: Path) -> tuple[list[str], list[dict]]:
    """Yaw of the motion stage and the Fx → Xms CNMP zeros of the XY stage of real beams."""
    rows, data = [], []
    for y in XY_OPERATING_POINTS:
        mech = load(beams_path, Ymso=y)
        yaw = mech.operating_point().displacements["ms.theta"]
        z = analysis.zeros(mech.linearize(), "Fx", "Xms")
        ideal = analysis.zeros(load(ideal_path, Ymso=y).linearize(), "Fx", "Xms")
        pair = _cnmp_upper(z.zeros_hz)
        rows.append(
            [
                f"{100 * y:g} %",
                f"{1e6 * yaw:.1f}",
                z.classes["CNMP"],
                ", ".join(f"{s.real:.3f} + {s.imag:.3f}j" for s in pair) or "–",
                ideal.classes["CNMP"],
            ]
        )
        data.append(
            {
                "Ymso": y,
                "yaw_rad": yaw,
                "cnmp": z.classes["CNMP"],
                "cnmp_zeros_hz": pair,
                "classes": z.classes,
                "ideal_cnmp": ideal.classes["CNMP"],
            }
        )
    header = [
        "Ymso",
        "ms yaw [µrad]",
        "Fx → Xms CNMP zeros",
        "CNMP zeros s/2π [Hz]",
        "ideal XY stage: CNMP zeros",
    ]
    text = "; ".join(
        f"at Ymso = {100 * d['Ymso']:g} % the motion stage turns by {1e6 * d['yaw_rad']:.0f} µrad and Fx → Xms "
        f"has {d['cnmp']} CNMP zeros (ideal XY stage: {d['ideal_cnmp']})"
        for d in data
    )
    return [Table(header, rows), f"<p>{text[0].upper()}{text[1:]}.</p>"], data


def _cnmp_upper(zeros_hz: np.ndarray) -> np.ndarray:
    """CNMP zeros with Re > 0 and Im > 0, by frequency [Hz]."""
    z = np.asarray(zeros_hz)
    return np.sort_complex(z[(z.real > 0) & (z.imag > 0)])


def _lever(path: Path) -> tuple[list[str], dict]:
    """The lever amplifier's ratio out.y / in.y at a small and a large stroke."""
    mech = load(path)
    arms = mech.parameters["r_out"] / mech.parameters["r_in"]
    rows, strokes = [], []
    for push in LEVER_STROKES:
        op = load(path, push=push).operating_point()
        d = op.displacements
        ratio = d["out.y"] / d["in.y"]
        rows.append(
            [
                f"{1e3 * push:g}",
                f"{ratio:.4f}",
                f"{1e3 * d['lever.theta']:.3f}",
                "; ".join(op.warnings) or "–",
            ]
        )
        strokes.append(
            {"push_m": push, "ratio": ratio, "lever_theta_rad": d["lever.theta"], "warnings": op.warnings}
        )
    header = ["input stroke [mm]", "out.y / in.y", "lever rotation [mrad]", "warnings"]
    ratios = ", ".join(f"{s['ratio']:.3f} at {1e3 * s['push_m']:g} mm" for s in strokes)
    text = (
        f"Arms {arms:g} : 1 (r_out / r_in); out.y / in.y = {ratios} (the output moves against the input; the "
        "pivot and the links give way a little, more at a large stroke)."
    )
    return [Table(header, rows), f"<p>{text}</p>"], {"arm_ratio": arms, "strokes": strokes}


def _rotating_summary(data: dict) -> str:
    modes = data["modes"]
    new = modes["new_modes"]
    middle = modes["cases"][f"Y1o={modes['levels'][len(modes['levels']) // 2]}"]
    maps = data["cnmp_map"]
    shifts = [v for edge in maps["edge_shifts"].values() for v in edge.values() if v is not None]
    veer = data["veering"]
    xy = data["xy_stage_beams"]
    return (
        f"sr4dof_beams has {len(new)} modes the ideal model lacks, from {middle['beams_hz'][new[0] - 1]:.0f} Hz "
        f"up at Y1o = 5 % (mode {new[0]}: {modes['what_moves'][new[0] - 1]}). The CNMP region "
        f"{'survives' if maps['beams_points'] else 'vanishes'} ({maps['beams_points']} points of the Fig. 6 grid "
        f"against {maps['ideal_points']}), its edges moved by {100 * min(shifts):+.2f} to {100 * max(shifts):+.2f} % "
        f"of L, and the crossing of modes 3 and 4 moves to Y1o = {100 * veer['beams']['Y1o']:.2f} %. The XY stage "
        "of real beams yaws "
        + " and ".join(f"{1e6 * d['yaw_rad']:.0f} µrad at Ymso = {100 * d['Ymso']:g} %" for d in xy)
        + "; its Fx → Xms has "
        + (
            "CNMP zeros at both"
            if all(d["cnmp"] for d in xy)
            else " and ".join(f"{d['cnmp']} CNMP zeros at {100 * d['Ymso']:g} %" for d in xy)
        )
        + ". The lever amplifier's out.y / in.y is "
        + " and ".join(f"{s['ratio']:.3f}" for s in data["lever_amplifier"]["strokes"])
        + f" (arms {data['lever_amplifier']['arm_ratio']:g} : 1)."
    )


def rotating_beams_section(
    ideal_path: Path,
    beams_path: Path,
    xy_path: Path,
    xy_beams_path: Path,
    lever_path: Path,
    grid: dict,
    ideal_map,
    step: Step,
) -> Section:
    """Beyond the paper: the SR4DOF of real beams (rotating stages, stretching
    beams) against the ideal one, the XY stage of real beams and the lever amplifier.

    ``ideal_map`` is the CNMP map of the ideal SR4DOF on ``grid``.
    """
    step("real beams: modes")
    levels = (0.0, 0.05, 0.10)
    modes_body, modes = _mode_table(ideal_path, beams_path, levels)
    step("real beams: CNMP map")
    map_body, maps, map_text = _beams_map(ideal_path, beams_path, grid, ideal_map)
    step("real beams: veering, XY stage, lever")
    cases = _veering_cases(
        {
            "ideal": ("in the ideal SR4DOF", load(ideal_path, dm23=0.0)),
            "beams": ("with real beams", load(beams_path, dm23=0.0)),
        },
        np.linspace(0.0, 0.10, 41),
    )
    xy_body, xy = _xy_beams(xy_path, xy_beams_path)
    lever_body, lever = _lever(lever_path)
    body = [
        "<h3>Modes: which are new</h3>",
        *modes_body,
        "<h3>The CNMP map of real beams</h3>",
        *map_body,
        "<h3>The veering point</h3>",
        _veering_html(cases),
        f"<p>The veering point: {_veering_text(cases)}.</p>",
        "<h3>The XY stage of real beams (mechanisms/xy_stage_beams.yaml)</h3>",
        *xy_body,
        "<h3>The lever amplifier (mechanisms/lever_amplifier.yaml)</h3>",
        *lever_body,
    ]
    data = {
        "modes": modes,
        "cnmp_map": maps,
        "veering": cases,
        "xy_stage_beams": xy,
        "lever_amplifier": lever,
    }
    section = Section(
        "rotating_beams",
        "Beyond the paper: stages that rotate on beams that stretch",
        body,
        _rotating_summary(data),
        data,
    )
    return section


# ------------------------------------------------------------------ 3. control
def _band_limit_map(path: Path, grid: dict) -> tuple[list, dict, str]:
    from flexnet.studies.sweep import sweep

    result = sweep(load(path), "P", "X1", grid=grid, limit=(PEAK, EPSILON), progress=False)
    band = result.data["band_limit_hz"]
    limited = np.isfinite(band)
    dm23 = result.axes["dm23"]
    fig = Figure(
        "band_limit_map", (result.axes, band, PEAK, EPSILON), alt="bandwidth limit map", name="band-limit-map"
    )
    data = {
        "axes": result.axes,
        "band_limit_hz": np.round(band, 3),
        "peak": PEAK,
        "epsilon": EPSILON,
        "limited_points": int(limited.sum()),
        "limited_points_at_nonpositive_dm23": int(limited[:, dm23 <= 0].sum()),
        "lowest_band_hz": float(np.nanmin(band)) if limited.any() else None,
        "highest_band_hz": float(np.nanmax(band)) if limited.any() else None,
    }
    text = (
        f"With ‖S‖∞ ≤ {PEAK:g} and |S| ≤ {EPSILON:g} over the band, right-half-plane zeros limit the band at "
        f"{data['limited_points']} of {band.size} points of the Fig. 6 grid"
        + (
            f", {data['limited_points_at_nonpositive_dm23']} of them with dm23 ≤ 0; there the largest band is "
            f"{data['lowest_band_hz']:.1f}–{data['highest_band_hz']:.1f} Hz, a wall at the CNMP pair (for "
            f"MS = 2 and ε = 0.5 the band edge is |z|). Everywhere else no zero limits it."
            if limited.any()
            else "."
        )
    )
    body = [fig, f"<p>{text}</p>"]
    return body, data, text


def _recommended_asymmetry(path: Path):
    """flexnet.studies.design_asymmetry over dm23 ∈ [−20 %, 0] for Y1o ∈ [0, 10 %]."""
    from flexnet.studies.asymmetry import design_asymmetry
    from flexnet.studies.monte_carlo import ToleranceOptions

    options = ToleranceOptions(mass_sigma=MC_SIGMA, samples=2000, seed=MC_SEED)
    offsets = {"dm23": np.linspace(-0.2, 0.0, 21)}
    return design_asymmetry(load(path), "P", "X1", offsets, "Y1o", np.linspace(0.0, 0.10, 11), options)


def _design_row(path: Path, label: str, dm23: float) -> tuple[list, dict]:
    from flexnet.analysis.limits import channel_limits
    from flexnet.studies.monte_carlo import ToleranceOptions, tolerance

    mech = load(path, Y1o=paper.TABLE1_Y1O, dm23=dm23)
    z = analysis.zeros(mech.linearize(), "P", "X1")
    peak = channel_limits(z.zeros, z.labels, z.u, peak=PEAK, epsilon=EPSILON)
    band = channel_limits(z.zeros, z.labels, z.u, band_hz=BAND_HZ, epsilon=EPSILON)
    options = ToleranceOptions(mass_sigma=MC_SIGMA, samples=MC_SAMPLES, seed=MC_SEED)
    mc = tolerance(mech, "P", "X1", "Y1o", [paper.TABLE1_Y1O], options)
    share, low, high = float(mc.probability[0]), float(mc.lower[0]), float(mc.upper[0])
    row = [
        label,
        f"{100 * dm23:+.1f} %",
        ", ".join(f"{s.real:.3f} + {s.imag:.3f}j" for s in peak.rhp_zeros_hz) or "none",
        "not limited" if peak.max_band_hz is None else f"{peak.max_band_hz:.2f}",
        f"{band.sensitivity_peak_min:.4g}",
        f"{100 * share:.2f} [{100 * low:.2f}, {100 * high:.2f}]",
    ]
    data = {
        "label": label,
        "dm23": dm23,
        "rhp_zeros_hz": peak.rhp_zeros_hz,
        "max_band_hz": peak.max_band_hz,
        "peak_for_band": band.sensitivity_peak_min,
        "wall_probability": share,
        "wall_interval": [low, high],
        "wall_count": int(mc.counts[0]),
    }
    return row, data


def _designs(path: Path) -> tuple[list[str], dict, str]:
    design = _recommended_asymmetry(path)
    chosen = design.chosen["dm23"] if design.chosen else None
    cases = [("symmetric", 0.0), ("m2 > m3", 0.05)]
    if chosen is not None:
        cases.append(("m2 < m3, recommended", chosen))
    rows, data = [], []
    for label, dm23 in cases:
        row, entry = _design_row(path, label, dm23)
        rows.append(row)
        data.append(entry)
    header = [
        "design",
        "dm23",
        "RHP zeros s/2π [Hz]",
        f"largest band [Hz] (‖S‖∞ ≤ {PEAK:g})",
        f"‖S‖∞ ≥ for a {BAND_HZ:g} Hz band",
        f"units with a CNMP wall [%, 95 % interval] (σ = {100 * MC_SIGMA:g} %)",
    ]
    search = {
        "candidates": design.offsets["dm23"],
        "operating_values": design.operating_values,
        "target": design.target,
        "chosen": chosen,
        "boundary": None if design.boundary is None else design.boundary["dm23"],
        "margin": design.margin,
        "notes": design.notes,
    }
    text = _designs_text(data, search)
    return [Table(header, rows, left=2), f"<p>{text}</p>"], {"designs": data, "search": search}, text


def _designs_text(designs: list[dict], search: dict) -> str:
    symmetric = designs[0]
    text = (
        f"At Y1o = {100 * paper.TABLE1_Y1O:g} % the symmetric design has no right-half-plane zero, but it sits on the "
        f"CNMP boundary: with every stage mass off by σ = {100 * MC_SIGMA:g} % ({MC_SAMPLES} units, seed "
        f"{MC_SEED}) {100 * symmetric['wall_probability']:.1f} % of the units have a CNMP wall."
    )
    if search["chosen"] is None:
        return text + " flexnet.studies.design_asymmetry found no offset in [−20 %, 0] that avoids it."
    chosen = designs[-1]
    return text + (
        f" flexnet.studies.design_asymmetry recommends dm23 = {100 * search['chosen']:+.0f} % (P(CNMP) below "
        f"{100 * search['target']:g} % over Y1o = 0–10 %, boundary {100 * search['boundary']:+.2f} %): there "
        f"{100 * chosen['wall_probability']:.2f} % of the units hit the wall (95 % interval up to "
        f"{100 * chosen['wall_interval'][1]:.2f} %): the intentional asymmetry buys the band above the CNMP pair "
        f"back for {100 * (1 - chosen['wall_probability']):.2f} % of the units."
    )


def _residues(path: Path) -> tuple[list[str], dict, str]:
    """Modal residues of P → X1 at Y1o = dm23 = 5 % and the mode pair behind its quartet."""
    from flexnet.analysis.cnmp_physics import modal_residues, quartets, retained_modes, sign_rule

    model = load(path, Y1o=0.05, dm23=0.05).linearize()
    residues = modal_residues(model, "P", "X1")
    _, kept_residues, _, _ = retained_modes(model, "P", "X1")
    rule = sign_rule(kept_residues)
    found = quartets(model, analysis.zeros(model, "P", "X1"))
    rows = [
        [str(r["mode"]), r["frequency_hz"], f"{r['residue']:+.4e}", "+" if r["residue"] > 0 else "−"]
        for r in residues
    ]
    pairs = [
        {
            "modes": q.modes,
            "zero_hz": q.zero_hz,
            "approximation_hz": q.approximation_hz,
            "relative_error_u": q.relative_error,
            "relative_error_re_s": q.real_part_error,
        }
        for q in found
    ]
    signs = ", ".join("+" if v > 0 else "−" for v in rule.signs)
    text = (
        f"Residue signs ({signs}): c = {rule.changes} sign changes, δ₁ = {int(rule.low)}, δ_k = {int(rule.high)}, "
        f"so at most {rule.max_quartets} quartet."
    )
    for q in pairs:
        a, b = q["modes"]
        z, approx = q["zero_hz"], q["approximation_hz"]
        text += f" The quartet ±{z.real:.3f} ± {z.imag:.3f}j Hz comes from modes {a} and {b}"
        if approx is not None:
            text += (
                f"; the two-mode-plus-residual model puts it at ±{approx.real:.3f} ± {approx.imag:.3f}j Hz "
                f"(error {q['relative_error_u']:.1e} in u, {100 * q['relative_error_re_s']:.1f} % in Re s)"
            )
        text += "."
    header = ["mode", "f [Hz]", "residue rᵢ [m/(N s²)]", "sign"]
    data = {
        "residues": residues,
        "sign_changes": rule.changes,
        "delta_first": rule.low,
        "delta_last": rule.high,
        "max_quartets": rule.max_quartets,
        "quartets": pairs,
    }
    return [Table(header, rows), f"<p>{text}</p>"], data, text


def _rhp_beyond_band_hz(out_of_band: np.ndarray) -> np.ndarray:
    """The right-half-plane zeros [Hz] of the upper half plane among those set aside
    beyond the band (``out_of_band`` in rad/s)."""
    s_hz = np.asarray(out_of_band) / (2 * np.pi)
    return s_hz[(s_hz.real > 0) & (s_hz.imag >= 0)]


def _zeros_text(zeros_hz: np.ndarray) -> str:
    """Zeros s/2π [Hz] of the upper half plane as text; real ones marked."""
    return (
        ", ".join(
            f"{s.real:.3f} (real)" if s.imag == 0 else f"{s.real:.3f} + {s.imag:.3f}j" for s in zeros_hz
        )
        or "none"
    )


def _plant_row(model, case: dict, inputs: list[str], outputs: list[str]) -> tuple[list, dict]:
    """RHP zeros and band limit of one channel (one input and output) or a square set;
    ``case``: ``{"mechanism", "where"}`` of the operating point."""
    from flexnet.analysis.limits import channel_limits
    from flexnet.analysis.transmission import transmission_zeros

    if len(inputs) == 1:
        z = analysis.zeros(model, inputs[0], outputs[0])
    else:
        z = transmission_zeros(model, inputs, outputs)
    limit = channel_limits(z.zeros, z.labels, z.u, peak=PEAK, epsilon=EPSILON)
    top = analysis.BAND_FACTOR * float(np.max(z.frequencies_hz))
    inside, beyond = np.asarray(limit.rhp_zeros_hz), _rhp_beyond_band_hz(z.out_of_band)
    channel = f"{', '.join(inputs)} → {', '.join(outputs)}"
    row = [
        f"{case['mechanism']}, {case['where']}",
        channel,
        _zeros_text(inside),
        f"{beyond.size} (|s|/2π ≥ {np.abs(beyond).min():.3g} Hz)" if beyond.size else "–",
        "not limited" if limit.max_band_hz is None else f"{limit.max_band_hz:.2f}",
    ]
    data = {
        **case,
        "channel": channel,
        "square": len(inputs) > 1,
        "classes": z.classes,
        "rhp_zeros_hz": inside,
        "rhp_zeros_beyond_band_hz": beyond,
        "band_top_hz": top,
        "max_band_hz": limit.max_band_hz,
    }
    return row, data


def _xy_plants(xy_path: Path, xy_beams_path: Path) -> tuple[list[str], list[dict], str]:
    """Fx → Xms against the 2 × 2 Fx, Fy → Xms, Yms: the ideal XY stage at Table 2's
    360° row and the XY stage of real beams at its operating points."""
    row360 = next(r for r in paper.TABLE2 if r.phase_drop_deg == 360.0)
    where = f"Table 2's 360° row (Ymso = {100 * row360.Ymso:g} % and its mass deviations)"
    cases = [({"mechanism": "xy_stage", "where": where, "parameters": row360.parameters()}, xy_path)]
    cases += [
        (
            {"mechanism": "xy_stage_beams", "where": f"Ymso = {100 * y:g} %", "parameters": {"Ymso": y}},
            xy_beams_path,
        )
        for y in XY_OPERATING_POINTS
    ]
    rows, data = [], []
    for case, path in cases:
        model = load(path, **case["parameters"]).linearize()
        for inputs, outputs in ((["Fx"], ["Xms"]), (["Fx", "Fy"], ["Xms", "Yms"])):
            row, entry = _plant_row(model, case, inputs, outputs)
            rows.append(row)
            data.append(entry)
    header = [
        "case",
        "channel",
        "RHP zeros in the band s/2π [Hz]",
        f"RHP zeros beyond {analysis.BAND_FACTOR:g} × the highest mode",
        f"largest band [Hz] (‖S‖∞ ≤ {PEAK:g})",
    ]
    return [Table(header, rows, left=2)], data, _xy_plants_text(data)


def _xy_plants_text(data: list[dict]) -> str:
    ideal_siso, ideal_mimo = data[0], data[1]
    text = (
        f"In the ideal XY stage at {ideal_siso['where']} the single channel Fx → Xms has the CNMP pair "
        f"{_zeros_text(ideal_siso['rhp_zeros_hz'])} Hz, while the 2 × 2 plant Fx, Fy → Xms, Yms has "
        + (
            "no right-half-plane transmission zero: a loop that uses both actuators and both sensors is not "
            "limited by them."
            if not ideal_mimo["rhp_zeros_hz"].size
            else f"the right-half-plane transmission zeros {_zeros_text(ideal_mimo['rhp_zeros_hz'])} Hz."
        )
    )
    limited = [d for d in data[2:] if d["square"] and d["rhp_zeros_hz"].size]
    if limited:
        text += (
            " With rotating stages and real beams this does not hold: the 2 × 2 plant of xy_stage_beams has "
            + "; ".join(f"{_zeros_text(d['rhp_zeros_hz'])} Hz at {d['where']}" for d in limited)
            + " in the right half plane"
        )
        far = sum(d["rhp_zeros_beyond_band_hz"].size for d in limited)
        if far:
            text += (
                f"; {far} more lie beyond {analysis.BAND_FACTOR:g} times its highest natural frequency, "
                "outside the band a lumped model describes, and are set aside unclassified as for one channel"
            )
        text += "."
    return text


def _dm23(value: float) -> str:
    """A mass asymmetry in %, signed, without '+0'."""
    return "0" if value == 0 else f"{100 * value:+g} %".replace("-", "−")


def _control_summary(data: dict) -> str:
    band = data["band_limit_map"]
    designs = data["designs"]
    quartet = data["residues"]["quartets"]
    plants = data["xy_plants"]
    ideal_square = plants[1]
    beams_square = [d for d in plants[2:] if d["square"] and d["rhp_zeros_hz"].size]
    text = (
        f"RHP zeros limit the band (‖S‖∞ ≤ {PEAK:g}, |S| ≤ {EPSILON:g}) at {band['limited_points']} points of "
        f"the Fig. 6 grid, {band['limited_points_at_nonpositive_dm23']} of them with dm23 ≤ 0"
    )
    if band["limited_points"]:
        text += f", to {band['lowest_band_hz']:.1f}–{band['highest_band_hz']:.1f} Hz"
    text += (
        f". At Y1o = 5 %, with every stage mass off by σ = {100 * MC_SIGMA:g} %, a CNMP wall stops "
        + ", ".join(
            f"{100 * d['wall_probability']:.2f} % of the units at dm23 = {_dm23(d['dm23'])} ({d['label']})"
            for d in designs
        )
        + "."
    )
    if quartet:
        q = quartet[0]
        text += f" The quartet comes from modes {q['modes'][0]} and {q['modes'][1]}."
    text += (
        " The ideal XY stage's 2 × 2 plant has "
        + ("no" if not ideal_square["rhp_zeros_hz"].size else "a")
        + " right-half-plane transmission zero where Fx → Xms has a CNMP pair; "
        + (
            "the 2 × 2 plant of real beams has one."
            if beams_square
            else "so has the 2 × 2 plant of real beams."
        )
    )
    return text


def control_section(path: Path, xy_path: Path, xy_beams_path: Path, grid: dict, step: Step) -> Section:
    """What CNMP zeros cost a controller: the band-limit map of the SR4DOF, the
    symmetric and asymmetric designs under mass tolerances, the modal residues
    behind the quartet and the XY stage's single channel against its 2 × 2 plant."""
    step("control: band-limit map")
    map_body, band_map, map_text = _band_limit_map(path, grid)
    step("control: designs and tolerances")
    design_body, designs, design_text = _designs(path)
    step("control: residues, XY plants")
    residue_body, residues, residue_text = _residues(path)
    plant_body, plants, plant_text = _xy_plants(xy_path, xy_beams_path)
    link = (
        "Whether CNMP onset coincides with curve veering (it does not: the residue signs decide) is the study of "
        "<code>docs/cnmp-physics.md</code> (<code>python benchmarks/cnmp_veering_study.py</code>)."
    )
    body = [
        f"<h3>The band limit over (Y1o, dm23) (‖S‖∞ ≤ {PEAK:g}, |S| ≤ {EPSILON:g})</h3>",
        *map_body,
        f"<h3>Symmetric against asymmetric design at Y1o = {100 * paper.TABLE1_Y1O:g} %</h3>",
        *design_body,
        "<h3>Modal residues at Y1o = 5 %, dm23 = 5 %</h3>",
        *residue_body,
        "<h3>The XY stage: one channel against the 2 × 2 plant</h3>",
        *plant_body,
        f"<p>{plant_text}</p>",
        f"<p>{link}</p>",
    ]
    data = {"band_limit_map": band_map, **designs, "residues": residues, "xy_plants": plants}
    section = Section("control", "What CNMP zeros cost a controller", body, _control_summary(data), data)
    return section
