"""Exact sensitivities of a channel to file parameters: natural frequencies, zeros,
the discriminant D and the Freudenberg–Looze band.

Each rests on the derivative of the linear model (dM, dK, dQ, dc per parameter,
through the operating point: :func:`flexnet.model.derivatives.model_derivative`)
and on first-order perturbation theory, never on differences of eigenvalues:

- a simple mode (ΦᵀMΦ = I):  dλᵢ = φᵢᵀ (dK − λᵢ dM) φᵢ,  λ = ω²,  df = dλ / (4π ω);
- a repeated eigenvalue (modes within :data:`REPEATED_TOLERANCE`): the
  eigenvalues of the cluster's k × k matrix Φ_cᵀ (dK − λ dM) Φ_c, which are the
  one-sided derivatives of the k branches for increasing p (ascending, as the
  modes are); their mean is the smooth derivative of the cluster's mean λ;
- mode shapes (simple modes), by the modal expansion, exact in a finite model:
  dφᵢ = Σⱼ≠ᵢ φⱼ φⱼᵀ(dK − λᵢ dM)φᵢ / (λᵢ − λⱼ) − ½ (φᵢᵀ dM φᵢ) φᵢ,
  and the residues rᵢ = (c φᵢ)(φᵢᵀ Q) by the product rule;
- a zero u₀ of G(u) = c (K + u M)⁻¹ Q (u = s²), by the implicit-function theorem
  on G(u₀; p) = 0:  du₀ = −∂G/∂p / ∂G/∂u with, for X = (K + u₀M)⁻¹Q and
  Yᵀ = c (K + u₀M)⁻¹,  ∂G/∂p = dc X + Yᵀ dQ − Yᵀ (dK + u₀ dM) X,  ∂G/∂u = −Yᵀ M X;
  then ds = du / 2s;
- D (4-mode channels, in the scaled form flexnet reports,
  :func:`flexnet.analysis.classes.discriminant_batch`) by a complex step through
  its polynomial in the scaled residues and poles, exact to roundoff;
- the band f₁ = min over right-half-plane zeros of ω₁(z)/2π,
  ω₁ = −x cot Θ* + √(x² cot² Θ* + x² + y²) (:mod:`flexnet.analysis.limits`), by
  the chain rule through the zero that sets it.

Units: derivatives per SI unit of each parameter (per 1 for a fraction);
frequencies and zeros in Hz.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexnet.analysis.channel_zeros import CLUSTER_TOLERANCE, ChannelZeros, _clusters, zeros
from flexnet.analysis.classes import discriminant_terms
from flexnet.analysis.limits import DEFAULT_EPSILON, _theta_star
from flexnet.analysis.modal import Modes, modes
from flexnet.model.derivatives import ModelDerivative, model_derivative
from flexnet.model.linear import LinearModel

__all__ = [
    "ChannelSensitivity",
    "ModalDerivative",
    "channel_sensitivity",
    "modal_derivative",
    "zero_derivatives",
    "REPEATED_TOLERANCE",
    "POLE_TOLERANCE",
    "DOUBLE_ZERO",
]

#: Relative gap of eigenvalues below which modes are one repeated eigenvalue:
#: the zeros' own clustering (:data:`flexnet.analysis.channel_zeros.CLUSTER_TOLERANCE`),
#: so that the modes a channel merges are the modes whose derivatives are shared.
REPEATED_TOLERANCE = CLUSTER_TOLERANCE
#: A zero within this relative distance of a pole (|u₀ + ωᵢ²| ≤ tol·ωᵢ²) sits on it:
#: K + u₀M is singular to roundoff there (a cancellation; the zeros flexnet lists
#: have those removed) and the zero has no derivative of its own.
POLE_TOLERANCE = 1e-12
#: |∂G/∂u| below this fraction of ‖Y‖‖M‖‖X‖ marks a double zero (∂G/∂u = 0 there:
#: its two branches move as √p, and neither has a derivative).
DOUBLE_ZERO = 1e-12


@dataclass
class ModalDerivative:
    """The derivatives of the modes for one parameter.

    Attributes
    ----------
    eigenvalues
        dλᵢ/dp [rad²/s² per unit of p] (λ = ω²), ascending modes.
    shapes
        dφᵢ/dp (columns, mass-normalized shapes), or None when modes repeat.
    repeated
        Groups (0-based) of modes sharing one eigenvalue.
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray | None
    repeated: list[list[int]]


def modal_derivative(m: Modes, d: ModelDerivative) -> ModalDerivative:
    """dλ and dφ of the modes ``m`` for the model derivative ``d`` (module docstring)."""
    phi, w2 = m.shapes, m.omega**2
    groups = _clusters(w2)
    dlam = np.zeros(w2.size)
    for g in groups:
        lam = float(w2[g].mean())
        A = phi[:, g].T @ (d.K - lam * d.M) @ phi[:, g]
        dlam[g] = np.linalg.eigvalsh(0.5 * (A + A.T)) if len(g) > 1 else A[0, 0]
    repeated = [g for g in groups if len(g) > 1]
    if repeated:
        return ModalDerivative(dlam, None, repeated)
    F = phi.T @ d.K @ phi - (phi.T @ d.M @ phi) * w2[None, :]  # F[j, i] = φⱼᵀ(dK − λᵢ dM)φᵢ
    gap = w2[None, :] - w2[:, None]  # λᵢ − λⱼ
    np.fill_diagonal(gap, 1.0)
    coeff = F / gap
    np.fill_diagonal(coeff, -0.5 * np.diag(phi.T @ d.M @ phi))
    return ModalDerivative(dlam, phi @ coeff, [])


def residue_derivative(m: Modes, dm: ModalDerivative, d: ModelDerivative, Q, c, input: str, output: str):
    """d rᵢ/dp of the residues rᵢ = (c φᵢ)(φᵢᵀ Q) [m/(N s²) per unit of p], or None
    when modes repeat (their residues are not defined one by one)."""
    if dm.shapes is None:
        return None
    phi, dphi = m.shapes, dm.shapes
    obs, ctrl = c @ phi, phi.T @ Q
    d_obs = d.outputs[output] @ phi + c @ dphi
    d_ctrl = dphi.T @ Q + phi.T @ d.inputs[input]
    return d_obs * ctrl + obs * d_ctrl


def zero_derivatives(
    model: LinearModel, d: ModelDerivative, u: np.ndarray, w2: np.ndarray, input: str, output: str
) -> np.ndarray:
    """du₀/dp of the zeros u [rad²/s²] of the channel (module docstring), ω² [rad²/s²]
    the model's eigenvalues; NaN where a zero sits on a pole (a cancellation) or is
    double (∂G/∂u = 0)."""
    Q, c = model.input_vector(input), model.output_row(output)
    dQ, dc = d.inputs[input], d.outputs[output]
    out = np.full(u.size, np.nan, complex)
    for k, u0 in enumerate(u):
        if np.any(np.abs(u0 + w2) <= POLE_TOLERANCE * np.abs(w2)):
            continue
        A = model.K + u0 * model.M
        X, Y = np.linalg.solve(A, Q), np.linalg.solve(A.T, c)
        dG_dp = dc @ X + Y @ dQ - Y @ (d.K + u0 * d.M) @ X
        dG_du = -(Y @ model.M @ X)
        if abs(dG_du) > DOUBLE_ZERO * np.linalg.norm(Y) * np.linalg.norm(model.M, 2) * np.linalg.norm(X):
            out[k] = -dG_dp / dG_du
    return out


def _scaled_discriminant(r: np.ndarray, w2: np.ndarray) -> complex:
    """D in the scaled form of :func:`~flexnet.analysis.classes.discriminant_batch`, by
    plain arithmetic on possibly complex r, w2 (the scales are the entries of largest
    real part, so that a complex step passes through them)."""
    k, j = int(np.argmax(np.abs(r.real))), int(np.argmax(w2.real))
    beta = r[k] if r[k].real > 0 else -r[k]
    return complex(discriminant_terms((r / beta)[None], (w2 / w2[j])[None]).sum())


def discriminant_derivative(r: np.ndarray, w2: np.ndarray, dr: np.ndarray, dw2: np.ndarray) -> float:
    """dD/dp by a complex step of size 1e-30 (no subtraction, so no cancellation)."""
    h = 1e-30
    return float(_scaled_discriminant(r + 1j * h * dr, w2 + 1j * h * dw2).imag / h)


def band_derivative(s: np.ndarray, ds: np.ndarray, peak: float, epsilon: float) -> tuple[float, float] | None:
    """(f₁ [Hz], df₁/dp [Hz per unit of p]) of the Freudenberg–Looze band set by the
    right-half-plane zeros s [rad/s] (upper half plane) with derivatives ds; None
    without such zeros."""
    if s.size == 0:
        return None
    cot = 1.0 / np.tan(_theta_star(peak, epsilon))
    x, y = np.abs(s.real), s.imag
    R = np.sqrt(x**2 * cot**2 + x**2 + y**2)
    omega = -x * cot + R
    k = int(np.argmin(omega))
    dx, dy = np.sign(s[k].real) * ds[k].real, ds[k].imag
    d_omega = (-cot + x[k] * (cot**2 + 1) / R[k]) * dx + y[k] / R[k] * dy
    return float(omega[k] / (2 * np.pi)), float(d_omega / (2 * np.pi))


@dataclass
class ChannelSensitivity:
    """Sensitivities of one channel to file parameters.

    Attributes
    ----------
    input, output, parameters, values
        The channel, the parameters (in the order given) and their values [SI].
    frequencies_hz, d_frequencies_hz
        Natural frequencies [Hz] and df/dp (modes × parameters) [Hz per unit of p].
    zeros_hz, d_zeros_hz
        The channel's zeros s/2π [Hz] and their derivatives (zeros × parameters,
        complex) [Hz per unit of p]; NaN for a zero without one (a double zero).
    discriminant, d_discriminant
        D (scaled, 4-mode channels) and dD/dp per parameter, or None.
    band_hz, d_band_hz, peak, epsilon
        With a peak MS: the largest band [Hz] it allows and df₁/dp, or None.
    residues, d_residues
        Modal residues [m/(N s²)] and their derivatives (modes × parameters), or
        None where modes repeat.
    repeated
        Groups of repeated modes (1-based) whose frequency derivatives are the
        cluster's one-sided branch derivatives.
    derivatives
        The model derivatives (:class:`~flexnet.model.derivatives.ModelDerivative`).
    notes
        Remarks (repeated modes, ill-conditioning).
    """

    input: str
    output: str
    parameters: list[str]
    values: list[float]
    frequencies_hz: np.ndarray
    d_frequencies_hz: np.ndarray
    zeros_hz: np.ndarray
    d_zeros_hz: np.ndarray
    discriminant: float | None
    d_discriminant: np.ndarray | None
    band_hz: float | None
    d_band_hz: np.ndarray | None
    peak: float | None
    epsilon: float
    residues: np.ndarray
    d_residues: np.ndarray | None
    repeated: list[list[int]]
    derivatives: list[ModelDerivative] = field(repr=False, default_factory=list)
    notes: list[str] = field(default_factory=list)


def _zero_rows(z: ChannelZeros, du: np.ndarray) -> np.ndarray:
    """ds/2π [Hz] for each zero s of ``z.zeros`` (±√u, matched to its u by s² = u)."""
    out = np.full(z.zeros.size, np.nan, complex)
    for k, s in enumerate(z.zeros):
        i = int(np.argmin(np.abs(z.u - s * s))) if z.u.size else -1
        if i >= 0 and s != 0:
            out[k] = du[i] / (2 * s) / (2 * np.pi)
    return out


def _repeated_note(groups: list[list[int]], f: np.ndarray) -> str:
    listed = "; ".join(f"modes {'/'.join(str(i + 1) for i in g)} at {f[g[0]]:.6g} Hz" for g in groups)
    return (
        f"repeated eigenvalues ({listed}): their derivatives are the one-sided derivatives of "
        "the branches for increasing parameter (their mean is smooth); residues and D have none"
    )


def channel_sensitivity(
    mech,
    input: str,
    output: str,
    wrt: list[str],
    peak: float | None = None,
    epsilon: float = DEFAULT_EPSILON,
) -> ChannelSensitivity:
    """The sensitivities of the channel ``input`` → ``output`` of ``mech`` about its
    operating point to the file parameters ``wrt`` (module docstring).

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.analysis.sensitivity import channel_sensitivity
    >>> s = channel_sensitivity(flexnet.load("mechanisms/sr4dof.yaml"), "P", "X1", ["m_secondary"])
    >>> s.d_frequencies_hz.shape
    (4, 1)
    """
    model = mech.linearize()
    m = modes(model)
    z = zeros(model, input, output)
    Q, c = model.input_vector(input), model.output_row(output)
    derivs = [model_derivative(mech, p, model) for p in wrt]
    modal = [modal_derivative(m, d) for d in derivs]
    dlam = np.column_stack([dm.eigenvalues for dm in modal])
    safe_omega = np.where(m.omega > 0, m.omega, np.nan)
    d_freq = dlam / (4 * np.pi * safe_omega[:, None])
    d_res = [residue_derivative(m, dm, d, Q, c, input, output) for dm, d in zip(modal, derivs)]
    d_res_matrix = None if any(r is None for r in d_res) else np.column_stack(d_res)
    du = [zero_derivatives(model, d, z.u, m.omega**2, input, output) for d in derivs]
    d_zeros = (
        np.column_stack([_zero_rows(z, x) for x in du]) if z.zeros.size else np.zeros((0, len(wrt)), complex)
    )
    residues = (c @ m.shapes) * (m.shapes.T @ Q)
    dD = None
    if z.discriminant is not None and d_res_matrix is not None:
        dD = np.array(
            [
                discriminant_derivative(residues, m.omega**2, d_res_matrix[:, k], dlam[:, k])
                for k in range(len(wrt))
            ]
        )
    band, d_band = _band(z, d_zeros, peak, epsilon)
    notes = [note for d in derivs for note in d.notes]
    repeated = modal[0].repeated if modal else []
    if repeated:
        notes.append(_repeated_note(repeated, m.frequencies_hz))
    return ChannelSensitivity(
        input=input,
        output=output,
        parameters=list(wrt),
        values=[d.value for d in derivs],
        frequencies_hz=m.frequencies_hz,
        d_frequencies_hz=d_freq,
        zeros_hz=z.zeros_hz,
        d_zeros_hz=d_zeros,
        discriminant=z.discriminant,
        d_discriminant=dD,
        band_hz=band,
        d_band_hz=d_band,
        peak=peak,
        epsilon=epsilon,
        residues=residues,
        d_residues=d_res_matrix,
        repeated=[[i + 1 for i in g] for g in repeated],
        derivatives=derivs,
        notes=notes,
    )


def _band(z: ChannelZeros, d_zeros_hz: np.ndarray, peak: float | None, epsilon: float):
    """The band and its derivative per parameter from the right-half-plane zeros in
    the upper half plane (Θ is even in y), or (None, None)."""
    if peak is None:
        return None, None
    s = z.zeros
    labels = _labels_of_s(z)
    rhp = np.array([lab in ("RMP/RNMP", "quartet") for lab in labels], bool) & (s.real > 0) & (s.imag >= 0)
    if not rhp.any():
        return None, None
    found = [
        band_derivative(s[rhp], 2 * np.pi * d_zeros_hz[rhp, k], peak, epsilon)
        for k in range(d_zeros_hz.shape[1])
    ]
    return found[0][0], np.array([f[1] for f in found])


def _labels_of_s(z: ChannelZeros) -> list[str]:
    """The class label of each zero s (that of its u = s²)."""
    return [z.labels[int(np.argmin(np.abs(z.u - s * s)))] for s in z.zeros]
