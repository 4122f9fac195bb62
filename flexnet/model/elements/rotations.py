"""Finite rotations in space: the rotation vector ψ and R = exp(ψ̂).

A stage's finite rotation in a three-dimensional file is its rotation vector
ψ [rad]: R(ψ) = exp(ψ̂) turns the stage by |ψ| about ψ/|ψ|, both in global
axes.  Rodrigues' formula, with every coefficient an even function of θ = |ψ|,

    R = cos θ · I + (sin θ/θ) ψ̂ + ((1 - cos θ)/θ²) ψ ψᵀ,

is evaluated from its power series in s = θ² = ψ·ψ (:data:`SERIES_TERMS`
terms: exact to roundoff up to θ = π), so it has no singularity at rest and
carries jets (:mod:`flexnet.model.elements.jets`) for exact derivatives.

A small rotation w about the global axes on top of R is exp(ŵ)R; to second
order in w the increment between two rotations R and R* near each other is

    w = vee(skew(R R*ᵀ)),   skew(Q) = (Q - Qᵀ)/2,

exact in its first and second derivatives at R = R* (the symmetric ŵ²/2 of
exp(ŵ) drops out of the skew part), which is all a tangent needs.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from scipy.spatial.transform import Rotation

from flexnet.model.elements.jets import Jet

__all__ = [
    "rotation_matrix",
    "rotation_jets",
    "increment_jets",
    "rotation_derivatives",
    "LEVI_CIVITA",
    "turn",
    "increment",
    "SERIES_TERMS",
    "skew_matrix",
    "left_jacobian",
]

#: Terms of the power series of Rodrigues' coefficients in s = θ²: the first
#: term left out is below 10⁻¹⁸ of the leading one for θ ≤ π.
SERIES_TERMS = 22


def _coefficients(s: np.ndarray):
    """(cos θ, sin θ/θ, (1 - cos θ)/θ²) with their first and second derivatives in s."""
    return tuple(_series_with_derivatives(s, offset) for offset in (0, 1, 2))


def _series_coefficients(offset: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """cₖ = (-1)ᵏ/(2k + offset)! and those of the first two derivatives in s."""
    c = np.array([(-1.0) ** k / math.factorial(2 * k + offset) for k in range(SERIES_TERMS)])
    k = np.arange(SERIES_TERMS)
    return c, (k * c)[1:], (k * (k - 1) * c)[2:]


#: The series' coefficients by offset (made once: building them cost more than the sums).
_SERIES = {offset: _series_coefficients(offset) for offset in range(4)}


#: Relative size, against the leading term, of the first term a sum leaves out.
SERIES_CUTOFF = 1e-18


def _enough(c: np.ndarray) -> list[float]:
    """s_K below which the first K terms of Σ cₖ sᵏ suffice (|c_K| s^K ≤
    :data:`SERIES_CUTOFF` |c₀|), K = 1, 2, …: ascending."""
    return [(SERIES_CUTOFF * abs(c[0]) / abs(c[k])) ** (1.0 / k) for k in range(1, c.size)]


#: The series' coefficients by offset, each with its :func:`_enough` table.
_SERIES_TERMS = {
    offset: tuple((list(map(float, c)), _enough(c)) for c in series) for offset, series in _SERIES.items()
}


def _horner(s, c: list[float], enough: list[float], s_max: float):
    """Σₖ cₖ sᵏ by Horner's rule over the terms that matter up to s_max: the series
    alternate with terms falling in size for s ≤ π², so the sum stops before the
    first term below :data:`SERIES_CUTOFF` of the leading one (small rotations
    need a handful of the :data:`SERIES_TERMS`)."""
    terms = bisect.bisect_left(enough, s_max) + 1
    out = c[terms - 1]
    for coefficient in c[terms - 2 :: -1]:
        out = out * s + coefficient
    return out


def _series_with_derivatives(s, offset: int):
    """f(s) = Σₖ cₖ sᵏ, cₖ = (-1)ᵏ/(2k + offset)!, and f', f'' by Horner's rule
    (s an array, or a float for a float)."""
    s_max = abs(s) if isinstance(s, float) else float(np.max(np.abs(s), initial=0.0))
    return tuple(_horner(s, c, enough, s_max) for c, enough in _SERIES_TERMS[offset])


def rotation_matrix(psi: np.ndarray) -> np.ndarray:
    """R(ψ) for rotation vectors ψ (..., 3) [rad], shape (..., 3, 3)."""
    psi = np.asarray(psi, float)
    return Rotation.from_rotvec(psi.reshape(-1, 3)).as_matrix().reshape(psi.shape + (3,))


def turn(w: np.ndarray, R: np.ndarray) -> np.ndarray:
    """exp(ŵ) R: the rotations R (E, 3, 3) turned further by the rotation vectors w (E, 3) [rad]."""
    return rotation_matrix(w) @ R


def increment(R: np.ndarray, base: np.ndarray) -> np.ndarray:
    """w = vee(skew(R baseᵀ)) (..., 3) [rad] of rotations R and ``base`` (..., 3, 3):
    the small rotation that takes ``base`` to R, to first order."""
    Q = R @ np.swapaxes(base, -1, -2)
    return 0.5 * np.stack(
        [Q[..., 2, 1] - Q[..., 1, 2], Q[..., 0, 2] - Q[..., 2, 0], Q[..., 1, 0] - Q[..., 0, 1]], axis=-1
    )


def left_jacobian(psi: np.ndarray) -> np.ndarray:
    """T(ψ) (3 × 3, or ... × 3 × 3 for rotation vectors ψ (..., 3)) with ω = T(ψ) ψ̇
    the angular velocity, global axes, of R(ψ):

        T = I + ((1 - cos θ)/θ²) ψ̂ + ((θ - sin θ)/θ³) ψ̂²   (θ = |ψ|).

    Also the map from a change δψ of the rotation vector to the small global
    rotation δw it makes: δw = T δψ."""
    psi = np.asarray(psi, float)
    hat = skew_matrix(psi)
    if psi.ndim == 1:
        s = float(psi @ psi)
        vers, third = _series_with_derivatives(s, 2)[0], _series_with_derivatives(s, 3)[0]
        return np.eye(3) + vers * hat + third * hat @ hat
    s = np.einsum("...i,...i->...", psi, psi)
    vers, third = _series_with_derivatives(s, 2)[0], _series_with_derivatives(s, 3)[0]
    return np.eye(3) + vers[..., None, None] * hat + third[..., None, None] * hat @ hat


def skew_matrix(v: np.ndarray) -> np.ndarray:
    """v̂ (..., 3, 3): v̂ a = v × a."""
    out = np.zeros(v.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def rotation_jets(psi: list[Jet]) -> list[list[Jet]]:
    """R(ψ) as a 3 × 3 nested list of jets, for a rotation vector of jets:
    R_ij = cos θ δᵢⱼ + (sin θ/θ) ψ̂ᵢⱼ + ((1 - cos θ)/θ²) ψᵢψⱼ."""
    s = psi[0] * psi[0] + psi[1] * psi[1] + psi[2] * psi[2]
    cos_t, sinc_t, vers_t = (s.apply(*c) for c in _coefficients(s.value))
    hat = [[None, -psi[2], psi[1]], [psi[2], None, -psi[0]], [-psi[1], psi[0], None]]
    R = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            entry = vers_t * (psi[i] * psi[j])
            R[i][j] = entry + cos_t if i == j else entry + sinc_t * hat[i][j]
    return R


def increment_jets(R: list[list[Jet]], base: np.ndarray) -> list[Jet]:
    """w = vee(skew(R R*ᵀ)) for jets R and the rotations ``base`` R* (B, 3, 3): the
    small global rotation from R* to R, exact to second order at R = R*."""
    Q = [[sum((R[i][k] * base[:, j, k] for k in range(3)), 0.0) for j in range(3)] for i in range(3)]
    return [0.5 * (Q[2][1] - Q[1][2]), 0.5 * (Q[0][2] - Q[2][0]), 0.5 * (Q[1][0] - Q[0][1])]


#: εᵢⱼₖ = (i - j)(j - k)(k - i)/2 for indices 0, 1, 2.
LEVI_CIVITA = np.array(
    [[[(i - j) * (j - k) * (k - i) / 2 for k in range(3)] for j in range(3)] for i in range(3)]
)


def rotation_derivatives(psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The left Jacobian T(ψ) of rotation vectors ψ (:func:`left_jacobian`:
    ∂R/∂ψₐ = (T eₐ)^ R) and its derivatives over ψ, batched.

    Parameters
    ----------
    psi : (B, 3)
        Rotation vectors [rad].

    Returns
    -------
    T : (B, 3, 3)
        T = I + β ψ̂ + γ ψ̂², β = (1 - cos θ)/θ², γ = (θ - sin θ)/θ³ (series in s = θ²).
    D : (B, 3, 3, 3)
        Dᵢₐ_b = ∂Tᵢₐ/∂ψ_b [1/rad]:
        ∂T/∂ψ_b = β ê_b + γ (ê_b ψ̂ + ψ̂ ê_b) + 2ψ_b (β'(s) ψ̂ + γ'(s) ψ̂²).

    Notes
    -----
    With them the second derivatives of a turned vector r = R(ψ)a and of the
    increment w = vee(skew(R R*ᵀ)) at R* = R are, symmetrized in (a, b),
    ∂²r/∂ψₐ∂ψ_b = (D eₐ_b) × r + (T eₐ) × ((T e_b) × r) and ∂²w/∂ψₐ∂ψ_b = Dᵢₐ_b
    (the antisymmetric ½(T eₐ) × (T e_b) of vee(skew(∂²R R*ᵀ)) drops out).
    """
    psi = np.asarray(psi, float)
    s = np.einsum("bi,bi->b", psi, psi)
    (beta, d_beta, _), (gamma, d_gamma, _) = (_series_with_derivatives(s, offset) for offset in (2, 3))
    hat = skew_matrix(psi)
    square = hat @ hat
    T = np.eye(3) + beta[:, None, None] * hat + gamma[:, None, None] * square
    # (ê_b)ᵢₐ = -εᵢₐ_b
    D = -beta[:, None, None, None] * LEVI_CIVITA
    D -= gamma[:, None, None, None] * (
        np.einsum("ikb,nka->niab", LEVI_CIVITA, hat) + np.einsum("nik,kab->niab", hat, LEVI_CIVITA)
    )
    D += (
        2
        * (d_beta[:, None, None] * hat + d_gamma[:, None, None] * square)[:, :, :, None]
        * psi[:, None, None, :]
    )
    return T, D
