"""Building blocks of the CNMP-onset versus veering study (flexnet.studies.onset)
and a tiny run; the study itself is benchmarks/cnmp_veering_study.py."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import flexnet
from flexnet.studies.onset import find_veerings, run_study, summarize, trial_along

from .conftest import ROOT, SR4DOF


def _two_modes(t: np.ndarray, coupling: float):
    """K(t) = [[k₁(t), κ], [κ, k₂]] with M = I: the eigenvalues (ω²) veer at
    k₁ = k₂ (t = 0.4 here) with a minimum gap 2κ in ω²."""
    freqs, shapes = [], []
    for value in t:
        k1 = 1.0e6 * (0.8 + 0.5 * value)
        w2, phi = np.linalg.eigh(np.array([[k1, coupling], [coupling, 1.0e6]]))
        freqs.append(np.sqrt(w2) / (2 * np.pi))
        shapes.append(phi)
    return np.array(freqs), np.array(shapes)


def test_a_veering_of_two_coupled_modes_is_found_where_the_diagonal_terms_meet():
    t = np.linspace(0.0, 1.0, 41)
    freqs, shapes = _two_modes(t, 2.0e4)
    (veer,) = find_veerings(t, freqs, shapes)
    assert veer.pair == (1, 2)
    assert veer.t == pytest.approx(0.4, abs=0.01)  # parabola through grid points 0.025 apart
    # the gap in ω² at the veering is 2κ: in Hz, (√(k+κ) − √(k−κ))/2π at k = 1e6
    expected = (np.sqrt(1.02e6) - np.sqrt(0.98e6)) / (2 * np.pi)
    assert veer.gap_hz == pytest.approx(expected, rel=0.05)


def test_modes_that_only_drift_apart_do_not_veer():
    t = np.linspace(0.0, 1.0, 41)
    freqs = np.column_stack([100 + 10 * t, 150 + 30 * t])
    shapes = np.broadcast_to(np.eye(2), (t.size, 2, 2))
    assert find_veerings(t, freqs, shapes) == []
    # a gap minimum without exchange of shapes (the same eigenvectors throughout) is no veering either
    freqs = np.column_stack([100 + 0 * t, 110 - 8 * np.sin(np.pi * t)])
    assert find_veerings(t, freqs, shapes) == []


def test_sr4dof_path_gives_the_documented_cnmp_band_and_the_veering_of_modes_3_and_4():
    """dm23 = 5 %: the CNMP band is Y1o = 4.15–9.70 % on a 0.05 % grid
    (docs/paper-comparison.md), so the refined edges lie in (4.10, 4.15] and
    [9.70, 9.75); modes 3 and 4 veer inside it, near Y1o = 6.9 %."""
    y = lambda t: 0.02 + 0.1 * t  # noqa: E731
    trial = trial_along(flexnet.load(SR4DOF, dm23=0.05), ("P", "X1"), {"Y1o": y}, points=81)
    onset, offset = trial.transitions
    assert onset.onset and not offset.onset
    assert 0.0410 < y(onset.t) <= 0.0415 and 0.0970 <= y(offset.t) < 0.0975
    assert onset.pair == offset.pair == (3, 4)
    (veer,) = [v for v in trial.veerings if v.pair == (3, 4)]
    assert y(onset.t) < y(veer.t) < y(offset.t) and y(veer.t) == pytest.approx(0.069, abs=0.002)


def test_tiny_study_is_reproducible_and_consistent():
    first = run_study(6, seed=11, points=31, family="sr4dof", directory=str(ROOT / "mechanisms"))
    again = run_study(6, seed=11, points=31, family="sr4dof", directory=str(ROOT / "mechanisms"))
    assert [[tr.t for tr in a.transitions] for a in first] == [[tr.t for tr in b.transitions] for b in again]
    summary = summarize(first)
    assert summary.paths == len(first) > 0
    assert summary.coincident <= summary.onsets_in_band <= summary.onsets
    assert summary.veerings_near_onset <= summary.veerings
    assert all(0.0 < tr.t < 1.0 for trial in first for tr in trial.transitions)


def test_study_script_smoke_run_prints_every_family():
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "cnmp_veering_study.py"), "--smoke"],
        capture_output=True,
        text=True,
        timeout=600,  # a guard against a hang, not a speed check
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    for family in ("## random", "## sr4dof", "## xy_stage"):
        assert family in done.stdout
    assert "CNMP onsets" in done.stdout and "wrote" in done.stdout
