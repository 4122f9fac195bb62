"""The FE CNMP map of the SR4DOF (channel P → X1) with beam mass, beside the
lumped model's maps with and without beam mass at the same points.

Every FE point is a full beam finite-element solution (flexnet.checks.fe.maps): the
operating point by displacement control, the tangent stiffness and
consistent mass of 32 corotational elements per beam, and the channel's
zeros from the structured pencil; CNMP zeros are counted in the band the
lumped model describes (|s|/2π below twice its highest natural frequency,
and below the first FE mode it lacks).  The lumped maps come from
flexnet.studies.cnmp_map on the same file: once with the beam mass the FE
model has (the file's ``rho``), once with massless beams (``rho = 0``).  The
band edges in Y1o are then refined by bisection at a few values of dm23, for
both lumped maps, for the FE with beam mass and for the FE with massless
beams (which tells what in a disagreement is the beams' mass and what the
lumped model's kinematics).

How long it takes and how to regenerate the cache: 1.5 minutes on 2
quiet cores, 4-7 on busy ones (the FE map 0.3-1.6 s per point, then the refined edges); it
prints progress and the wall time, and records the wall time in the cache.
Run from the checkout::

    python benchmarks/fe_cnmp_map.py                   # rewrites the cache and the figure
    python benchmarks/fe_cnmp_map.py --smoke --out /tmp/map.json --plot none   # seconds

It writes flexnet/paper/cached/fe_cnmp_sr4dof.json (package data, read by
flexnet.paper.fe_cache.cached_cnmp_map: settings, every point with its FE and lumped
CNMP counts and FE band zeros, the band edges, the disagreements) and
docs/fe-cnmp-map.png, and prints the band edges and where the maps disagree.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import flexnet
from flexnet import analysis
from flexnet.checks.fe import AXIAL_STIFFNESS_RATIO, ELEMENTS_PER_BEAM, LOAD_STEPS
from flexnet.checks.fe.compare import BAND_FACTOR
from flexnet.checks.fe.maps import cache_versions, cnmp_bands, fe_cnmp_map, fe_point_zeros
from flexnet.studies import cnmp_map

ROOT = Path(__file__).resolve().parent.parent
SR4DOF = ROOT / "mechanisms" / "sr4dof.yaml"
CACHE = ROOT / "flexnet" / "paper" / "cached" / "fe_cnmp_sr4dof.json"
FIGURE = ROOT / "docs" / "fe-cnmp-map.png"
#: Aluminium beams [kg/m³]: with the file's L × H × T, 2 ρ H T L = 4.0 g per parallelogram.
DENSITY = "rho=2700"
#: The parameter that makes the beams massless.
MASSLESS = "rho=0"
REGENERATE = "python benchmarks/fe_cnmp_map.py"


def _grid(text: str) -> tuple[str, np.ndarray]:
    name, _, spec = text.partition("=")
    start, stop, count = spec.split(":")
    return name, np.linspace(float(start), float(stop), int(count))


def _options(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("file", nargs="?", default=str(SR4DOF), help="mechanism file (default: the SR4DOF)")
    p.add_argument("--input", default="P")
    p.add_argument("--output", default="X1")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help=f"parameter override (default: {DENSITY}, aluminium beams)",
    )
    p.add_argument("--massless", default=MASSLESS, metavar="NAME=VALUE", help="what makes the beams massless")
    p.add_argument("--grid", action="append", type=_grid, metavar="NAME=START:STOP:COUNT")
    p.add_argument("--edges-at", default="0.01,0.02,0.05", help="values of the second axis for band edges")
    p.add_argument("--edge-tolerance", type=float, default=1e-4, help="bracket of a refined edge")
    p.add_argument("--elements-per-beam", type=int, default=ELEMENTS_PER_BEAM)
    p.add_argument("--out", default=str(CACHE), help="JSON cache to write")
    p.add_argument("--plot", default=str(FIGURE), help="PNG figure to write ('none': no figure)")
    p.add_argument("--smoke", action="store_true", help="a 3 x 2 grid and coarse edges (seconds)")
    args = p.parse_args(argv)
    args.set = args.set if args.set is not None else [DENSITY]
    if args.smoke:
        args.grid = args.grid or [_grid("Y1o=0.04:0.06:3"), _grid("dm23=0.0:0.05:2")]
        args.edges_at, args.edge_tolerance, args.elements_per_beam = "0.05", 5e-3, 8
    args.grid = args.grid or [_grid("Y1o=0:0.1:21"), _grid("dm23=-0.05:0.05:11")]
    if len(args.grid) != 2:
        p.error("give two --grid axes: the operating point first, then the mass asymmetry")
    return args


def _parameters(items) -> dict[str, float | str]:
    out = {}
    for item in items:
        name, _, value = item.partition("=")
        try:
            out[name] = float(value)
        except ValueError:
            out[name] = value
    return out


def _progress(t0: float):
    def report(done: int, total: int) -> None:
        if done == total or done % 10 == 0:
            print(f"  FE map: {done}/{total} points, {time.perf_counter() - t0:.1f} s", flush=True)

    return report


def _models(args) -> dict[str, flexnet.Mechanism]:
    """The mechanism with beam mass (the file with --set) and with massless beams."""
    loaded = flexnet.load(args.file, **_parameters(args.set))
    return {"mass": loaded, "massless": loaded.with_parameters(**_parameters([args.massless]))}


def _lumped_maps(models, args, axes) -> dict[str, np.ndarray]:
    """CNMP counts of the lumped model with the FE's beam mass and with massless beams."""
    return {
        f"lumped_{'with_beam_mass' if kind == 'mass' else 'massless'}": cnmp_map(
            mech, args.input, args.output, dict(axes), progress=False
        ).cnmp
        for kind, mech in models.items()
    }


def _fe_count(mech, args, first, second, at):
    def count(value: float) -> int:
        point = {first: value, second: at}
        return fe_point_zeros(mech, args.input, args.output, point, args.elements_per_beam).cnmp

    return count


def _lumped_count(mech, args, first, second, at):
    def count(value: float) -> int:
        model = mech.with_parameters(**{first: value, second: at}).linearize()
        return analysis.zeros(model, args.input, args.output).classes["CNMP"]

    return count


def _edges(models, args, axes, fe_counts, lumped) -> dict[str, dict]:
    """Band edges along the first axis at each value of --edges-at: the FE
    model with beam mass and with massless beams (its column of the grid
    computed here), and the two lumped maps."""
    (first, values), (second, others) = axes.items()
    edges = {}
    for text in args.edges_at.split(","):
        at = float(text)
        column = int(np.argmin(np.abs(others - at)))
        if abs(others[column] - at) > 1e-12:
            raise SystemExit(f"--edges-at {at:g} is not on the {second} grid")
        fe_mass = _fe_count(models["mass"], args, first, second, at)
        fe_massless = _fe_count(models["massless"], args, first, second, at)
        row = {
            "fe": cnmp_bands(values, fe_counts[:, column], fe_mass, args.edge_tolerance),
            "fe_massless": cnmp_bands(
                values, [fe_massless(v) for v in values], fe_massless, args.edge_tolerance
            ),
        }
        for name, counts in lumped.items():
            mech = models["mass" if name == "lumped_with_beam_mass" else "massless"]
            count = _lumped_count(mech, args, first, second, at)
            row[name] = cnmp_bands(values, counts[:, column], count, args.edge_tolerance)
        edges[f"{at:g}"] = row
    return edges


def _disagreements(axes, fe_counts, lumped) -> dict[str, list[dict[str, float]]]:
    (first, values), (second, others) = axes.items()
    out = {}
    for name, counts in lumped.items():
        differ = np.argwhere((fe_counts > 0) != (counts > 0))
        out[name] = [
            {
                first: float(values[i]),
                second: float(others[j]),
                "fe_cnmp": int(fe_counts[i, j]),
                "lumped_cnmp": int(counts[i, j]),
            }
            for i, j in differ
        ]
    return out


def _complex(values) -> list[dict[str, float]]:
    return [{"re": float(z.real), "im": float(z.imag)} for z in values]


def _beam_mass(mech) -> float:
    """The largest beam mass of one flexure of the file [kg] (the SR4DOF's are all equal)."""
    return max((e.own_mass for e in mech.elements), default=0.0)


def _record(args, models, result, lumped, edges, disagree, elapsed) -> dict:
    (first, values), (second, others) = result.axes.items()
    points = []
    for k, (i, j) in enumerate(np.ndindex(result.cnmp.shape)):
        points.append(
            {
                first: float(values[i]),
                second: float(others[j]),
                "fe_cnmp": int(result.cnmp[i, j]),
                "lumped_cnmp": int(lumped["lumped_with_beam_mass"][i, j]),
                "lumped_massless_cnmp": int(lumped["lumped_massless"][i, j]),
                "band_edge_hz": float(result.band_edge_hz[i, j]),
                "zeros_hz": _complex(result.zeros_hz[k]),
            }
        )
    try:
        file = str(Path(args.file).resolve().relative_to(ROOT))
    except ValueError:
        file = args.file
    return {
        "description": "FE CNMP map (flexnet.checks.fe.maps) of a channel over two parameters, with the lumped maps "
        "with and without beam mass; zeros s/2pi in Hz in the band |s|/2pi < band_factor x the lumped model's "
        "highest natural frequency (and below the first FE mode it lacks)",
        "regenerate": f"{REGENERATE} (1.5-7 minutes on 2 cores; wall_time_s is this run's)",
        "computed_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "settings": {
            "mechanism": file,
            "input": args.input,
            "output": args.output,
            "parameters": _parameters(args.set),
            "massless": _parameters([args.massless]),
            "beam_mass_kg": _beam_mass(models["mass"]),
            "elements_per_beam": args.elements_per_beam,
            "axial_stiffness_ratio": AXIAL_STIFFNESS_RATIO,
            "steps": LOAD_STEPS,
            "band_factor": BAND_FACTOR,
            "edge_tolerance": args.edge_tolerance,
            "versions": cache_versions(),
        },
        "axes": {first: values.tolist(), second: others.tolist()},
        "points": points,
        "band_edges": edges,
        "disagreements": disagree,
        "fe_map_time_s": result.elapsed_s,
        "wall_time_s": elapsed,
    }


def _plot(path: str, axes, fe_counts, lumped, edges) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (first, values), (second, others) = axes.items()
    fig, ax = plt.subplots(figsize=(5.6, 3.6), dpi=100)
    step = lambda v: np.r_[v[0] - (v[1] - v[0]) / 2, (v[1:] + v[:-1]) / 2, v[-1] + (v[-1] - v[-2]) / 2]  # noqa: E731
    ax.pcolormesh(step(values) * 100, step(others) * 100, (fe_counts > 0).T, cmap="Blues", vmin=0, vmax=1.6)
    markers = {"lumped_with_beam_mass": ("o", "none", "C1"), "lumped_massless": ("x", None, "k")}
    labels = {"lumped_with_beam_mass": "lumped, beam mass", "lumped_massless": "lumped, massless beams"}
    for name, (marker, face, colour) in markers.items():
        ys, xs = np.nonzero((lumped[name] > 0).T)
        ax.scatter(
            values[xs] * 100,
            others[ys] * 100,
            s=14 if marker == "o" else 6,
            marker=marker,
            facecolors=face,
            edgecolors=colour if face else None,
            c=None if face else colour,
            linewidths=0.7,
            label=labels[name],
        )
    styles = {  # name: colour, line style, vertical offset [%], label
        "fe": ("r", "-", 0.3, "FE band, beam mass (refined)"),
        "lumped_with_beam_mass": ("C1", "-", 0.1, "lumped band, beam mass"),
        "fe_massless": ("g", ":", -0.1, "FE band, massless beams"),
        "lumped_massless": ("k", "--", -0.3, "lumped band, massless beams"),
    }
    for name, (colour, line, shift, label) in styles.items():
        for at, row in edges.items():
            for low, high in row[name]:
                y = float(at) * 100 + shift
                ax.plot([low * 100, high * 100], [y, y], color=colour, ls=line, marker="|", lw=1.1, ms=6)
        ax.plot([], [], color=colour, ls=line, marker="|", label=label)
    ax.plot([], [], "s", c=plt.get_cmap("Blues")(0.6), label="FE with beam mass: CNMP")
    ax.set_xlabel(f"{first} [% of L]")
    ax.set_ylabel(f"{second} [%]")
    ax.set_title("SR4DOF, P -> X1: CNMP zeros, beam FE vs lumped", fontsize=9)
    ax.legend(fontsize=6, loc="lower right", framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _print_edges(edges) -> None:
    print("\nCNMP band edges along the operating point (fractions of L):")
    for at, row in edges.items():
        cells = []
        for name, bands in row.items():
            text = ", ".join(f"{lo:.4f}-{hi:.4f}" for lo, hi in bands) or "none"
            cells.append(f"{name}: {text}")
        print(f"  at {at}: " + "; ".join(cells))


def main(argv=None) -> int:
    args = _options(argv)
    t0 = time.perf_counter()
    models = _models(args)
    axes = dict(args.grid)
    total = int(np.prod([v.size for v in axes.values()]))
    print(
        f"{models['mass'].name}: {args.input} -> {args.output}, {', '.join(args.set)} "
        f"(beam mass {_beam_mass(models['mass']):.6g} kg per flexure), {total} points"
    )
    result = fe_cnmp_map(
        models["mass"],
        args.input,
        args.output,
        axes,
        elements_per_beam=args.elements_per_beam,
        progress=_progress(t0),
    )
    print(f"FE map: {result.elapsed_s:.1f} s ({result.elapsed_s / total:.2f} s per point)")
    lumped = _lumped_maps(models, args, axes)
    t_edges = time.perf_counter()
    edges = _edges(models, args, axes, result.cnmp, lumped)
    print(f"band edges: {time.perf_counter() - t_edges:.1f} s")
    disagree = _disagreements(axes, result.cnmp, lumped)
    elapsed = time.perf_counter() - t0
    record = _record(args, models, result, lumped, edges, disagree, elapsed)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n")
    if args.plot != "none":
        _plot(args.plot, axes, result.cnmp, lumped, edges)
    _print_edges(edges)
    for name, points in disagree.items():
        print(f"FE with beam mass (CNMP > 0) differs from {name} at {len(points)} of {total} points")
        for p in points:
            print("   ", ", ".join(f"{k}={v:g}" for k, v in p.items()))
    print(f"wrote {args.out}" + ("" if args.plot == "none" else f" and {args.plot}"))
    print(f"wall time: {elapsed:.1f} s (regenerate with: {REGENERATE})", flush=True)
    os.dup2(os.open(os.devnull, os.O_WRONLY), 2)  # OpenSees says "Process 0 Terminating" at exit
    return 0


if __name__ == "__main__":
    sys.exit(main())
