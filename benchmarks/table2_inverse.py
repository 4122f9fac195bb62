"""The inverse of the paper's Table 2 on the XY stage: the smallest secondary-mass
deviations that reproduce observed phase drops (``flexnet identify
--phase-drops``), for the drops of the paper's Fig. 1(b) and for each row of
Table 2, against Table 2's own patterns.

    python benchmarks/table2_inverse.py      # about 2 minutes

Prints the numbers of docs/beyond-the-paper.md, section 6, and writes
docs/table2-inverse.png.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import flexnet
from flexnet.analysis import zeros
from flexnet.paper import published as paper
from flexnet.studies.phase_drops import Observation, explain_phase_drops

ROOT = Path(__file__).resolve().parents[1]
FIGURE = ROOT / "docs" / "table2-inverse.png"
SECONDARY = [f"dm{s}" for s in paper.SECONDARY_STAGES]
L_MM = 47.5
CASES = {
    "Fig. 1(b): 0/360/720 deg at Yms = 0/1.5/3 mm": [
        Observation({"Ymso": 0.0}, 0.0),
        Observation({"Ymso": 1.5 / L_MM}, 360.0),
        Observation({"Ymso": 3.0 / L_MM}, 720.0),
    ],
    **{
        f"Table 2 row {k + 1}: {row.phase_drop_deg:g} deg at Ymso = {100 * row.Ymso:g} %": [
            Observation({"Ymso": 0.0}, 0.0),
            Observation({"Ymso": row.Ymso}, row.phase_drop_deg),
        ]
        for k, row in enumerate(paper.TABLE2)
        if row.phase_drop_deg
    },
}


def table2_on_this_model(mech) -> list[tuple[float, float, float]]:
    """(norm, the paper's drop, this model's drop) of each nonzero row of Table 2."""
    out = []
    for row in paper.TABLE2[1:]:
        model = mech.with_parameters(**row.parameters()).linearize()
        out.append(
            (
                float(np.linalg.norm(list(row.deviations.values()))),
                row.phase_drop_deg,
                zeros(model, "Fx", "Xms").phase_drop_deg,
            )
        )
    return out


def main() -> int:
    mech = flexnet.load(ROOT / "mechanisms" / "xy_stage.yaml")
    results = {}
    for label, observations in CASES.items():
        start = time.perf_counter()
        fit = explain_phase_drops(mech, "Fx", "Xms", SECONDARY, observations, rays=400, refine=8)
        results[label] = fit
        print(f"{label}  ({time.perf_counter() - start:.0f} s)")
        print(f"  {fit.reproducing_rays} of {fit.rays} rays reach a reproducing pattern within |d| <= 30 %")
        for k, p in enumerate(fit.patterns, 1):
            devs = "  ".join(f"{n[2:]} {100 * v:+.2f}" for n, v in p.deviations.items())
            print(f"  pattern {k}: |d| = {100 * p.norm:.2f} %   {devs}   drops {p.drops_deg}")
    for norm, drop, here in table2_on_this_model(mech):
        print(f"Table 2 row with {drop:g} deg: |d| = {100 * norm:.1f} %, this model gives {here:g} deg")
    figure(results)
    return 0


def figure(results: dict) -> None:
    from flexnet.viz.figures import new_figure, save

    fig = new_figure((9.0, 3.4))
    axes = fig.subplots(1, 2, sharey=False)
    x = np.arange(len(SECONDARY))
    labels = list(results)
    fig1b = results[labels[0]]
    width = 0.8 / max(len(fig1b.patterns), 1)
    for k, p in enumerate(fig1b.patterns):
        axes[0].bar(x + (k - (len(fig1b.patterns) - 1) / 2) * width, [100 * v for v in p.deviations.values()], width,
                    label=f"pattern {k + 1}, |d| = {100 * p.norm:.1f} %")  # fmt: skip
    axes[0].set_title("smallest patterns reproducing Fig. 1(b)", fontsize=9)
    for k, (label, row) in enumerate(zip(labels[1:], [r for r in paper.TABLE2 if r.phase_drop_deg])):
        best = results[label].best
        shift = -0.3 + 0.2 * 2 * k
        axes[1].bar(x + shift, [100 * row.deviations[s] for s in paper.SECONDARY_STAGES], 0.2,
                    label=f"Table 2, {row.phase_drop_deg:g} deg (paper)")  # fmt: skip
        if best is not None:
            axes[1].bar(x + shift + 0.2, [100 * v for v in best.deviations.values()], 0.2,
                        label=f"smallest for {row.phase_drop_deg:g} deg, |d| = {100 * best.norm:.1f} %")  # fmt: skip
    axes[1].set_title("Table 2's rows and the smallest patterns for the same drop", fontsize=9)
    for ax in axes:
        ax.set_xticks(x, list(paper.SECONDARY_STAGES))
        ax.set_xlabel("secondary stage")
        ax.set_ylabel("mass deviation [%]")
        ax.axhline(0, color="k", lw=0.5)
        ax.legend(fontsize=6)
    save(fig, FIGURE)


if __name__ == "__main__":
    raise SystemExit(main())
