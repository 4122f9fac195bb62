"""Invariants on random mechanisms (issue 7).

Random well-posed mechanisms from :mod:`flexnet.checks.random_mechanisms` (chains, trees and
loops of parallelograms and DPFMs, bearings, springs, operating points) go
through the YAML loader and must keep the properties the model promises.

Tolerances: quantities that are equal in exact arithmetic but computed
through different coordinates (frequencies, G(u)) agree to 1e-7 relative:
roundoff (1e-16) amplified by the condition of the velocity maps and of the
nonlinear solve (its residual tolerance is 1e-9 of the force and length
scales, which moves the operating point by ~1e-9 relative and M, K by as
much); a G(u) that is zero to first order is compared at 1e-9 of
‖(K + uM)⁻¹‖‖Q‖‖c‖ instead.  Definiteness is judged against the mechanism's
own stiffness scale (largest element stiffness) at 1e-9.  Collocated zeros
match the held mechanism's poles to 1e-6: they come from the modal pencil of
:mod:`flexnet.analysis`, whose cancellation threshold (residues below 1e-9
of the largest) moves a zero next to a nearly cancelled pole; the largest
difference seen over 1 139 random mechanisms was 1.4e-7.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.linalg import eigh

import flexnet
from flexnet.checks.random_mechanisms import GeneratedMechanism, mechanisms, random_mechanism

# 75 examples per property keep the module at ~20 s on two cores (FLEXNET_PROPERTY_EXAMPLES
# raises it for a longer search).
PROPERTY = settings(
    max_examples=int(os.environ.get("FLEXNET_PROPERTY_EXAMPLES", 75)),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
RELATIVE = 1e-7


def _stiffness_scale(mech: flexnet.Mechanism) -> float:
    return max(e.stiffness for e in mech.elements)


def _squared_frequencies(model: flexnet.LinearModel) -> np.ndarray:
    return eigh(model.K, model.M, eigvals_only=True)


def _transfer(model: flexnet.LinearModel, input: str, output: str, u: float) -> float:
    """G(u) = cᵀ (K + u M)⁻¹ Q [m/N], u = s²."""
    return float(model.output_row(output) @ np.linalg.solve(model.K + u * model.M, model.input_vector(input)))


def _transfer_scale(model: flexnet.LinearModel, input: str, output: str, u: float) -> float:
    """‖(K + uM)⁻¹‖₂ ‖Q‖ ‖c‖: the size roundoff in G(u) is relative to (a
    channel that is zero to first order gives roundoff-sized values)."""
    inverse = np.linalg.norm(np.linalg.inv(model.K + u * model.M), 2)
    return inverse * np.linalg.norm(model.input_vector(input)) * np.linalg.norm(model.output_row(output))


def _test_points(w2: np.ndarray) -> list[float]:
    """u between and around the distinct poles -ω², and on the positive axis."""
    poles = np.sort(w2)
    distinct = poles[np.concatenate([[True], np.diff(poles) > 1e-6 * poles[1:]])]
    between = np.sqrt(distinct[:-1] * distinct[1:])
    return [*(-between), -0.5 * poles[0], -2.0 * poles[-1], 0.0, poles[0]]


# ------------------------------------------------------------- well-posed
def test_generated_mechanisms_are_well_posed():
    """The plain-function generator keeps its promise over many seeds."""
    for seed in range(60):
        generated = random_mechanism(seed)
        mech = generated.load()
        op = mech.operating_point()
        assert not op.warnings, (seed, op.warnings)
        for element in mech.assembly.constrained:
            assert abs(op.deflections[element.name]) < 0.1 * element.length
        assert all(mech.graph.degree(s) > 0 for s in mech.stages)
        assert mech.dof == generated.expected_dof >= 1


def test_generator_covers_every_topology_and_kind():
    seen = set()
    for seed in range(40):
        generated = random_mechanism(seed)
        kinds = {e["type"] for e in generated.data["elements"]}
        seen |= {generated.topology, *kinds}
        seen |= {"bearing"} if any("fixed" in s for s in generated.data["stages"].values()) else set()
        seen |= {"prescribed"} if generated.data.get("operating_point", {}).get("prescribed") else set()
    assert seen >= {"chain", "tree", "loop", "parallelogram", "dpfm", "spring", "bearing", "prescribed"}


def test_same_seed_same_mechanism():
    assert random_mechanism(11).text == random_mechanism(np.random.default_rng(11)).text
    assert random_mechanism(11).text != random_mechanism(12).text


# ------------------------------------------------------------- structure
@PROPERTY
@given(mechanisms())
def test_dof_is_coordinates_minus_rank(generated: GeneratedMechanism):
    mech = generated.load()
    n = len(mech.coordinates)
    G0 = mech.assembly.constraint_jacobian(np.zeros(n))
    G = mech.assembly.constraint_jacobian(mech.operating_point().q)
    assert mech.dof == n - np.linalg.matrix_rank(G0) == n - np.linalg.matrix_rank(G)
    assert mech.dof == generated.expected_dof  # counted independently from the tie forest


@PROPERTY
@given(mechanisms())
def test_mass_matrix_is_symmetric_positive_definite(generated: GeneratedMechanism):
    model = generated.load().linearize()
    np.testing.assert_allclose(model.M, model.M.T, rtol=0, atol=1e-12 * np.abs(model.M).max())
    assert np.linalg.eigvalsh(model.M).min() > 0
    np.linalg.cholesky(model.M)


@PROPERTY
@given(mechanisms())
def test_stiffness_matrix_is_symmetric_positive_definite_when_grounded(generated: GeneratedMechanism):
    mech = generated.load()
    model = mech.linearize()
    scale = _stiffness_scale(mech)
    np.testing.assert_allclose(model.K, model.K.T, rtol=0, atol=1e-12 * scale)
    assert np.linalg.eigvalsh(model.K).min() > 1e-9 * scale
    # the stiffness before projection is symmetric too (the λ-term included)
    op = model.operating_point
    full = mech.assembly.elastic_stiffness(op.q) + mech.assembly.constraint_hessian_sum(op.q, op.multipliers)
    np.testing.assert_allclose(full, full.T, rtol=0, atol=1e-12 * scale)


@PROPERTY
@given(mechanisms(grounded=False))
def test_free_floating_stiffness_is_semidefinite_with_two_rigid_modes(generated: GeneratedMechanism):
    mech = generated.load()
    model = mech.linearize()
    scale = _stiffness_scale(mech)
    w = np.linalg.eigvalsh(model.K)
    assert w.min() > -1e-9 * scale
    assert np.sum(np.abs(w) <= 1e-9 * scale) == 2  # rigid translation in x and in y


# ------------------------------------------------------------- invariance
_NAMES = st.lists(
    st.from_regex(r"[A-Za-z][A-Za-z0-9_-]{0,6}|[1-9][0-9]{0,2}", fullmatch=True).filter(
        lambda s: s != "ground"
    ),
    min_size=40,
    max_size=40,
    unique=True,
)


@PROPERTY
@given(mechanisms(), _NAMES, st.integers(0, 2**32 - 1))
def test_frequencies_do_not_depend_on_names_order_or_chosen_coordinates(generated, names, seed):
    reference = np.sqrt(_squared_frequencies(generated.load().linearize()))
    renamed = generated.renamed(dict(zip(generated.data["stages"], names)))
    reordered = generated.reordered(seed)
    rng = np.random.default_rng(seed)
    coordinates = generated.coordinates
    preferred = [
        coordinates[i] for i in rng.permutation(len(coordinates))[: rng.integers(1, len(coordinates) + 1)]
    ]
    rechosen = generated.with_independent(preferred)
    for variant in (renamed, reordered, rechosen):
        frequencies = np.sqrt(_squared_frequencies(variant.load().linearize()))
        np.testing.assert_allclose(frequencies, reference, rtol=RELATIVE)


@PROPERTY
@given(mechanisms(), st.integers(0, 2**32 - 1))
def test_transfer_function_does_not_depend_on_the_independent_coordinates(generated, seed):
    rng = np.random.default_rng(seed)
    coordinates = generated.coordinates
    first = generated.with_independent(list(rng.permutation(coordinates)))
    second = generated.with_independent(list(rng.permutation(coordinates)))
    a, b = first.load().linearize(), second.load().linearize()
    w2 = _squared_frequencies(a)
    for input in a.inputs:
        for output in a.outputs:
            for u in _test_points(w2):
                ga, gb = _transfer(a, input, output, u), _transfer(b, input, output, u)
                scale = _transfer_scale(a, input, output, u)
                assert ga == pytest.approx(gb, rel=RELATIVE, abs=1e-9 * scale), (input, output, u)


def test_changing_the_independent_coordinates_changes_them():
    """The invariance above is not vacuous: the preferences do move the split."""
    changed = 0
    for seed in range(30):
        generated = random_mechanism(seed, topology="tree", modules=(3, 5))
        coordinates = generated.coordinates
        a = generated.with_independent(coordinates).load().independent
        b = generated.with_independent(coordinates[::-1]).load().independent
        changed += a != b
    assert changed >= 10


# ------------------------------------------------------------- collocation
def _collocated(generated: GeneratedMechanism, data) -> tuple[GeneratedMechanism, str]:
    assume(generated.free)
    coordinate = data.draw(st.sampled_from(generated.free))
    return generated.with_collocated(coordinate), coordinate


@PROPERTY
@given(mechanisms(), st.data())
def test_collocated_channels_have_no_nonminimum_phase_zeros(generated, data):
    from flexnet.analysis import zeros

    collocated, _ = _collocated(generated, data)
    model = collocated.load().linearize()
    result = zeros(model, "Fc", "Yc")
    assert result.classes["RNMP"] == 0 and result.classes["CNMP"] == 0, result.classes
    # in u = s² every zero is real and negative: a marginal pair ±jω
    assert np.all(result.u.real < 0)
    assert np.all(np.abs(result.u.imag) <= 1e-9 * np.abs(result.u))


@PROPERTY
@given(mechanisms(), st.data())
def test_collocated_zeros_are_the_poles_with_the_output_held(generated, data):
    from flexnet.analysis import zeros

    collocated, coordinate = _collocated(generated, data)
    assume(generated.expected_dof >= 2)
    model = collocated.load().linearize()
    result = zeros(model, "Fc", "Yc")
    held = collocated.held(coordinate).load()
    assert held.dof == model.dof - 1
    held_w2 = np.sort(_squared_frequencies(held.linearize()))
    # the held mechanism's poles: the zeros, plus the modes the channel cannot
    # see or drive (cancelled: they keep their frequency with the output held)
    cancelled = [(2 * np.pi * c["frequency_hz"]) ** 2 for c in result.cancellations]
    expected = np.sort(np.concatenate([-result.u.real, cancelled]))
    np.testing.assert_allclose(expected, held_w2, rtol=1e-6)
