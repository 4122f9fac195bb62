"""What right-half-plane zeros cost a feedback loop: the Freudenberg–Looze
(Poisson integral) bound on the sensitivity peak.

For a stable plant with a zero z = x + jy in the open right half plane, any
stabilizing controller gives a sensitivity S whose logarithm obeys the
Poisson integral

    ∫₀^∞ ln|S(jω)| W(z, ω) dω = π ln|B⁻¹(z)| ≥ 0,
    W(z, ω) = x / (x² + (ω − y)²) + x / (x² + (ω + y)²),

(B: the Blaschke product of the open-loop RHP poles, here none) with
∫₀^∞ W dω = π.  If |S| ≤ ε < 1 over the band [0, ω₁], splitting the
integral there gives (Freudenberg & Looze, IEEE TAC 30, 1985)

    ‖S‖∞ ≥ ε^(−Θ/(π − Θ)),    Θ(z, ω₁) = ∫₀^ω₁ W dω
                                      = arctan((ω₁ − y)/x) + arctan((ω₁ + y)/x),

and the bound is the largest over the RHP zeros (1 when there are none).
The same bound holds for σ̄(S) of a square MIMO loop at a transmission zero
(the integral holds along the zero's output direction).

Inverting it: the bound equals a given peak MS when Θ = Θ* = π ln MS /
(ln MS + ln(1/ε)), and Θ(z, ω₁) = Θ* has the closed form (tan of the sum of
the arctangents)

    ω₁ = −x cot Θ* + √(x² cot² Θ* + |z|²),

so the largest band a peak MS allows is the smallest such ω₁ over the zeros.

Frequencies: zeros s in rad/s internally; bands are given and returned in Hz
(ω₁ = 2π f₁).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexnet.errors import ModelError

__all__ = [
    "theta",
    "poisson_weight",
    "sensitivity_peak_min",
    "max_band_hz",
    "max_band_batch",
    "rhp_zeros_from_u",
    "Limits",
    "channel_limits",
    "DEFAULT_EPSILON",
]

#: Default sensitivity level over the band, |S| ≤ ε (−6 dB).
DEFAULT_EPSILON = 0.5


def _check(epsilon: float, peak: float | None = None) -> None:
    if not 0 < epsilon < 1:
        raise ModelError(
            f"the sensitivity level epsilon must be between 0 and 1 (exclusive), got {epsilon:g}"
        )
    if peak is not None and not peak > 1:
        raise ModelError(f"the sensitivity peak MS must exceed 1 (‖S‖∞ ≥ 1 always), got {peak:g}")


def poisson_weight(z: complex, omega: np.ndarray) -> np.ndarray:
    """W(z, ω) [s/rad] of the Poisson integral for a zero z = x + jy [rad/s], x > 0."""
    x, y = z.real, z.imag
    omega = np.asarray(omega, float)
    return x / (x**2 + (omega - y) ** 2) + x / (x**2 + (omega + y) ** 2)


def theta(z: np.ndarray, omega_1: float | np.ndarray) -> np.ndarray:
    """Θ(z, ω₁) = ∫₀^ω₁ W(z, ω) dω = arctan((ω₁ − y)/x) + arctan((ω₁ + y)/x) [rad], in [0, π).

    ``z`` [rad/s] with Re z > 0, ``omega_1`` [rad/s] ≥ 0 (broadcast together).
    """
    z = np.asarray(z, complex)
    x, y = z.real, z.imag
    return np.arctan((omega_1 - y) / x) + np.arctan((omega_1 + y) / x)


def sensitivity_peak_min(rhp_zeros: np.ndarray, band_hz: float, epsilon: float = DEFAULT_EPSILON) -> float:
    """The smallest ‖S‖∞ compatible with |S| ≤ ε from 0 to band_hz [-]:
    max over the zeros of ε^(−Θ/(π − Θ)); 1 without right-half-plane zeros.

    Parameters
    ----------
    rhp_zeros
        Zeros s [rad/s] with Re s > 0 (conjugates may be listed or not: Θ is
        even in y).
    band_hz
        Upper edge of the band f₁ [Hz], ≥ 0.
    """
    _check(epsilon)
    if band_hz < 0:
        raise ModelError(f"the band must be non-negative, got {band_hz:g} Hz")
    z = np.asarray(rhp_zeros, complex).ravel()
    if z.size == 0:
        return 1.0
    t = theta(z, 2 * np.pi * band_hz)
    with np.errstate(over="ignore"):  # far past a zero the bound exceeds any double: inf
        return float(np.max(epsilon ** (-t / (np.pi - t))))


def _theta_star(peak: float, epsilon: float) -> float:
    """Θ at which ε^(−Θ/(π − Θ)) = MS."""
    return np.pi * np.log(peak) / (np.log(peak) + np.log(1.0 / epsilon))


def max_band_batch(s: np.ndarray, peak: float, epsilon: float = DEFAULT_EPSILON) -> np.ndarray:
    """Largest band f₁ [Hz] whose bound equals ``peak``, per point.

    Parameters
    ----------
    s
        Right-half-plane zeros [rad/s], (points × zeros), NaN in unused slots.

    Returns
    -------
    numpy.ndarray
        min over each point's zeros of ω₁(z)/2π [Hz] (closed form, module
        docstring); NaN where a point has no right-half-plane zero (no limit).
    """
    _check(epsilon, peak)
    s = np.asarray(s, complex)
    cot = 1.0 / np.tan(_theta_star(peak, epsilon))
    x, size = np.abs(s.real), np.abs(s)
    omega = -x * cot + np.sqrt((x * cot) ** 2 + size**2)
    with np.errstate(all="ignore"):
        band = np.nanmin(np.where(np.isfinite(s), omega, np.nan), axis=-1, initial=np.inf) / (2 * np.pi)
    return np.where(np.isfinite(band), band, np.nan)


def max_band_hz(rhp_zeros: np.ndarray, peak: float, epsilon: float = DEFAULT_EPSILON) -> float | None:
    """Largest band f₁ [Hz] over which |S| ≤ ε is compatible with ‖S‖∞ ≤ ``peak``;
    None when no right-half-plane zero limits it."""
    z = np.asarray(rhp_zeros, complex).ravel()
    band = float(max_band_batch(z[None, :] if z.size else np.full((1, 1), np.nan), peak, epsilon)[0])
    return None if np.isnan(band) else band


def rhp_zeros_from_u(u: np.ndarray, codes: np.ndarray) -> np.ndarray:
    """The right-half-plane zeros s = √u [rad/s] (principal root, Re ≥ 0) of
    zeros in u classified by :func:`flexnet.analysis.classify_batch`: real
    positive u (RNMP) and complex u (CNMP; each of u, ū gives one), NaN
    elsewhere.  Indeterminate zeros are left out."""
    from flexnet.analysis.classes import ZERO_LABELS

    rhp = (codes == ZERO_LABELS.index("RMP/RNMP")) | (codes == ZERO_LABELS.index("quartet"))
    with np.errstate(invalid="ignore"):
        return np.where(rhp, np.sqrt(np.asarray(u, complex)), np.nan)


@dataclass
class Limits:
    """The Freudenberg–Looze bound for one channel (or square set).

    Attributes
    ----------
    rhp_zeros_hz
        Right-half-plane zeros s/2π [Hz] (upper half plane and real axis).
    epsilon
        |S| ≤ ε over the band.
    band_hz, sensitivity_peak_min
        With a band: its edge [Hz] and the smallest possible ‖S‖∞ [-].
    peak, max_band_hz
        With a peak MS: it, and the largest band [Hz] it allows (None: no
        right-half-plane zero limits the band).
    indeterminate
        Zeros too close to a double real root to tell whether they are in
        the right half plane (left out of the bound).
    """

    rhp_zeros_hz: np.ndarray
    epsilon: float
    band_hz: float | None
    sensitivity_peak_min: float | None
    peak: float | None
    max_band_hz: float | None
    indeterminate: int


def channel_limits(
    zeros_s: np.ndarray,
    labels: list[str],
    u: np.ndarray,
    band_hz: float | None = None,
    peak: float | None = None,
    epsilon: float = DEFAULT_EPSILON,
) -> Limits:
    """The bound for a channel's zeros (from :func:`flexnet.analysis.zeros` or
    :func:`flexnet.analysis.transmission.transmission_zeros`: their ``u`` and ``labels``),
    for a band [Hz] or for a peak MS (exactly one of them)."""
    from flexnet.analysis.classes import ZERO_LABELS

    if (band_hz is None) == (peak is None):
        raise ModelError("give either a band or a peak")
    _check(epsilon, peak)
    codes = np.array([ZERO_LABELS.index(label) for label in labels], int)
    s = rhp_zeros_from_u(np.asarray(u, complex), codes)
    s = s[np.isfinite(s)]
    s = s[s.imag >= 0]  # one of each conjugate pair (Θ is even in y)
    indeterminate = int(np.count_nonzero(codes == ZERO_LABELS.index("indeterminate")))
    hz = np.sort_complex(s / (2 * np.pi))
    if band_hz is not None:
        return Limits(
            rhp_zeros_hz=hz,
            epsilon=epsilon,
            band_hz=float(band_hz),
            sensitivity_peak_min=sensitivity_peak_min(s, band_hz, epsilon),
            peak=None,
            max_band_hz=None,
            indeterminate=indeterminate,
        )
    return Limits(
        rhp_zeros_hz=hz,
        epsilon=epsilon,
        band_hz=None,
        sensitivity_peak_min=None,
        peak=float(peak),
        max_band_hz=max_band_hz(s, peak, epsilon),
        indeterminate=indeterminate,
    )
