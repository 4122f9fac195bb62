"""Regenerate the CNMP-onset versus curve-veering study of docs/cnmp-physics.md.

    python benchmarks/cnmp_veering_study.py            # the study (a few minutes), figures into docs/
    python benchmarks/cnmp_veering_study.py --smoke    # tiny sizes, seconds, figures into a temporary folder

Fixed seeds: every run gives the same paths and the same counts.  It prints
one table per path family (flexnet.studies.onset.FAMILIES) with the counts the
page quotes, and writes docs/cnmp-veering-sr4dof.png (loci of SR4DOF modes 3
and 4 with and without CNMP) and docs/cnmp-veering-distances.png.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flexnet  # noqa: E402
from flexnet.checks.random_mechanisms import random_path  # noqa: E402
from flexnet.studies.onset import NEAR, run_study, summarize, trial_along  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MECHANISMS = ROOT / "mechanisms"
SEED = 2017
FULL = {"random": 1000, "sr4dof": 200, "xy_stage": 60}
SMOKE = {"random": 12, "sr4dof": 4, "xy_stage": 2}


def table(family: str, summary, elapsed: float) -> str:
    d = summary.distances
    finite = d[np.isfinite(d)]
    rows = [
        ("paths (usable draws)", summary.paths),
        ("paths with CNMP somewhere", summary.paths_with_cnmp),
        ("paths with a veering", summary.paths_with_veering),
        ("CNMP onsets", summary.onsets),
        ("  with a generating mode pair (in band)", summary.onsets_in_band),
        (f"  a veering of that pair within {NEAR:g} of the onset", summary.coincident),
        ("  that pair never veers on the path", len(summary.onset_without_veering)),
        (
            "  distance to the nearest veering of the pair: median [min, max]",
            f"{np.median(finite):.3f} [{finite.min():.3f}, {finite.max():.3f}]" if finite.size else "-",
        ),
        ("CNMP intervals (in band)", summary.intervals_in_band),
        ("  holding a veering of their pair", summary.intervals_containing_veering),
        ("veerings", summary.veerings),
        (f"  a CNMP onset within {NEAR:g}", summary.veerings_near_onset),
        ("  inside a CNMP interval", summary.veerings_in_cnmp),
        ("  on a path without any CNMP", len(summary.veering_without_cnmp)),
    ]
    lines = [f"## {family}  ({elapsed:.1f} s)", "", "| quantity | count |", "|---|---|"]
    lines += [f"| {name} | {value} |" for name, value in rows]

    def cases(items) -> str:
        return ", ".join(f"seed {s} at t = {t:.3f} (modes {p[0]}-{p[1]})" for s, t, p in items[:3])

    if summary.onset_without_veering:
        lines.append(f"\nfirst onsets whose pair never veers: {cases(summary.onset_without_veering)}")
    if summary.veering_without_cnmp:
        lines.append(f"\nfirst veerings on paths without CNMP: {cases(summary.veering_without_cnmp)}")
    return "\n".join(lines)


def residue_tables(seeds: int) -> str:
    """The residue-sign rule and the two-mode-plus-residual model on every declared
    channel of ``seeds`` random mechanisms, and the model on SR4DOF's CNMP band."""
    from flexnet.analysis import zeros
    from flexnet.analysis.cnmp_physics import quartets, retained_modes, sign_rule
    from flexnet.checks.random_mechanisms import random_channels

    counts = {"with": 0, "with_rule": 0, "without": 0, "without_rule": 0, "in_band": 0, "missed": 0}
    errors = []
    for model, i, o, z in random_channels(range(seeds)):
        w2, r, _, _ = retained_modes(model, i, o)
        if r.size < 2:
            continue
        key = "with" if z.classes["CNMP"] else "without"
        counts[key] += 1
        counts[f"{key}_rule"] += sign_rule(r).allows_quartet
        for q in quartets(model, z):
            if None in q.modes or not q.frequencies_hz[0] <= q.zero_hz.imag <= q.frequencies_hz[1]:
                continue
            counts["in_band"] += 1
            if q.relative_error is None:
                counts["missed"] += 1
            else:
                errors.append(q.relative_error)
    sr = []
    for y1o in np.linspace(0.043, 0.096, 12):
        model = flexnet.load(MECHANISMS / "sr4dof.yaml", dm23=0.05, Y1o=float(y1o)).linearize()
        (q,) = quartets(model, zeros(model, "P", "X1"))
        sr.append((q.relative_error, q.real_part_error))
    sr = np.array(sr)
    e = np.array(errors)
    return "\n".join(
        [
            f"## residue signs ({seeds} random mechanisms, every declared channel)",
            "",
            "| quantity | count |",
            "|---|---|",
            f"| channels with a CNMP quartet | {counts['with']} |",
            f"|   meeting c − δ₁ − δ_k ≥ 2 | {counts['with_rule']} |",
            f"| channels without | {counts['without']} |",
            f"|   meeting it all the same | {counts['without_rule']} |",
            f"| quartets between their generating pair | {counts['in_band']} |",
            f"|   two-mode model without a complex pair | {counts['missed']} |",
            f"|   relative error in u: median, max | {np.median(e):.2g}, {e.max():.2g} |"
            if e.size
            else "| - | - |",
            f"| SR4DOF band (12 points): error in u, max | {sr[:, 0].max():.2g} |",
            f"| SR4DOF band: error in Re s, max | {sr[:, 1].max():.2g} |",
        ]
    )


def control_tables(samples: int) -> str:
    """What the zeros cost a controller: the SR4DOF band limit at Y1o = 5 % for
    the symmetric and the asymmetric design under 2 % mass tolerances, and the
    right-half-plane transmission zeros of the 2 × 2 XY plant."""
    from flexnet.analysis import zeros
    from flexnet.analysis.limits import channel_limits
    from flexnet.studies.sweep import sweep

    sr4dof = flexnet.load(MECHANISMS / "sr4dof.yaml", Y1o=0.05)
    lines = [
        "## bandwidth limit, SR4DOF P → X1 at Y1o = 5 % (‖S‖∞ ≤ 2, |S| ≤ 0.5 on the band)",
        "",
        "| design | RHP zeros s/2π [Hz] | largest band [Hz] | ‖S‖∞ ≥ for a 160 Hz band |",
        "|---|---|---|---|",
    ]
    for dm23 in (0.0, 0.05, -0.1):
        z = zeros(sr4dof.with_parameters(dm23=dm23).linearize(), "P", "X1")
        peak = channel_limits(z.zeros, z.labels, z.u, peak=2.0)
        band = channel_limits(z.zeros, z.labels, z.u, band_hz=160.0)
        rhp = ", ".join(f"{v.real:.3f}{v.imag:+.3f}j" for v in peak.rhp_zeros_hz) or "none"
        edge = "not limited" if peak.max_band_hz is None else f"{peak.max_band_hz:.2f}"
        lines.append(f"| Δm23 = {100 * dm23:+.0f} % | {rhp} | {edge} | {band.sensitivity_peak_min:.4g} |")
    rng = np.random.default_rng(SEED)
    e2, e3 = rng.normal(0.0, 0.02, samples), rng.normal(0.0, 0.02, samples)
    lines += ["", f"stage masses 2 and 3 each with σ = 2 % ({samples} units per design):", ""]
    lines += [
        "| nominal Δm23 | units limited by a CNMP pair | their band limit: median [min] Hz |",
        "|---|---|---|",
    ]
    for nominal in (0.0, -0.1):
        dm23 = (1 + nominal) * (1 + e2) / (1 + e3) - 1
        values = {"dm23": dm23, "m_secondary": 0.018 * (1 + e3)}
        band = sweep(sr4dof, "P", "X1", samples=values, limit=(2.0, 0.5), progress=False).data[
            "band_limit_hz"
        ]
        hit = np.isfinite(band)
        spread = f"{np.median(band[hit]):.2f} [{band[hit].min():.2f}]" if hit.any() else "-"
        lines.append(f"| {100 * nominal:+.0f} % | {100 * hit.mean():.2f} % | {spread} |")
    xy = flexnet.load(MECHANISMS / "xy_stage.yaml")
    draws = {f"dm{c}": rng.normal(0.0, 0.05, samples // 10) for c in "abcdefgh"}
    draws["Ymso"] = rng.uniform(0.0, 0.1, samples // 10)
    mimo = sweep(xy, ["Fx", "Fy"], ["Xms", "Yms"], samples=draws, progress=False).data
    siso = sweep(xy, "Fx", "Xms", samples=draws, progress=False).data
    lines += [
        "",
        f"XY stage, {samples // 10} random points (secondary masses σ = 5 %, Ymso ∈ [0, 10 %]):",
        f"2 × 2 Fx,Fy → Xms,Yms with RHP transmission zeros: {np.count_nonzero(mimo['cnmp'] + mimo['rnmp'])}; "
        f"SISO Fx → Xms with CNMP zeros: {np.count_nonzero(siso['cnmp'])}",
    ]
    return "\n".join(lines)


def sr4dof_figure(path: Path, points: int) -> None:
    """Loci of modes 3 and 4 along Y1o for dm23 = +5 % (CNMP band) and -5 % (none)."""
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.2), sharey=True)
    for ax, dm23 in zip(axes, (0.05, -0.05)):
        mech = flexnet.load(MECHANISMS / "sr4dof.yaml", dm23=dm23)
        y = lambda t: 0.005 + 0.115 * t  # noqa: E731
        trial = trial_along(mech, ("P", "X1"), {"Y1o": y}, points)
        x = 100 * y(trial.t)
        ax.plot(x, trial.frequencies_hz[:, 2], "-", color="tab:blue", lw=1.2, label="mode 3")
        ax.plot(x, trial.frequencies_hz[:, 3], "-", color="tab:red", lw=1.2, label="mode 4")
        onsets = [tr.t for tr in trial.transitions]
        if len(onsets) >= 2:
            ax.axvspan(100 * y(onsets[0]), 100 * y(onsets[1]), color="0.85", label="CNMP zeros")
        for v in trial.veerings:
            ax.axvline(100 * y(v.t), color="k", ls=":", lw=1.0, label=f"veering ({v.gap_hz:.2f} Hz gap)")
        ax.set_title(f"Δm23 = {100 * dm23:+.0f} %", fontsize="small")
        ax.set_xlabel("operating point Y1o [% of L]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", loc="lower left")
    axes[0].set_ylabel("natural frequency [Hz]")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def distance_figure(path: Path, summaries: dict) -> None:
    fig, ax = plt.subplots(figsize=(6.0, 3.0))
    bins = np.linspace(0.0, 1.0, 41)
    for family, summary in summaries.items():
        d = summary.distances[np.isfinite(summary.distances)]
        if d.size:
            ax.hist(d, bins=bins, histtype="step", lw=1.4, label=f"{family} ({d.size} onsets)")
    ax.axvline(NEAR, color="k", ls=":", lw=1.0, label=f"coincidence ({NEAR:g})")
    ax.set_xlabel("|t_onset − t_veering| of the generating pair [path length]")
    ax.set_ylabel("CNMP onsets")
    ax.legend(fontsize="x-small")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="tiny sizes; figures into a temporary folder")
    args = parser.parse_args()
    sizes = SMOKE if args.smoke else FULL
    out = Path(tempfile.mkdtemp()) if args.smoke else ROOT / "docs"
    points = 31 if args.smoke else 61
    summaries = {}
    for family, trials in sizes.items():
        t0 = time.perf_counter()
        paths = random_path if family == "random" else family
        found = run_study(trials, SEED, points, paths, str(MECHANISMS))
        summaries[family] = summarize(found)
        print(table(family, summaries[family], time.perf_counter() - t0), end="\n\n")
    print(residue_tables(20 if args.smoke else 400), end="\n\n")
    print(control_tables(200 if args.smoke else 20_000), end="\n\n")
    sr4dof_figure(out / "cnmp-veering-sr4dof.png", points if args.smoke else 121)
    distance_figure(out / "cnmp-veering-distances.png", summaries)
    print(f"wrote {out / 'cnmp-veering-sr4dof.png'} and {out / 'cnmp-veering-distances.png'}")


if __name__ == "__main__":
    main()
