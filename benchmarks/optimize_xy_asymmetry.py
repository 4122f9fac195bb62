"""The paper's goal as an optimization: the intentional pattern of the XY stage's
eight secondary masses that keeps P(CNMP) ≤ 1 % over |Xmso|, |Ymso| ≤ 5 % for
both channels under σ = 2 % stage-mass tolerances, with the least added mass
(``flexnet optimize``), against ``design-asymmetry``'s one-parameter answer,
each checked by an independent plain Monte Carlo of 10⁴ samples.

    python benchmarks/optimize_xy_asymmetry.py            # about 20 minutes
    python benchmarks/optimize_xy_asymmetry.py --refine   # 40 more steps from the cached design
    python benchmarks/optimize_xy_asymmetry.py --refine --samples 4000   # the same on more samples
    python benchmarks/optimize_xy_asymmetry.py --first-order --samples 4000   # is it a KKT point?
    python benchmarks/optimize_xy_asymmetry.py --settle 5 --samples 4000   # a round of 5 fixed-sample optima
    python benchmarks/optimize_xy_asymmetry.py --figure-only
    python benchmarks/optimize_xy_asymmetry.py --smoke    # a few minutes, coarse

Writes flexnet/paper/cached/optimized_asymmetry.json (the numbers of
docs/beyond-the-paper.md, section 7) and docs/optimized-asymmetry.png.
"""

from __future__ import annotations

import argparse
import json
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import flexnet
from flexnet.studies import ToleranceOptions, design_asymmetry
from flexnet.studies.optimize import Goal, check_cnmp, optimize, settle_seed
from flexnet.studies.optimize import settle_round as flexnet_settle_round
from flexnet.studies.sweep import stage_masses

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "flexnet" / "paper" / "cached" / "optimized_asymmetry.json"
FIGURE = ROOT / "docs" / "optimized-asymmetry.png"
CHANNELS = [("Fx", "Xms"), ("Fy", "Yms")]
SECONDARY = [f"dm{c}" for c in "abcdefgh"]
SIGMA, TARGET, SEED = 0.02, 0.01, 2017
FULL = {
    "grid": 5,
    "samples": 800,
    "starts": 24,
    "check": 10_000,
    "fine": 11,
    "fine_samples": 2000,
    "offsets": 41,
}
SMOKE = {"grid": 3, "samples": 150, "starts": 1, "check": 1000, "fine": 5, "fine_samples": 300, "offsets": 11}


def workspace(n: int) -> dict[str, np.ndarray]:
    values = np.linspace(-0.05, 0.05, n)
    return {"Xmso": values, "Ymso": values}


def optimized(mech, sizes: dict, starts: int | None = None) -> dict:
    """The eight-mass design from ``mech``'s values (the file's, or a cached design
    to refine), its added mass counted from the nominal file."""
    start = time.perf_counter()
    nominal = flexnet.load(ROOT / "mechanisms" / "xy_stage.yaml")
    design = optimize(
        mech, dict.fromkeys(SECONDARY, (0.0, 1.0)), "added-mass", [Goal("p-cnmp", "<=", TARGET)],
        channels=CHANNELS, workspace=workspace(sizes["grid"]), mass_sigma=SIGMA, samples=sizes["samples"],
        seed=SEED, starts=sizes["starts"] if starts is None else starts, check_samples=sizes["check"],
    )  # fmt: skip
    return {
        "variables": design.variables,
        "added_mass_kg": added_mass(nominal, design.variables),
        "feasible": design.feasible,
        "constraint_upper_bound_worst": max(design.constraints[0]["values"]),
        "steps": design.steps,
        "runs": design.starts,
        "notes": design.notes,
        "check": {k: v for k, v in design.check.items() if k != "probability"},
        "wall_time_s": time.perf_counter() - start,
    }


def summary(design: dict, settings: dict) -> dict:
    """One run of the search, for the cache's ``history``: its samples per design,
    steps, added mass [kg], own certificate and independent check."""
    return {
        "samples": settings.get("refine_samples", settings["samples"]),
        "steps": design["steps"],
        "runs": design["runs"],
        "added_mass_kg": design["added_mass_kg"],
        "feasible": design["feasible"],
        "constraint_upper_bound_worst": design.get("constraint_upper_bound_worst"),
        "check_worst": design["check"]["worst"],
        "check_worst_upper": design["check"]["worst_upper"],
        "wall_time_s": design["wall_time_s"],
    }


def one_parameter(mech, sizes: dict) -> dict:
    """design-asymmetry's answer: one offset (dma) along Ymso at Xmso = 0, Fx → Xms."""
    start = time.perf_counter()
    options = ToleranceOptions(mass_sigma=SIGMA, samples=1000, seed=SEED)
    found = design_asymmetry(
        mech, "Fx", "Xms", {"dma": np.linspace(0.0, 1.0, sizes["offsets"])}, "Ymso", np.linspace(-0.05, 0.05, 11),
        options, target=TARGET,
    )  # fmt: skip
    chosen = found.chosen or {}
    return {"chosen": chosen, "wall_time_s": time.perf_counter() - start}


def checked(mech, variables: dict, sizes: dict, seed: int) -> dict:
    """Plain Monte Carlo of a design over the fine workspace grid, both channels."""
    P = check_cnmp(
        mech.with_parameters(**variables),
        CHANNELS,
        workspace(sizes["fine"]),
        SIGMA,
        sizes["fine_samples"],
        seed,
    )
    return {
        "probability": P.tolist(),
        "worst": float(P.max()),
        "worst_per_channel": P.max(axis=(0, 1)).tolist(),
    }


def first_order(mech, variables: dict, sizes: dict, seed: int) -> dict:
    """Whether a design is a first-order (KKT) point of its problem, on fresh samples:
    the added mass's gradient against the cone of the active constraints' gradients
    (upper bounds of P(CNMP) within two standard errors of the target) and of the
    variables at their lower bound (``first_order_residual``).  The residual is
    relative to the mass gradient: 0 at a KKT point; where it is large, a lighter
    design keeps the active bounds to first order."""
    from flexnet.studies.optimize import CnmpProbability, first_order_residual, stage_mass_slope

    names = list(variables)
    x = np.array([variables[n] for n in names])
    cnmp = CnmpProbability.of(mech, names, CHANNELS, workspace(sizes["grid"]), SIGMA, sizes["samples"], seed)
    cnmp.resample(x)
    bound, gradient = cnmp.evaluate(x)
    _, _, variance, _ = cnmp.estimate(x)
    mass_gradient = stage_mass_slope(mech, names, x).sum(axis=0)  # [kg] per unit of each variable
    active = np.flatnonzero(bound >= TARGET - 2 * np.sqrt(variance))
    at_lower = [i for i, value in enumerate(x) if value <= 1e-9]
    residual = first_order_residual(mass_gradient, gradient[active], x, [(0.0, 1.0)] * len(names))
    return {
        "samples": sizes["samples"],
        "seed": seed,
        "active": len(active),
        "at_lower_bound": [names[i] for i in at_lower],
        "residual": residual,
        "worst_bound": float(bound.max()),
    }


def added_mass(nominal, variables: dict) -> float:
    """Σ stage masses [kg] at ``variables`` minus the nominal file's."""
    return float(stage_masses(nominal.with_parameters(**variables)).sum() - stage_masses(nominal).sum())


def optimum_record(design, nominal, samples: int) -> dict:
    """A fixed-sample optimum for the cache: its pattern, added mass [kg], bound on
    its own samples, first-order residual, whether the trust region binds, check."""
    return {
        "seed": design.check["seed"] - 1,
        "samples": samples,
        "variables": design.variables,
        "added_mass_kg": added_mass(nominal, design.variables),
        "constraint_upper_bound_worst": max(design.constraints[0]["values"]),
        "first_order": design.first_order,
        "trust_region_binds": bool(design.notes),
        "check": {k: v for k, v in design.check.items() if k != "probability"},
    }


def settle_round(mech, result: dict, sizes: dict, sets: int) -> dict:
    """One round of ``settle_round`` from the cached design: its fixed-sample optima on
    ``sets`` sample sets and their mean pattern, which replaces the design where its
    fresh check's upper 95 % bound meets the target at every point and channel."""
    start = time.perf_counter()
    rounds = result.setdefault("settle_rounds", [])
    found = flexnet_settle_round(
        mech.with_parameters(**result["optimized"]["variables"]), dict.fromkeys(SECONDARY, (0.0, 1.0)),
        "added-mass", [Goal("p-cnmp", "<=", TARGET)], CHANNELS, workspace(sizes["grid"]), SIGMA,
        sizes["samples"], settle_seed(SEED, len(rounds), sets), sets, sizes["check"],
    )  # fmt: skip
    nominal = flexnet.load(ROOT / "mechanisms" / "xy_stage.yaml")
    check = {k: v for k, v in found.check.items() if k != "probability"}
    rounds.append(
        {
            "from_added_mass_kg": result["optimized"]["added_mass_kg"],
            "optima": [optimum_record(d, nominal, sizes["samples"]) for d in found.optima],
            "mean": {
                "variables": found.mean,
                "added_mass_kg": added_mass(nominal, found.mean),
                "check": check,
            },
            "accepted": found.kept,
        }
    )
    print("settle round:", json.dumps(rounds[-1]))
    if found.kept:
        result.setdefault("history", []).append(summary(result["optimized"], result["settings"]))
        result["optimized"] = {
            "variables": found.mean,
            "added_mass_kg": rounds[-1]["mean"]["added_mass_kg"],
            "feasible": True,
            "constraint_upper_bound_worst": check["worst_upper"],
            "steps": sets,
            "runs": 1,
            "notes": [f"the mean pattern of {sets} fixed-sample optima (settle round {len(rounds)})"],
            "check": check,
            "wall_time_s": time.perf_counter() - start,
        }
    return result


def figure(result: dict, path: Path) -> None:
    from flexnet.viz.figures import new_figure, save

    fig = new_figure((10.0, 3.8))
    bars, *maps = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1.4, 1, 1], "wspace": 0.45})
    x = np.arange(len(SECONDARY))
    opt = [100 * result["optimized"]["variables"][p] for p in SECONDARY]
    one = [100 * result["one_parameter"]["chosen"].get(p, 0.0) for p in SECONDARY]
    bars.bar(x - 0.2, opt, 0.4, label="flexnet optimize (8 masses)")
    bars.bar(x + 0.2, one, 0.4, label="design-asymmetry (dma only)")
    bars.set_xticks(x, [p[2:] for p in SECONDARY])
    bars.set_xlabel("secondary stage")
    bars.set_ylabel("intentional added mass [% of m_secondary]")
    bars.legend(fontsize=7)
    P = np.array(result["optimized_fine"]["probability"])
    extent = [-5, 5, -5, 5]
    for ax, k, (i, o) in zip(maps, range(2), CHANNELS):
        im = ax.imshow(100 * P[:, :, k].T, origin="lower", extent=extent, vmin=0, vmax=5, cmap="viridis")
        ax.set_title(f"optimized: P(CNMP) {i}→{o}", fontsize=8)
        ax.set_xlabel("Xmso [% of L]")
        ax.set_ylabel("Ymso [% of L]", labelpad=1)
    fig.colorbar(im, ax=maps, label="P(CNMP) [%]", shrink=0.8)
    save(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="coarse sizes (a check that it runs)")
    parser.add_argument("--refine", action="store_true", help="continue from the cached design")
    parser.add_argument("--figure-only", action="store_true", help="redraw the figure from the cache")
    parser.add_argument("--samples", type=int, help="samples per design of the search's P(CNMP) estimate")
    parser.add_argument(
        "--first-order", action="store_true", help="only the cached design's first-order check"
    )
    parser.add_argument(
        "--settle",
        type=int,
        metavar="SETS",
        help="a settle round: the cached design's fixed-sample optima on SETS sample sets, their mean",
    )
    args = parser.parse_args(argv)
    if args.figure_only:
        figure(json.loads(CACHE.read_text()), FIGURE)
        return 0
    if args.first_order:
        result = json.loads(CACHE.read_text())
        sizes = {**FULL, "samples": args.samples or FULL["samples"]}
        mech = flexnet.load(ROOT / "mechanisms" / "xy_stage.yaml")
        result["first_order"] = first_order(mech, result["optimized"]["variables"], sizes, SEED + 11)
        print("first-order check:", result["first_order"])
        CACHE.write_text(json.dumps(result, indent=1) + "\n")
        return 0
    sizes = dict(SMOKE if args.smoke else FULL)
    if args.samples:
        sizes["samples"] = args.samples
    mech = flexnet.load(ROOT / "mechanisms" / "xy_stage.yaml")
    if args.settle:
        result = settle_round(mech, json.loads(CACHE.read_text()), sizes, args.settle)
    elif args.refine:
        result = json.loads(CACHE.read_text())
        result.setdefault("history", []).append(summary(result["optimized"], result["settings"]))
        result.pop("first_pass", None)
        result["settings"]["refine_samples"] = sizes["samples"]
        result["optimized"] = optimized(
            mech.with_parameters(**result["optimized"]["variables"]), sizes, starts=0
        )
    else:
        result = {"settings": {"sigma": SIGMA, "target": TARGET, "seed": SEED, **sizes}}
        result["optimized"] = optimized(mech, sizes)
        result["one_parameter"] = one_parameter(mech, sizes)
        print("design-asymmetry:", result["one_parameter"])
        result["one_parameter_fine"] = checked(mech, result["one_parameter"]["chosen"], sizes, SEED + 7)
    print("optimized:", json.dumps(result["optimized"], indent=1))
    result["first_order"] = first_order(mech, result["optimized"]["variables"], sizes, SEED + 11)
    print("first-order check:", result["first_order"])
    result["optimized_fine"] = checked(mech, result["optimized"]["variables"], sizes, SEED + 7)
    print("worst P over the fine grid: optimized", result["optimized_fine"]["worst"],
          "one-parameter", result["one_parameter_fine"]["worst"])  # fmt: skip
    result["computed_utc"] = datetime.now(UTC).isoformat(timespec="seconds")
    if not args.smoke:
        CACHE.write_text(json.dumps(result, indent=1) + "\n")
        figure(result, FIGURE)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
