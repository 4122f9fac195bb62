"""Derivatives of the operating point and of the linear model with respect to
a file parameter p.

The equilibrium R(z; p) = 0 over the unknowns z = [q, λ, F]
(:mod:`flexnet.model.statics`) defines z*(p); by the implicit-function theorem

    dz*/dp = −(∂R/∂z)⁻¹ ∂R/∂p,

with ∂R/∂z the analytic Newton Jacobian at z*.  The linear model X = (M, K, Q, c)
depends on p directly (masses, stiffnesses, geometry) and through z*; its total
derivative is the derivative along the equilibrium's tangent,

    dX/dp = d/dt X(z* + t dz*/dp; p + t) at t = 0.

No equilibrium is solved again.  The two derivatives at a fixed state, ∂R/∂p and
the tangent derivative of X, are those of the mechanism rebuilt from its file at
p ± h and p ± h/2 (its elements' own forces and matrices), combined by
Richardson's extrapolation of central differences,

    D(h) = (f(p + h) − f(p − h)) / 2h,   f' = (4 D(h/2) − D(h)) / 3 + O(h⁴),

which is exact for terms up to quartic in p (masses, loads, prescribed values
and moduli enter linearly, a leaf's EI through T³) and otherwise leaves
(h/p)⁴ ≈ 1e-12 with the step h = :data:`RELATIVE_STEP`·|p|; the roundoff left is
ε/(h/p) ≈ 1e-13 relative (docs/theory.md, section 17, measures the result
against central differences of the whole solve).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from flexnet.errors import ModelError
from flexnet.model.linear import LinearModel
from flexnet.model.statics import Affine, OperatingPoint, load_vector, static_problem, unknowns_of

__all__ = [
    "ModelDerivative",
    "Tangent",
    "equilibrium_tangent",
    "model_derivative",
    "parameter_step",
    "RELATIVE_STEP",
    "ZERO_STEP",
    "CONDITION_LIMIT",
]

#: Step of the fixed-state differences relative to |p|: (h/p)⁴ = 1e-12 of
#: truncation against ε/(h/p) ≈ 2e-13 of roundoff.
RELATIVE_STEP = 1e-3
#: Step [SI] for a parameter whose value is 0: in flexnet's files those are
#: fractional deviations and operating fractions (dimensionless, of order 0.01)
#: and offsets in metres of order 1e-3, for which 1e-5 is the relative step above.
ZERO_STEP = 1e-5
#: Condition number of the equilibrium's Jacobian above which dz*/dp is
#: reported as ill-conditioned (it loses log10(cond) of the 16 digits).
CONDITION_LIMIT = 1e10


def parameter_step(value: float) -> float:
    """The step h of the fixed-state differences for a parameter at ``value`` [SI]."""
    return RELATIVE_STEP * abs(value) if value != 0 else ZERO_STEP


@dataclass
class ModelDerivative:
    """The derivative of a linear model with respect to one file parameter.

    Attributes
    ----------
    parameter, value, step
        The parameter, its value and the step h used [SI].
    dz
        dz*/dp of the equilibrium's unknowns z = [q, λ, F] (per SI unit of p).
    M, K
        dM/dp, dK/dp over the model's independent coordinates.
    inputs, outputs
        dQ/dp and dc/dp by channel name.
    condition
        Condition number of the equilibrium's Jacobian ∂R/∂z, rows and columns
        scaled to unit largest entry.
    notes
        Ill-conditioning and other remarks.
    """

    parameter: str
    value: float
    step: float
    dz: np.ndarray
    M: np.ndarray
    K: np.ndarray
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    condition: float
    notes: list[str]


def _richardson(f_plus_h, f_minus_h, f_plus_half, f_minus_half, h: float):
    """(4 D(h/2) − D(h)) / 3 of central differences D (arrays or dicts of arrays)."""
    if isinstance(f_plus_h, dict):
        return {
            k: _richardson(f_plus_h[k], f_minus_h[k], f_plus_half[k], f_minus_half[k], h) for k in f_plus_h
        }
    wide = (np.asarray(f_plus_h) - np.asarray(f_minus_h)) / (2 * h)
    narrow = (np.asarray(f_plus_half) - np.asarray(f_minus_half)) / h
    return (4 * narrow - wide) / 3


def equilibrium_system(mech, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, ∂R/∂z) of ``mech``'s equilibrium at the unknowns z = [q, λ, F], with its
    file's prescribed values and loads (:func:`flexnet.model.statics.static_problem`
    at load factor 1)."""
    assembly = mech.assembly
    data = assembly.data
    targets = np.array([p.value for p in data.prescribed], float)
    loads = load_vector(assembly, data.loads)
    problem = static_problem(assembly, data.prescribed, Affine.scaled(targets), Affine.scaled(loads))
    return problem.fun(z, 1.0)


def _state(op: OperatingPoint, z: np.ndarray) -> OperatingPoint:
    """``op`` with its unknowns replaced by z (for linearizing at a nearby state)."""
    n, m = op.q.size, op.multipliers.size
    held = dict(zip(op.holding_forces, map(float, z[n + m :])))
    return dataclasses.replace(op, q=z[:n].copy(), multipliers=z[n : n + m].copy(), holding_forces=held)


def _same_structure(mech, other, parameter: str) -> None:
    if other.coordinates != mech.coordinates or other.independent != mech.independent:
        raise ModelError(
            f"parameter `{parameter}` changes the mechanism's coordinates or their independent set: "
            "a derivative needs the same model on both sides of its value",
            file=mech.data.file,
        )


def _solve_tangent(J, rhs: np.ndarray) -> tuple[np.ndarray, float]:
    """x = J⁻¹ rhs and the condition number of J with its rows and columns scaled to
    unit largest entry (forces, lengths and angles are on different scales: the
    unscaled number measures the units, not the problem; dense below 2000 rows)."""
    if sparse.issparse(J):
        x = spsolve(sparse.csc_matrix(J), rhs)
        dense = J.toarray() if J.shape[0] <= 2000 else None
    else:
        x, dense = np.linalg.solve(J, rhs), J
    if dense is None:
        return np.asarray(x, float), float("nan")
    rows = np.abs(dense).max(axis=1, keepdims=True)
    scaled = dense / np.where(rows > 0, rows, 1.0)
    cols = np.abs(scaled).max(axis=0, keepdims=True)
    scaled = scaled / np.where(cols > 0, cols, 1.0)
    return np.asarray(x, float), float(np.linalg.cond(scaled))


def _linear_terms(model: LinearModel, inputs, outputs) -> dict:
    return {
        "M": model.M,
        "K": model.K,
        "inputs": {n: model.inputs[n] for n in inputs},
        "outputs": {n: model.outputs[n] for n in outputs},
    }


@dataclass
class Tangent:
    """The equilibrium's tangent for one parameter: dz*/dp and the mechanism rebuilt
    at p ± h, p ± h/2, along which any quantity of the state is differentiated
    (:meth:`derivative`)."""

    parameter: str
    value: float
    step: float
    operating_point: OperatingPoint
    dz: np.ndarray
    rebuilt: list
    condition: float
    notes: list[str]

    def derivative(self, quantity):
        """d/dp of ``quantity(mechanism, operating point)`` (an array or a dict of
        arrays) along the tangent: Richardson's extrapolation over the rebuilt
        mechanisms at the states z* + δ dz*/dp."""
        h, op = self.step, self.operating_point
        z = unknowns_of(op)
        offsets = (h, -h, h / 2, -h / 2)
        values = [quantity(m, _state(op, z + d * self.dz)) for m, d in zip(self.rebuilt, offsets)]
        return _richardson(*values, h)


def equilibrium_tangent(mech, parameter: str) -> Tangent:
    """dz*/dp = −(∂R/∂z)⁻¹ ∂R/∂p at ``mech``'s operating point (module docstring).

    Raises
    ------
    ModelError
        If ``parameter`` is not a parameter of the file, or changes the model's
        coordinates (their number or the independent set).
    """
    if parameter not in mech.parameters:
        raise ModelError(
            f"no parameter `{parameter}` (parameters: {', '.join(mech.parameters)})", file=mech.data.file
        )
    op = mech.operating_point()
    value = float(mech.parameters[parameter])
    h = parameter_step(value)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the files' own warnings were given at load
        rebuilt = [mech.with_parameters(**{parameter: value + d}) for d in (h, -h, h / 2, -h / 2)]
    for other in rebuilt:
        _same_structure(mech, other, parameter)
    z = unknowns_of(op)
    dR = _richardson(*(equilibrium_system(m, z)[0] for m in rebuilt), h)
    dz, condition = _solve_tangent(equilibrium_system(mech, z)[1], -dR)
    notes = []
    if not condition < CONDITION_LIMIT:
        notes.append(
            f"the equilibrium's Jacobian is ill-conditioned (cond {condition:.2g}): "
            f"d/d{parameter} through the operating point may have lost {np.log10(condition):.0f} digits"
        )
    return Tangent(parameter, value, h, op, dz, rebuilt, condition, notes)


def model_derivative(mech, parameter: str, model: LinearModel | None = None) -> ModelDerivative:
    """d(M, K, Q, c)/dp of ``mech``'s linear model about its operating point, p the
    file parameter ``parameter`` (module docstring); derivatives per SI unit of p.

    Raises
    ------
    ModelError
        As :func:`equilibrium_tangent`.
    """
    tangent = equilibrium_tangent(mech, parameter)
    model = model or mech.linearize()
    d = tangent.derivative(
        lambda m, state: _linear_terms(m.linearize(operating_point=state), model.inputs, model.outputs)
    )
    return ModelDerivative(
        parameter=parameter,
        value=tangent.value,
        step=tangent.step,
        dz=tangent.dz,
        M=0.5 * (d["M"] + d["M"].T),
        K=0.5 * (d["K"] + d["K"].T),
        inputs=d["inputs"],
        outputs=d["outputs"],
        condition=tangent.condition,
        notes=tangent.notes,
    )
