"""The FE CNMP map of the SR4DOF (channel P → X1) with beam mass, against the
lumped model's maps at the same points.

Every point is a full beam finite-element solution (flexnet.fe): the
operating point by displacement control, the tangent stiffness and consistent
mass of 32 corotational elements per beam, and the channel's zeros from the
structured pencil; CNMP zeros are counted in the band the lumped model
describes (|s|/2π below twice its highest natural frequency).  The band edges
in Y1o are then refined by bisection at a few values of dm23.  The lumped maps
come from flexnet.studies.cnmp_map on the same mechanism: once without beam
mass, and once with the beam mass the FE model uses (today the lumped model
ignores ``beam_mass``; when it stops doing so this script compares with it
unchanged).  The band edges are also found for the FE model with massless
beams, which tells the beam mass's share of the difference.

Run by hand (about 5 minutes on 2 cores; prints progress and wall time)::

    python benchmarks/fe_cnmp_map.py                   # writes the cache and the figure
    python benchmarks/fe_cnmp_map.py --smoke --out /tmp/map.json --plot none   # seconds

It writes flexnet/data/fe_cnmp_sr4dof.json (settings, every point with its FE
CNMP count and band zeros, the band edges) and docs/fe-cnmp-map.png, and
prints the band edges and where the FE and lumped maps disagree.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import flexnet
from flexnet import analysis
from flexnet.fe import (
    AXIAL_STIFFNESS_RATIO,
    BAND_FACTOR,
    ELEMENTS_PER_BEAM,
    LOAD_STEPS,
    cnmp_bands,
    fe_cnmp_map,
    fe_point_zeros,
    with_beam_mass,
)
from flexnet.studies import cnmp_map

ROOT = Path(__file__).resolve().parent.parent
SR4DOF = ROOT / "mechanisms" / "sr4dof.yaml"
CACHE = ROOT / "flexnet" / "data" / "fe_cnmp_sr4dof.json"
FIGURE = ROOT / "docs" / "fe-cnmp-map.png"
#: Aluminium [kg/m³]: with the file's L × H × T, 2 ρ H T L = 4.0 g per parallelogram.
DENSITY = 2700.0


def _grid(text: str) -> tuple[str, np.ndarray]:
    name, _, spec = text.partition("=")
    start, stop, count = spec.split(":")
    return name, np.linspace(float(start), float(stop), int(count))


def _options(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("file", nargs="?", default=str(SR4DOF), help="mechanism file (default: the SR4DOF)")
    p.add_argument("--input", default="P")
    p.add_argument("--output", default="X1")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="parameter override")
    p.add_argument(
        "--beam-mass",
        default=None,
        help="beam mass per parallelogram [kg], or 'file' for the elements' own "
        f"(default: 2 rho H T L from the file's parameters, rho = {DENSITY:g} kg/m^3)",
    )
    p.add_argument("--grid", action="append", type=_grid, metavar="NAME=START:STOP:COUNT")
    p.add_argument("--edges-at", default="0.01,0.02,0.05", help="values of the second axis for band edges")
    p.add_argument("--edge-tolerance", type=float, default=1e-4, help="bracket of a refined edge")
    p.add_argument("--elements-per-beam", type=int, default=ELEMENTS_PER_BEAM)
    p.add_argument("--out", default=str(CACHE), help="JSON cache to write")
    p.add_argument("--plot", default=str(FIGURE), help="PNG figure to write ('none': no figure)")
    p.add_argument("--smoke", action="store_true", help="a 3 x 2 grid and coarse edges (seconds)")
    args = p.parse_args(argv)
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


def _beam_mass(args, mech) -> float | None:
    if args.beam_mass == "file":
        return None
    if args.beam_mass is not None:
        return float(args.beam_mass)
    p = mech.parameters
    return 2 * DENSITY * p["H"] * p["T"] * p["L"]


def _progress(t0: float):
    def report(done: int, total: int) -> None:
        if done == total or done % 10 == 0:
            print(f"  FE map: {done}/{total} points, {time.perf_counter() - t0:.1f} s", flush=True)

    return report


def _lumped_count(mech, beam_mass, input, output):
    def count(point: dict[str, float]) -> int:
        m = mech.with_parameters(**point)
        if beam_mass is not None:
            m = with_beam_mass(m, beam_mass)
        return analysis.zeros(m.linearize(), input, output).classes["CNMP"]

    return count


def _lumped_maps(mech, beam_mass, args, axes) -> dict[str, tuple[np.ndarray, float | None]]:
    """CNMP counts of the lumped model: without beam mass, and with the FE's."""
    grid = dict(axes)
    massless = cnmp_map(with_beam_mass(mech, 0.0), args.input, args.output, grid, progress=False)
    maps = {"lumped_massless": (massless.cnmp, 0.0)}
    loaded = mech if beam_mass is None else with_beam_mass(mech, beam_mass)
    maps["lumped_with_beam_mass"] = (
        cnmp_map(loaded, args.input, args.output, grid, progress=False).cnmp,
        beam_mass,
    )
    return maps


def _edges(mech, beam_mass, args, axes, fe_counts, lumped) -> dict[str, dict]:
    """Band edges along the first axis at each value of --edges-at: the FE
    model with beam mass, the FE model with massless beams (its column of
    the grid computed here), and the lumped maps."""
    (first, values), (second, others) = axes.items()
    edges = {}
    for text in args.edges_at.split(","):
        at = float(text)
        column = int(np.argmin(np.abs(others - at)))
        if abs(others[column] - at) > 1e-12:
            raise SystemExit(f"--edges-at {at:g} is not on the {second} grid")
        row = {}
        for name, mass in (("fe", beam_mass), ("fe_massless", 0.0)):

            def count(value, at=at, mass=mass):
                point = {first: value, second: at}
                return fe_point_zeros(mech, args.input, args.output, point, mass, args.elements_per_beam).cnmp

            counts = fe_counts[:, column] if name == "fe" else [count(v) for v in values]
            row[name] = cnmp_bands(values, counts, count, args.edge_tolerance)
        for name, (counts, mass) in lumped.items():
            lumped_count = _lumped_count(mech, mass, args.input, args.output)
            row[name] = cnmp_bands(
                values,
                counts[:, column],
                lambda v, at=at, c=lumped_count: c({first: v, second: at}),
                args.edge_tolerance,
            )
        edges[f"{at:g}"] = row
    return edges


def _disagreements(axes, fe_counts, lumped) -> dict[str, list[dict[str, float]]]:
    (first, values), (second, others) = axes.items()
    out = {}
    for name, (counts, _) in lumped.items():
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


def _versions() -> dict[str, str]:
    out = {"flexnet": flexnet.__version__, "numpy": np.__version__}
    for package in ("openseespy", "scipy"):
        try:
            out[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            out[package] = "unknown"
    return out


def _record(args, mech, beam_mass, result, lumped, edges, disagree, elapsed) -> dict:
    (first, values), (second, others) = result.axes.items()
    points = []
    for k, (i, j) in enumerate(np.ndindex(result.cnmp.shape)):
        points.append(
            {
                first: float(values[i]),
                second: float(others[j]),
                "fe_cnmp": int(result.cnmp[i, j]),
                "lumped_massless_cnmp": int(lumped["lumped_massless"][0][i, j]),
                "band_edge_hz": float(result.band_edge_hz[i, j]),
                "zeros_hz": _complex(result.zeros_hz[k]),
            }
        )
    try:
        file = str(Path(args.file).resolve().relative_to(ROOT))
    except ValueError:
        file = args.file
    return {
        "description": "FE CNMP map (flexnet.fe) of a channel over two parameters, with the lumped maps; "
        "zeros s/2pi in Hz in the band |s|/2pi < band_factor x the lumped model's highest natural frequency",
        "settings": {
            "mechanism": file,
            "input": args.input,
            "output": args.output,
            "parameters": _parameters(args.set),
            "beam_mass_kg": beam_mass,
            "elements_per_beam": args.elements_per_beam,
            "axial_stiffness_ratio": AXIAL_STIFFNESS_RATIO,
            "steps": LOAD_STEPS,
            "band_factor": BAND_FACTOR,
            "edge_tolerance": args.edge_tolerance,
            "versions": _versions(),
        },
        "axes": {first: values.tolist(), second: others.tolist()},
        "points": points,
        "band_edges": edges,
        "disagreements": disagree,
        "wall_time_s": elapsed,
    }


def _plot(path: str, axes, fe_counts, lumped, edges) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (first, values), (second, others) = axes.items()
    fig, ax = plt.subplots(figsize=(5.2, 3.3), dpi=100)
    step = lambda v: np.r_[v[0] - (v[1] - v[0]) / 2, (v[1:] + v[:-1]) / 2, v[-1] + (v[-1] - v[-2]) / 2]  # noqa: E731
    ax.pcolormesh(step(values) * 100, step(others) * 100, (fe_counts > 0).T, cmap="Blues", vmin=0, vmax=1.6)
    massless = lumped["lumped_massless"][0] > 0
    ys, xs = np.nonzero(massless.T)
    ax.scatter(
        values[xs] * 100,
        others[ys] * 100,
        s=6,
        c="k",
        marker="x",
        linewidths=0.6,
        label="lumped, massless beams",
    )
    for at, row in edges.items():
        for low, high in row["fe"]:
            ax.plot([low * 100, high * 100], [float(at) * 100 + 0.15] * 2, "r|-", lw=1.2, ms=7)
        for low, high in row["lumped_massless"]:
            ax.plot([low * 100, high * 100], [float(at) * 100 - 0.15] * 2, "k|--", lw=0.9, ms=7)
    ax.plot([], [], "s", c=plt.get_cmap("Blues")(0.6), label="FE with beam mass: CNMP")
    ax.plot([], [], "r|-", label="FE band, edges refined")
    ax.plot([], [], "k|--", label="lumped massless band, refined")
    ax.set_xlabel(f"{first} [% of L]")
    ax.set_ylabel(f"{second} [%]")
    ax.set_title("SR4DOF, P -> X1: CNMP zeros, beam FE vs lumped", fontsize=9)
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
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
    mech = flexnet.load(args.file, **_parameters(args.set))
    beam_mass = _beam_mass(args, mech)
    axes = dict(args.grid)
    total = int(np.prod([v.size for v in axes.values()]))
    print(
        f"{mech.name}: {args.input} -> {args.output}, beam mass {beam_mass} kg per parallelogram, {total} points"
    )
    result = fe_cnmp_map(
        mech,
        args.input,
        args.output,
        axes,
        beam_mass=beam_mass,
        elements_per_beam=args.elements_per_beam,
        progress=_progress(t0),
    )
    print(f"FE map: {result.elapsed_s:.1f} s ({result.elapsed_s / total:.2f} s per point)")
    lumped = _lumped_maps(mech, beam_mass, args, axes)
    t_edges = time.perf_counter()
    edges = _edges(mech, beam_mass, args, axes, result.cnmp, lumped)
    print(f"band edges: {time.perf_counter() - t_edges:.1f} s")
    disagree = _disagreements(axes, result.cnmp, lumped)
    elapsed = time.perf_counter() - t0
    record = _record(args, mech, beam_mass, result, lumped, edges, disagree, elapsed)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n")
    if args.plot != "none":
        _plot(args.plot, axes, result.cnmp, lumped, edges)
    _print_edges(edges)
    same = np.array_equal(lumped["lumped_massless"][0], lumped["lumped_with_beam_mass"][0])
    if same:
        print(
            "the lumped map with beam mass equals the massless one: the lumped model does not use beam_mass"
        )
    for name, points in disagree.items():
        print(f"FE (CNMP > 0) differs from {name} at {len(points)} of {total} points")
        for p in points:
            print("   ", ", ".join(f"{k}={v:g}" for k, v in p.items()))
    print(f"wrote {args.out}" + ("" if args.plot == "none" else f" and {args.plot}"))
    print(f"wall time: {elapsed:.1f} s", flush=True)
    os.dup2(os.open(os.devnull, os.O_WRONLY), 2)  # OpenSees says "Process 0 Terminating" at exit
    return 0


if __name__ == "__main__":
    sys.exit(main())
