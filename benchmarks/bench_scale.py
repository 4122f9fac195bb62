"""Scale benchmark (issue 7): time versus size for generated chains of DPFMs.

A chain of N DPFMs (:func:`flexnet.checks.random_mechanisms.dpfm_chain`: random directions
along ±x/±y, masses and stiffnesses, the last free coordinate prescribed) has
4N coordinates, 2N constraints and 2N DOF.  Each size is timed end to end —
YAML text → :func:`flexnet.loads` (parse, validate, build, assemble,
eliminate) → operating point → :meth:`~flexnet.Mechanism.linearize` — and by
stage, best of ``--repeat`` runs after a warm-up (the unit registry and
imports are loaded once per process and not counted).  The growth exponent is
the slope of log(time) against log(N) between successive sizes and over the
whole range.

Run by hand on the machine being reported::

    python benchmarks/bench_scale.py            # N = 25 … 400 (seconds)
    python benchmarks/bench_scale.py --smoke    # tiny sizes (CI)
    python benchmarks/bench_scale.py --sizes 100 200 800
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np
import scipy

import flexnet
import flexnet.format.expressions
from flexnet.checks.random_mechanisms import dpfm_chain

FULL = (25, 50, 100, 200, 400)
SMOKE = (5, 10, 20)
#: The issue's target: a 200-DPFM chain loads, eliminates and linearizes in under 2 s.
TARGET_SIZE, TARGET_S = 200, 2.0
STAGES = ("load", "operating point", "linearize")


def machine() -> str:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return (
        f"nproc {cores}, {platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}"
    )


def time_one(text: str) -> tuple[dict[str, float], flexnet.Mechanism]:
    """Wall time [s] of each stage for one fresh load of ``text``."""
    t0 = time.perf_counter()
    mech = flexnet.loads(text)
    t1 = time.perf_counter()
    mech.operating_point()
    t2 = time.perf_counter()
    mech.linearize()
    t3 = time.perf_counter()
    return dict(zip(STAGES, (t1 - t0, t2 - t1, t3 - t2))), mech


def measure(size: int, repeat: int) -> tuple[dict[str, float], flexnet.Mechanism]:
    """Best time per stage and in total over ``repeat`` runs."""
    text = dpfm_chain(size)
    best: dict[str, float] = {}
    for _ in range(repeat):
        times, mech = time_one(text)
        times["total"] = sum(times.values())
        best = {k: min(v, best.get(k, np.inf)) for k, v in times.items()}
    return best, mech


def exponent(sizes, times) -> float:
    """Least-squares slope of log(time) on log(size)."""
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


def run(sizes, repeat: int) -> int:
    print(f"Scale benchmark: chains of DPFMs ({machine()})")
    flexnet.loads(dpfm_chain(2)).linearize()  # warm-up: imports, caches
    flexnet.format.expressions.evaluate("47.5 mm", unit="m")  # and the unit registry
    rows = []
    header = f"{'DPFMs':>6} {'coords':>7} {'constr':>7} {'DOF':>5} " + " ".join(
        f"{name + ' [s]':>19}" for name in (*STAGES, "total")
    )
    print(header)
    for size in sizes:
        best, mech = measure(size, repeat)
        rows.append((size, best))
        print(
            f"{size:>6} {len(mech.coordinates):>7} {mech.n_constraints:>7} {mech.dof:>5} "
            + " ".join(f"{best[name]:>19.4f}" for name in (*STAGES, "total"))
        )
    if len(rows) >= 2:
        print("growth exponent d log(time) / d log(N):")
        for name in (*STAGES, "total"):
            steps = ", ".join(
                f"{exponent([a[0], b[0]], [a[1][name], b[1][name]]):.2f}" for a, b in zip(rows, rows[1:])
            )
            whole = exponent([r[0] for r in rows], [r[1][name] for r in rows])
            print(f"  {name:<16} {whole:5.2f} over {rows[0][0]}–{rows[-1][0]} (successive sizes: {steps})")
    target = dict(rows).get(TARGET_SIZE)
    if target is not None:
        verdict = "met" if target["total"] < TARGET_S else "MISSED"
        print(f"target: {TARGET_SIZE} DPFMs in < {TARGET_S:g} s: {target['total']:.3f} s, {verdict}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, a second or two (CI smoke run)")
    parser.add_argument("--sizes", type=int, nargs="+", metavar="N", help="chain lengths in DPFMs")
    parser.add_argument(
        "--repeat", type=int, default=3, help="runs per size; the best is reported (default 3)"
    )
    args = parser.parse_args(argv)
    sizes = args.sizes or (SMOKE if args.smoke else FULL)
    return run(sorted(sizes), 1 if args.smoke else max(args.repeat, 1))


if __name__ == "__main__":
    sys.exit(main())
