"""Many configurations at once (flexnet/model/kinematics.py `stacked_static_terms`,
flexnet/model/statics.py `solve_operating_points`, flexnet/model/mechanism.py
`operating_points_at` and `linearize_many`, flexnet/model/elimination.py
`velocity_maps`): the same numbers as one configuration at a time.

The stacked terms and models are the same arithmetic on stacked arrays, so they
agree to roundoff (1e-13 relative: a few ulps of the largest entry); stacked
equilibria are accepted by the solver's own RESIDUAL_TOLERANCE, so they agree
with the one-by-one solve to that tolerance times the displacement scale."""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.errors import ModelError
from flexnet.model.elimination import velocity_maps
from flexnet.model.graph import operating_values, operating_values_many
from flexnet.model.statics import RESIDUAL_TOLERANCE, solve_operating_points, unknowns_of

from ..conftest import SR4DOF

ROUNDOFF = 1e-13
Y1O = np.linspace(0.0, 0.1, 11)  # the SR4DOF's operating points, up to 10 % of L


@pytest.fixture(scope="module")
def sr4dof():
    return flexnet.load(SR4DOF)


@pytest.fixture(scope="module")
def path(sr4dof):
    """The SR4DOF's equilibria along Y1o, one by one, each from the previous."""
    ops, previous = [], None
    for y in Y1O:
        previous = sr4dof.operating_point_at(previous, Y1o=float(y))
        ops.append(previous)
    return ops


def close(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() <= ROUNDOFF * max(1.0, np.abs(b).max())


def test_stacked_terms_equal_each_configuration(sr4dof, path):
    A = sr4dof.assembly
    Q, L = np.array([op.q for op in path]), np.array([op.multipliers for op in path])
    terms = A.stacked_static_terms(Q, L)
    for k, (q, lam) in enumerate(zip(Q, L)):
        assert close(terms.gradient[k], A.energy_gradient(q))
        assert close(terms.constraints[k], A.constraints(q))
        assert close(terms.jacobian[k], A.constraint_jacobian(q))
        assert close(terms.elastic[k], A.elastic_stiffness(q))
        assert close(terms.geometric[k], A.constraint_hessian_sum(q, lam))


def test_only_elements_that_take_many_configurations_stack(sr4dof, monkeypatch):
    from flexnet.model.elements import Beam

    beams = flexnet.load("sr4dof_beams").assembly
    assert sr4dof.assembly.stacks() and beams.stacks()  # beams start their interiors from the bank's last
    assert flexnet.load("sr4dof_3d").assembly.stacks()
    monkeypatch.setattr(Beam, "supports", Beam.supports - {"points"})
    assert not beams.stacks()


def test_stacked_equilibria_are_the_one_by_one_equilibria(sr4dof, path):
    guesses = [path[0], *path[:-1]]  # each from the previous point: one path step away
    ops = sr4dof.operating_points_at(
        np.array([unknowns_of(op) for op in guesses]), [{"Y1o": float(y)} for y in Y1O]
    )
    L = sr4dof.parameters["L"]  # the flexure length [m]: the scale of the solver's tolerance
    for op, ref in zip(ops, path):
        assert np.abs(op.q - ref.q).max() <= 10 * RESIDUAL_TOLERANCE * L
        assert op.holding_forces == pytest.approx(ref.holding_forces, rel=1e-6, abs=1e-9)
        assert op.method == "newton" and op.residual < RESIDUAL_TOLERANCE


def test_a_point_the_stack_cannot_take_is_left_to_the_one_by_one_solve(sr4dof, path):
    A = sr4dof.assembly
    z = np.array([unknowns_of(op) for op in path[:3]])
    z[1] = np.nan  # no Newton step from here
    targets = np.array([[path[k].q[A.index["1.y"]]] for k in range(3)]).reshape(3, -1)
    loads = np.zeros((3, A.n))
    out = solve_operating_points(A, targets, loads, z)
    assert out[1] is None and out[0] is not None and out[2] is not None
    # operating_points_at solves that point alone (Newton from rest, then continuation)
    ops = sr4dof.operating_points_at(z, [{"Y1o": float(y)} for y in Y1O[:3]])
    assert all(
        np.abs(op.q - ref.q).max() <= 10 * RESIDUAL_TOLERANCE * sr4dof.parameters["L"]
        for op, ref in zip(ops, path)
    )


def test_linearize_many_equals_linearize(sr4dof, path):
    models = sr4dof.linearize_many(path)
    for model, op in zip(models, path):
        ref = sr4dof.linearize(operating_point=op)
        assert close(model.M, ref.M) and close(model.K, ref.K) and close(model.C, ref.C)
        for name in ref.inputs:
            assert close(model.inputs[name], ref.inputs[name])
        for name in ref.outputs:
            assert close(model.outputs[name], ref.outputs[name])
        assert model.operating_point is op


def test_linearize_many_of_beams_is_linearize_to_the_interiors_tolerance():
    # the stacked bank solves each beam's interior again, from its own last state, to
    # the interior's increment tolerance: the tangents agree to its O(1e-10), 1e-8 here
    mech = flexnet.load("sr4dof_beams", Y1o=0.05)
    (model,) = mech.linearize_many([mech.operating_point()])
    reference = mech.linearize().K
    assert np.abs(model.K - reference).max() <= 1e-8 * np.abs(reference).max()


def test_stacked_velocity_maps_refuse_a_singular_split(sr4dof):
    G = np.zeros((2, sr4dof.assembly.n_constraints, sr4dof.assembly.n))  # G_D singular
    with pytest.raises(ModelError, match="cannot be solved for"):
        velocity_maps(sr4dof.assembly, sr4dof.elimination, G)


@pytest.mark.parametrize(
    "file, varying",
    [
        (SR4DOF, {"Y1o": Y1O}),  # a prescribed displacement Y1o*L
        (
            "leaf_guide",
            {"Fx": np.linspace(-10.0, 10.0, 5), "stroke": np.linspace(0.0, 0.05, 5)},
        ),  # a load too
        ("leaf_guide", {"L": np.linspace(0.045, 0.055, 3)}),  # a parameter other fields use
    ],
)
def test_operating_values_many_equal_one_at_a_time(file, varying):
    mech = flexnet.load(file)
    targets, loads = operating_values_many(mech.spec, mech.overrides, varying, mech.data.file)
    count = len(next(iter(varying.values())))
    for k in range(count):
        t, channels = operating_values(
            mech.spec, {k2: float(v[k]) for k2, v in varying.items()}, mech.data.file
        )
        assert np.array_equal(targets[k], t)
        for (unit, forces), ch in zip(loads, channels):
            assert np.array_equal(unit.direction * forces[k], ch.direction) and unit.stage == ch.stage
