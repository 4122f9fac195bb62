"""The static solver: residual evaluations and wall time, the solver of earlier
versions (MINPACK's hybrid method on load steps, ``method="minpack"``) beside
today's (Newton with an affine-invariant damping, continuation, MINPACK last),
measured in one run on the same machine.

Case: a steel parallelogram of two real beams (``model: beams``): L = 250 mm,
T = 5 mm, H = 50 mm, beams 150 mm apart, E = 210 GPa, a stage that rotates;
20 load cases on the stage, Fy = 1…6 EI/L² by Fx = −5…5 EI/L² (EI of one beam),
three unknowns (the stage's x, y, θ).  Then a 60-point static sweep over Fy
from 0.1 to 6 EI/L² at Fx = 0: from rest at every point (the old way) against
Newton started from the previous equilibrium (continuation along the sweep).

Targets (docs/performance.md): at most 15 residual evaluations for every load
case, and the 60-point sweep in a tenth of the old time.

Usage::

    python benchmarks/bench_statics.py            # full run, a few seconds
    python benchmarks/bench_statics.py --smoke    # fewer repeats (tests)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import flexnet  # noqa: E402
from flexnet.model.statics import solve_operating_point  # noqa: E402

GUIDE = """\
name: steel_guide
parameters:
  L: 250 mm
  T: 5 mm
  H: 50 mm
  E: 210 GPa
  EIL2: "E*H*T**3/12/L**2"   # EI/L^2 of one beam [N]
  ay: 1.0                    # Fy / (EI/L^2)
  ax: 0.0                    # Fx / (EI/L^2)
stages:
  s: {mass: 1.0, inertia: 0.01, position: [0.25, 0]}
elements:
  - {type: parallelogram, model: beams, from: ground, to: s, direction: +x, length: L,
     separation: 150 mm, thickness: T, height: H, modulus: E}
operating_point:
  loads:
    - {stage: s, direction: +y, force: "ay*EIL2"}
    - {stage: s, direction: +x, force: "ax*EIL2"}
"""


def load_cases(method: str, repeats: int) -> tuple[list[int], list[float], float]:
    """(evaluations, best wall time [s], largest deflection |y|/L) of each of the 20 cases."""
    evaluations, seconds, deflection = [], [], 0.0
    for ay in np.linspace(1.0, 6.0, 4):
        for ax in np.linspace(-5.0, 5.0, 5):
            mech = flexnet.loads(GUIDE, ay=float(ay), ax=float(ax))
            best = np.inf
            for _ in range(repeats):
                t0 = time.perf_counter()
                op = solve_operating_point(mech.assembly, method=method)
                best = min(best, time.perf_counter() - t0)
            # MINPACK counts its residual evaluations itself (nfev, the figure of earlier
            # versions); Newton's count is of residual-and-Jacobian evaluations
            evaluations.append(op.iterations if method == "minpack" else op.evaluations)
            seconds.append(best)
            deflection = max(deflection, abs(op.q[1]) / 0.25)
    return evaluations, seconds, deflection


def sweep(method: str) -> tuple[float, int]:
    """Wall time [s] and evaluations of 60 static states over Fy."""
    mech = flexnet.loads(GUIDE, ay=0.1, ax=0.0)
    t0 = time.perf_counter()
    previous, total = None, 0
    for ay in np.linspace(0.1, 6.0, 60):
        if method == "minpack":
            op = solve_operating_point(mech.with_parameters(ay=float(ay)).assembly, method="minpack")
        else:
            op = mech.operating_point_at(previous, ay=float(ay))
            previous = op
        total += op.iterations if method == "minpack" else op.evaluations
    return time.perf_counter() - t0, total


def _summary(values) -> str:
    v = np.asarray(values, float)
    return f"{v.min():.4g} / {np.median(v):.4g} / {v.max():.4g}"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--smoke", action="store_true", help="one repeat per case")
    args = p.parse_args(argv)
    repeats = 1 if args.smoke else 5
    print(f"static solver, {len(np.linspace(1, 6, 4)) * 5} load cases (min / median / max)")
    rows = {}
    for method in ("minpack", "newton"):
        evaluations, seconds, deflection = load_cases(method, repeats)
        rows[method] = (evaluations, seconds)
        print(
            f"  {method:8s} evaluations {_summary(evaluations):>18s}   time [ms] "
            f"{_summary(np.array(seconds) * 1e3):>22s}   largest |y|/L {deflection:.3f}"
        )
    worst = max(rows["newton"][0])
    print(f"  target <= 15 evaluations for every case: {'met' if worst <= 15 else 'MISSED'} (worst {worst})")
    ratio = np.median(rows["minpack"][1]) / np.median(rows["newton"][1])
    print(f"  median time ratio minpack/newton: {ratio:.1f}x")
    old, old_evaluations = sweep("minpack")
    new, new_evaluations = sweep("newton")
    print(f"60-point sweep over Fy: minpack from rest {old:.3f} s ({old_evaluations} evaluations), ")
    print(f"  newton along the sweep {new:.3f} s ({new_evaluations} evaluations): {old / new:.1f}x faster")
    print(f"  target >= 10x: {'met' if old / new >= 10 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
