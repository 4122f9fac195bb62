"""The section of ``flexnet reproduce`` on out-of-plane motion, from the cached study.

The study (:mod:`flexnet.studies.out_of_plane` on ``mechanisms/xy_stage_3d.yaml``)
takes minutes, so ``reproduce`` reads its result from the package data
(``flexnet/paper/cached/out_of_plane.json``, written by
``python benchmarks/out_of_plane_study.py``) and never recomputes it.  Units:
frequencies in Hz, strokes as fractions of L (shown in %).
"""

from __future__ import annotations

from flexnet.paper.fe_cache import cached_data, provenance
from flexnet.studies.findings import Section, Table

__all__ = ["OUT_OF_PLANE", "REGENERATE", "out_of_plane_note", "out_of_plane_section"]

#: The cached study (package data in ``flexnet/paper/cached``).
OUT_OF_PLANE = "out_of_plane.json"
#: The command that regenerates it.
REGENERATE = "python benchmarks/out_of_plane_study.py"
#: The strokes shown in the section's table [fraction of L].
ROWS_AT = (0.0, 0.025, 0.0488, 0.05)


def _hz(values) -> str:
    """Frequencies [Hz] to 0.1 Hz, comma-separated."""
    return ", ".join(f"{v:.1f}" for v in values)


def _cnmp(channel: dict, key: str) -> str:
    """The CNMP count of one model's classes in a cached channel ('–' if not computed)."""
    classes = channel.get(key)
    return "–" if classes is None else str(classes["CNMP"])


def _points_table(cache: dict) -> Table:
    """First out-of-plane modes and CNMP counts (spatial / planar twin / ideal) at a few strokes."""
    rows = []
    for p in cache["points"]:
        if not any(abs(p["stroke"] - s) < 1e-9 for s in ROWS_AT):
            continue
        counts = [
            " / ".join(_cnmp(c, k) for k in ("classes", "planar_classes", "ideal_classes"))
            for c in p["channels"]
        ]
        rows.append(
            [
                p["case"],
                f"{100 * p['stroke']:.2f}",
                _hz(p["first_out_of_plane_hz"]),
                p["first_out_of_plane_what"][0],
            ]
            + counts
        )
    header = ["case", "Ymso [% of L]", "first out-of-plane modes [Hz]", "what moves in the first"]
    header += [
        f"{c['input']} → {c['output']} CNMP: 3-D / planar / ideal" for c in cache["points"][0]["channels"]
    ]
    return Table(header, rows, left=2)


def _perturbation_table(cache: dict) -> Table:
    """What the tilted actuator, the offset sensor and both do, per case."""
    rows = []
    for case, f in cache["findings"].items():
        for z in f["perturbations"].values():
            shift = "–" if z["cnmp_shift_hz"] is None else f"{z['cnmp_shift_hz']:.1e}"
            rows.append(
                [
                    case,
                    z["perturbation"],
                    shift,
                    f"{z['near_shift_hz']:.1e}",
                    z["new_zeros_near"],
                    len(z["new_cnmp"]),
                ]
            )
    header = [
        "case",
        "change",
        "CNMP zeros move [Hz]",
        "zeros < 500 Hz move [Hz]",
        "new zeros < 500 Hz",
        "new CNMP quartets",
    ]
    return Table(header, rows, left=2)


def _agree_text(findings: dict) -> str:
    """Whether the spatial CNMP counts equal the planar twin's everywhere."""
    same = all(a == b for f in findings.values() for a, b in f["cnmp_agree"].values())
    points = sum(b for f in findings.values() for _, b in f["cnmp_agree"].values())
    return f"{'equal' if same else 'differ from'} xy_stage_beams' at all {points} point-channels"


def _new_cnmp_text(findings: dict) -> str:
    """Where the lowest new CNMP zero of the actuator and sensor changed together is [Hz]."""
    both = [z for f in findings.values() for z in f["perturbations"].values() if z["perturbation"] == "both"]
    new = [q for z in both for q in z["new_cnmp"]]
    if not new:
        return "no new CNMP zero anywhere"
    lowest = min(q[3][1] for q in new)
    return f"no new CNMP zero below {lowest:.0f} Hz (the lowest new quartet, far above the band)"


def out_of_plane_note(cache: dict) -> str:
    """The section's findings in a few sentences, from the cached study."""
    f = cache["findings"]
    nominal = f["nominal"]
    low, high = cache["band_hz"]
    both = [z for c in f.values() for z in c["perturbations"].values() if z["perturbation"] == "both"]
    alone = [z for c in f.values() for z in c["perturbations"].values() if z["perturbation"] != "both"]
    plain = cache["plain_E"]["findings"]
    return (
        f"Cached: {cache['regenerate']}, computed {cache['computed_utc']} in {cache['wall_time_s']:.0f} s. "
        f"In xy_stage_3d the first out-of-plane mode ({nominal['what_moves']}) falls from "
        f"{nominal['first_out_of_plane_hz'][0]:.1f} Hz at rest to {nominal['first_out_of_plane_hz'][1]:.1f} Hz at "
        f"Ymso = 5 %, {min(c['band_margin_hz'] for c in f.values()):.0f} Hz above the CNMP band "
        f"{low:.1f}–{high:.1f} Hz of the planar files ({plain['band_margin_hz']:.0f} Hz with plain E). "
        f"The CNMP counts of the in-plane channels {_agree_text(f)}: the stage is symmetric about its mid-plane, "
        "so no out-of-plane mode enters them (relative residues "
        f"≤ {max(c['largest_out_of_plane_residue'] for c in f.values()):.0e}). A 1° tilted actuator or a 1 mm "
        f"sensor offset alone moves no zero (≤ {max(z['near_shift_hz'] for z in alone):.0e} Hz); both together add "
        f"a pole-zero pair at each out-of-plane mode (within {max(z['new_zero_pole_near_hz'] for z in both):.2f} Hz "
        f"of its pole below 500 Hz), move the CNMP zeros by ≤ "
        f"{max(z['cnmp_shift_hz'] or 0.0 for z in both):.0e} Hz and give {_new_cnmp_text(f)}."
    )


def out_of_plane_section(cache: dict | None = None) -> Section:
    """Beyond the paper: is out-of-plane motion negligible?  From the cached study
    (``cache``: its JSON, read from the package data when None)."""
    cache = cache or cached_data(OUT_OF_PLANE)
    s = cache["sr4dof_3d"]
    note = out_of_plane_note(cache)
    body = [
        "<p>The XY stage in space (<code>mechanisms/xy_stage_3d.yaml</code>: 32 spatial leaves, "
        f"{cache['settings']['segments']} sub-elements each, 78 DOF) beside its planar twin "
        "<code>xy_stage_beams</code> and the ideal <code>xy_stage</code>, for the nominal masses and the "
        "deviations of the paper's Table 2 row of 360°. Not recomputed here: "
        f"<code>{REGENERATE}</code> regenerates it.</p>",
        _points_table(cache),
        _perturbation_table(cache),
        f"<p>sr4dof_3d at Y1o = 5 %: in-plane modes within {s['largest_relative_difference']:.0e} of "
        f"sr4dof_beams; first out-of-plane modes {_hz(s['first_out_of_plane_hz'])} Hz.</p>",
        f"<p>{note}</p>",
    ]
    data = {
        **provenance(cache),
        "band_hz": cache["band_hz"],
        "findings": cache["findings"],
        "plain_E": cache["plain_E"]["findings"],
        "sr4dof_3d": s,
    }
    return Section("out_of_plane", "Beyond the paper: is out-of-plane motion negligible?", body, note, data)
