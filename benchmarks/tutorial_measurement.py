"""The synthetic "measured" responses of docs/measurement-to-design.md.

The repository holds no lab data, so the tutorial fits two stand-ins made
here: the SR4DOF's (``mechanisms/sr4dof.yaml``) channel P → X1 from hidden
values that the page reveals only at its end,

* m_secondary = 0.0186 kg, dm23 = 0.04 (stage 2 is 4 % heavier than stage 3),
* one modal damping ratio ζ = 0.004 on every mode,

at the operating points Y1o = 0 and Y1o = 0.03 (3 % of L), 240 log-spaced
frequencies from 5 Hz to 300 Hz, each point multiplied by 1 + 0.01·e with e
complex Gaussian of unit RMS (seed 7, both files from one generator in that
order).  The response is the modal sum G(jω) = Σ rᵢ/(ωᵢ² − ω² + 2jζωᵢω) over
the mass-normalized modes of the linearized model, residues rᵢ = (cφᵢ)(φᵢᵀQ)
(:func:`flexnet.studies.identify.modal_response`).

It writes, with :func:`flexnet.format.frf.write_frf`, in µm/N:

* ``docs/data/sr4dof_frf_Y1o_0.csv`` (real and imaginary parts),
* ``docs/data/sr4dof_frf_Y1o_3pct.csv`` (magnitude and phase in degrees).

Run from anywhere::

    python benchmarks/tutorial_measurement.py               # writes docs/data/
    python benchmarks/tutorial_measurement.py --out DIR     # writes DIR/ instead
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import flexnet
from flexnet.analysis import modes
from flexnet.format.frf import write_frf
from flexnet.studies.identify import modal_response

ROOT = Path(__file__).resolve().parent.parent
MECHANISM = ROOT / "mechanisms" / "sr4dof.yaml"
DATA = ROOT / "docs" / "data"

#: The hidden values the tutorial's fit should recover.
HIDDEN = {"m_secondary": 0.0186, "dm23": 0.04}
#: Modal damping ratio of every mode [-].
ZETA = 0.004
#: Relative RMS of the complex Gaussian noise on every point [-].
NOISE = 0.01
#: Seed of the noise generator.
SEED = 7
#: Frequencies of the measurement [Hz].
FREQUENCIES_HZ = np.geomspace(5.0, 300.0, 240)
#: (file name, operating point Y1o [fraction of L], form written).
FILES = (
    ("sr4dof_frf_Y1o_0.csv", 0.0, "real_imag"),
    ("sr4dof_frf_Y1o_3pct.csv", 0.03, "magnitude_phase"),
)
UNIT = "um/N"


def response(y1o: float, rng: np.random.Generator) -> np.ndarray:
    """The noisy synthetic response of P → X1 at ``Y1o`` [m/N] at :data:`FREQUENCIES_HZ`."""
    model = flexnet.load(MECHANISM, **HIDDEN, Y1o=y1o).linearize()
    m = modes(model)
    r = (model.output_row("X1") @ m.shapes) * (m.shapes.T @ model.input_vector("P"))
    G = modal_response(m.omega, r, np.full(m.omega.size, ZETA), 2 * np.pi * FREQUENCIES_HZ)
    e = rng.standard_normal(G.size) + 1j * rng.standard_normal(G.size)
    return G * (1 + NOISE * e / np.sqrt(2))


def write(out: Path = DATA) -> list[Path]:
    """Write both measurement files into ``out``; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    paths = []
    for name, y1o, form in FILES:
        comment = (
            f"SYNTHETIC stand-in for a measurement, written by benchmarks/tutorial_measurement.py\n"
            f"sr4dof.yaml, force P on stage 4, displacement X1 of stage 1, operating point Y1o = {y1o:g}\n"
            f"{NOISE:.0%} relative complex Gaussian noise, seed {SEED}"
        )
        paths.append(
            write_frf(out / name, FREQUENCIES_HZ, response(y1o, rng), unit=UNIT, form=form, comment=comment)
        )
    return paths


def main() -> None:
    """Command line: write the files and print their paths."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DATA, help="folder to write into (default docs/data)")
    args = parser.parse_args()
    for path in write(args.out):
        print(path)


if __name__ == "__main__":
    main()
