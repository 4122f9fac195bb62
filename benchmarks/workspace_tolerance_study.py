"""P(CNMP) over the XY stage's workspace: a 41 × 41 map of Xmso, Ymso, both channels.

Runs :func:`flexnet.studies.tolerance_grid` on ``mechanisms/xy_stage.yaml``
over |Xmso|, |Ymso| ≤ 5 % of L (41 × 41 operating points, steps of 0.25 % of
L), 1000 samples per point, for Fx → Xms and Fy → Yms, with every stage mass
off by σ = 2 % (normal, seed 2017: the tolerance of the report's other Monte
Carlo studies, ``flexnet.paper.beyond``).  The equilibria of the grid are
solved once per channel (stacked blocks along the grid), and the 1.68 million
sampled models per channel are analysed in batched chunks, in-process or on
Dask (``--backend dask``).

It writes ``flexnet/paper/cached/workspace_tolerance.json`` (read by ``flexnet
reproduce``, :mod:`flexnet.paper.workspace_tolerance`) and the figure
``docs/workspace-tolerance.png``, and prints the findings and its wall time.
Run from the checkout::

    python benchmarks/workspace_tolerance_study.py                # writes the cache and the figure
    python benchmarks/workspace_tolerance_study.py --smoke        # 5 x 5 points, 50 samples, writes nothing
    python benchmarks/workspace_tolerance_study.py --figure-only  # redraws the figure from the cache
    python benchmarks/workspace_tolerance_study.py --backend dask # the same map on a local Dask cluster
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

from flexnet.checks.fe.maps import cache_versions
from flexnet.paper.workspace_tolerance import (
    CHANNELS,
    GRID,
    REGENERATE,
    SAMPLES,
    map_findings,
    maps_from_cache,
    workspace_maps,
    workspace_tolerance_note,
)
from flexnet.viz.figures import save, tolerance_map_figure

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / "flexnet" / "paper" / "cached" / "workspace_tolerance.json"
FIGURE = ROOT / "docs" / "workspace-tolerance.png"
XY_STAGE = ROOT / "mechanisms" / "xy_stage.yaml"
#: The smoke run: a 5 x 5 grid and 50 samples.
SMOKE_GRID = {name: np.linspace(-0.05, 0.05, 5) for name in GRID}
SMOKE_SAMPLES = 50


def _record(maps, wall: float, backend: str) -> dict:
    """The cache: settings, every channel's counts, how long it took, how to regenerate it."""
    first = maps[0][1]
    o = first.options
    return {
        "description": (
            "P(CNMP) of mechanisms/xy_stage.yaml over |Xmso|, |Ymso| <= 5 % of L, Fx -> Xms and Fy -> Yms, "
            "under random stage-mass deviations; docs/beyond-the-paper.md, 'P(CNMP) over the workspace'."
        ),
        "regenerate": REGENERATE,
        "computed_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "versions": cache_versions(),
        "wall_time_s": wall,
        "cores": len(os.sched_getaffinity(0)),
        "backend": backend,
        "settings": {
            "mechanism": "mechanisms/xy_stage.yaml",
            "operating_params": first.operating_params,
            "operating_values": [v.tolist() for v in first.operating_values],
            "samples": o.samples,
            "mass_sigma": o.mass_sigma,
            "stiffness_sigma": o.stiffness_sigma,
            "distribution": o.distribution,
            "seed": o.seed,
            "confidence": o.confidence,
        },
        "channels": [
            {
                "input": i,
                "output": out,
                "counts": t.counts.tolist(),
                "elapsed_s": t.elapsed_s,
                "notes": t.notes,
            }
            for (i, out), t in maps
        ],
    }


def _figure(maps, path: Path) -> None:
    """Both channels' maps side by side on one colour scale."""
    panels = [(f"{i} → {o}", t) for (i, o), t in maps]
    o = maps[0][1].options
    title = f"xy_stage: P(CNMP), every stage mass off by σ = {100 * o.mass_sigma:g} % ({o.samples} samples per point)"
    save(tolerance_map_figure(panels, title=title, units={"Xmso": "", "Ymso": ""}), path)


def main(argv: list[str] | None = None) -> int:
    """Compute the map, print it, write the cache and the figure (not with --smoke)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--smoke", action="store_true", help="5 x 5 points, 50 samples; writes nothing")
    p.add_argument("--out", default=str(CACHE), help="JSON cache to write (not with --smoke)")
    p.add_argument("--figure", default=str(FIGURE), help="PNG figure to write (not with --smoke)")
    p.add_argument("--figure-only", action="store_true", help="redraw the figure from the cache (seconds)")
    p.add_argument("--backend", choices=["local", "dask"], default="local", help="where chunks run")
    p.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address (with --backend dask)")
    args = p.parse_args(argv)
    if args.figure_only:
        cache = json.loads(Path(args.out).read_text(encoding="utf-8"))
        _figure(maps_from_cache(cache), Path(args.figure))
        print(f"wrote {args.figure} from {args.out}")
        return 0
    grid, samples = (SMOKE_GRID, SMOKE_SAMPLES) if args.smoke else (GRID, SAMPLES)
    t0 = time.perf_counter()
    maps = workspace_maps(XY_STAGE, grid, samples, args.backend, args.scheduler, progress=print)
    wall = time.perf_counter() - t0
    record = _record(maps, wall, args.backend)
    print(workspace_tolerance_note(record, map_findings(maps)))
    points = maps[0][1].counts.size
    print(
        f"wall time {wall:.1f} s ({points} operating points x {samples} samples x {len(CHANNELS)} channels, "
        f"{record['cores']} cores, {args.backend} backend)"
    )
    if args.smoke:
        return 0
    Path(args.out).write_text(json.dumps(record, separators=(",", ":")) + "\n", encoding="utf-8")
    _figure(maps, Path(args.figure))
    print(f"wrote {args.out} and {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
