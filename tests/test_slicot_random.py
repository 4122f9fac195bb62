"""Zeros against SLICOT on the shipped and 200 random mechanisms (issue 6).

flexnet's zeros come from its own deflated pencils; python-control's
``zeros`` calls SLICOT ab08nd (through slycot) on the state space
``LinearModel.to_control`` exports.  Two independent algorithms on the same
model must give the same zeros (1e-6 relative, the issue's tolerance) and the
same count of complex right-half-plane zeros.  Where they differ by more
(a few channels of badly scaled random mechanisms), the backward error of
each root — the smallest singular value of the system matrix at it — must
show flexnet's to be at least as good.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import flexnet
from flexnet.analysis import damped_zeros, zeros
from flexnet.checks.random_mechanisms import random_mechanism

from .conftest import SR4DOF, XY_STAGE

control = pytest.importorskip("control", reason="python-control is in the test extra")
pytest.importorskip("slycot", reason="slycot (SLICOT) is in the test extra")

#: Relative agreement asked for by the issue.
RELATIVE = 1e-6
#: A zero is off an axis when its real (imaginary) part exceeds this fraction
#: of its modulus; far below ζ = 1e-3, far above roundoff of either algorithm.
OFF_AXIS = 1e-7


def _channels(mech):
    """Every declared input/output pair of a generated mechanism (at most four)."""
    return [(i, o) for i in mech.data.inputs for o in mech.data.outputs][:4]


def _matching(ours: np.ndarray, theirs: np.ndarray):
    """Optimal one-to-one matching: (our zeros, their zeros, relative distances)."""
    assert ours.size == theirs.size, (np.sort_complex(ours), np.sort_complex(theirs))
    scale = np.maximum(np.abs(theirs)[None, :], 1.0)
    cost = np.abs(ours[:, None] - theirs[None, :]) / scale
    rows, cols = linear_sum_assignment(cost)
    return ours[rows], theirs[cols], cost[rows, cols]


def _backward_error(model, i, o, s: complex) -> float:
    """Smallest singular value of the system matrix [[sI - A, b], [c, 0]] relative to its
    norm: how far the data must move for ``s`` to be an exact zero."""
    A, B, C, _ = model.state_matrices(i, o)
    S = np.block([[s * np.eye(A.shape[0]) - A, B], [C, np.zeros((1, 1))]])
    sigma = np.linalg.svd(S, compute_uv=False)
    return float(sigma[-1] / sigma[0])


def _cnmp_count(s: np.ndarray) -> int:
    size = np.maximum(np.abs(s), 1e-300)
    return int(np.sum((s.real > OFF_AXIS * size) & (np.abs(s.imag) > OFF_AXIS * size)))


def _is_identically_zero(model, i, o) -> bool:
    """|G(jω)| ≤ 1e-10 |c| |Q| ‖(K - ω²M + jωD)⁻¹‖ at ω across the modes."""
    Q, c, D = model.input_vector(i), model.output_row(o), model.damping_matrix()
    w = np.sqrt(np.linalg.eigvals(np.linalg.solve(model.M, model.K)).real.clip(1.0))
    for omega in np.concatenate([0.5 * w, 1.3 * w]):
        dynamic = model.K - omega**2 * model.M + 1j * omega * D
        bound = np.linalg.norm(c) * np.linalg.norm(Q) * np.linalg.norm(np.linalg.inv(dynamic), 2)
        if abs(c @ np.linalg.solve(dynamic, Q)) > 1e-10 * bound:
            return False
    return True


def _slicot_zeros(model, i, o, ratio=None):
    return np.asarray(control.zeros(model.to_control(i, o, ratio=ratio)), complex)


#: Zeros are compared up to this multiple of the highest natural frequency.
#: Farther out, a zero is fixed by Markov parameters c A^k b within ~1e-12 of
#: roundoff (random mechanisms mix 10 g and 30 kg stages), neither algorithm
#: resolves it, and no lumped model is valid there anyway.
BAND = 10.0


def _in_band(s: np.ndarray, model) -> np.ndarray:
    return s[np.abs(s) <= BAND * model.velocity_scale()]


def _check(model, i, o) -> int:
    """Compare one channel; returns how many zero pairs needed the backward-error verdict."""
    ours = _in_band(damped_zeros(model, i, o), model)
    theirs = _in_band(_slicot_zeros(model, i, o), model)
    mine, slicot, distance = _matching(ours, theirs)
    adjudicated = 0
    for a, b, d in zip(mine, slicot, distance):
        if d > RELATIVE:
            # apart by more than 1e-6: the one with the smaller backward error is the better
            # root; below machine epsilon both are exact to working precision, and the
            # two apart are an ill-conditioned (near-double) zero, not an error of either
            ours_error, theirs_error = _backward_error(model, i, o, a), _backward_error(model, i, o, b)
            assert ours_error <= max(theirs_error, np.finfo(float).eps), (a, b, d)
            adjudicated += 1
    assert _cnmp_count(ours) == _cnmp_count(theirs)
    undamped = zeros(model, i, o)
    if undamped.classes["indeterminate"] == 0:
        slicot_undamped = _in_band(_slicot_zeros(model, i, o, ratio=0.0), model)
        assert _cnmp_count(_in_band(undamped.zeros, model)) == _cnmp_count(slicot_undamped)
    return adjudicated


@pytest.mark.parametrize(
    "path, params, channel",
    [
        (SR4DOF, {"Y1o": 0.05, "dm23": 0.05}, ("P", "X1")),
        (SR4DOF, {"Y1o": 0.08, "dm23": -0.03}, ("P", "X1")),
        (XY_STAGE, {"Ymso": 0.0954}, ("Fx", "Xms")),
        (XY_STAGE, {"Ymso": 0.05}, ("Fy", "Yms")),
    ],
)
def test_zeros_agree_with_slicot_on_the_shipped_mechanisms(path, params, channel):
    assert _check(flexnet.load(path, **params).linearize(), *channel) == 0


def test_zeros_agree_with_slicot_on_200_random_mechanisms():
    checked = cnmp_seen = decoupled = adjudicated = 0
    for seed in range(200):
        generated = random_mechanism(seed)
        mech = generated.load()
        model = mech.linearize()
        for i, o in _channels(mech):
            if not (np.any(model.input_vector(i)) and np.any(model.output_row(o))):
                continue  # a channel along a coordinate that does not move at first order
            try:
                damped_zeros(model, i, o)
            except flexnet.ModelError as exc:
                # flexnet calls G(s) ≡ 0 (no zeros defined; SLICOT's output is then
                # arbitrary): check it directly, G(jω) is roundoff at several ω
                assert "identically zero" in str(exc)
                assert _is_identically_zero(model, i, o)
                decoupled += 1
                continue
            adjudicated += _check(model, i, o) > 0
            checked += 1
            cnmp_seen += zeros(model, i, o).classes["CNMP"] > 0
    assert checked >= 200
    # SLICOT on the exported state space meets 1e-6 on nearly every channel; the few
    # it misses (stages of 10 g beside 30 kg) are settled for flexnet by backward error
    assert adjudicated <= 0.03 * checked
    assert cnmp_seen > 0  # the random set does contain CNMP channels, so the class check bites
