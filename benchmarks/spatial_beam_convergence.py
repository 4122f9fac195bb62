"""The spatial beam chain against the 3-D beam FE: the leaf guide in space
(mechanisms/leaf_guide_3d.yaml) with 8 to 64 sub-elements per leaf, at 5 % and
10 % stroke, against the FE's mesh limit (docs/validation-fe.md, "Three-dimensional
beam FE": Richardson from 20, 40 and 80 elements).  Prints the frequencies, the
support stiffness 1/C_zz and their errors; docs/validation-fe.md ("Beams in space:
flexnet against the 3-D FE") records a run.

    python benchmarks/spatial_beam_convergence.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from scipy.linalg import eigh

import flexnet
from flexnet.analysis.stiffness import stage_stiffness

FILE = Path(__file__).parents[1] / "mechanisms" / "leaf_guide_3d.yaml"
#: docs/validation-fe.md, "Three-dimensional beam FE": the FE's mesh limit.
FE_LIMIT = {
    0.05: ([32.6679, 421.7453, 600.0471, 1444.7990, 1828.6257, 2729.7320], 2.00365e6),
    0.10: ([32.8339, 289.1247, 372.7886, 918.0994, 1320.4141, 1981.6619], 9.07268e5),
}


def measure(segments: int, stroke: float) -> tuple[np.ndarray, float, float]:
    doc = yaml.safe_load(FILE.read_text())
    doc["elements"][0]["segments"] = segments
    doc["parameters"]["stroke"] = stroke
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "leaf_guide_3d.yaml"
        path.write_text(yaml.safe_dump(doc))
        start = time.perf_counter()
        model = flexnet.load(path).linearize()
        seconds = time.perf_counter() - start
    frequencies = np.sqrt(eigh(model.K, model.M, eigvals_only=True)) / (2 * np.pi)
    result = stage_stiffness(model, "stage")
    zz = result.coordinates.index("stage.z")
    return frequencies, 1.0 / result.compliance[zz, zz], seconds


def main() -> None:
    print(
        "| stroke | sub-elements | f1 … f6 [Hz] | 1/C_zz [N/m] | largest frequency error | 1/C_zz error | solve [s] |"
    )
    print("|---|---|---|---|---|---|---|")
    for stroke, (fe_f, fe_z) in FE_LIMIT.items():
        for segments in (8, 16, 24, 32, 64):
            f, z, seconds = measure(segments, stroke)
            err = np.abs(f / np.array(fe_f) - 1).max()
            print(
                f"| {stroke:.0%} | {segments} | {', '.join(f'{v:.2f}' for v in f)} | {z:.4e} | "
                f"{100 * err:.3f} % | {100 * (z / fe_z - 1):+.3f} % | {seconds:.2f} |"
            )


if __name__ == "__main__":
    main()
