"""Frequency response of a channel with damping, and the phase drop read off it
(the measured counterpart of the drop predicted from the zeros).

Frequencies in Hz, responses in the channel's units (m/N for a force to a
displacement, rad/(N m) for a moment to a rotation, …:
:meth:`flexnet.model.quantities.Units.channel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexnet.analysis.modal import modes
from flexnet.model.linear import LinearModel

__all__ = ["FrequencyResponse", "frequency_response", "measured_phase_drop"]


# ------------------------------------------------------- frequency response
@dataclass
class FrequencyResponse:
    """G(j2πf) of one channel of the damped model.

    Attributes
    ----------
    f_hz
        Frequencies [Hz].
    response
        Complex G in the channel's unit (m/N, rad/(N m), rad/N or m/(N m)).
    magnitude
        |G| in the channel's unit.
    phase_deg
        Unwrapped phase [deg], starting within (-180°, 180°].
    """

    f_hz: np.ndarray
    response: np.ndarray
    input: str
    output: str

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self.response)))


def _evaluate(model: LinearModel, Q, c, D, f_hz) -> np.ndarray:
    """c (K - ω²M + jωD)⁻¹ Q at each f (direct solves, batched)."""
    omega = 2 * np.pi * np.asarray(f_hz)
    out = np.empty(omega.size, complex)
    for start in range(0, omega.size, 2048):
        w = omega[start : start + 2048, None, None]
        dynamic = model.K[None] - w**2 * model.M[None] + 1j * w * D[None]
        out[start : start + 2048] = (
            np.linalg.solve(dynamic, np.broadcast_to(Q, (w.shape[0], Q.size))[..., None])[..., 0] @ c
        )
    return out


def frequency_response(
    model: LinearModel,
    input: str,
    output: str,
    f_hz: np.ndarray | None = None,
    ratio: float | None = None,
    max_phase_step_deg: float = 10.0,
) -> FrequencyResponse:
    """Frequency response of the damped channel, on a grid fine enough to unwrap.

    Parameters
    ----------
    f_hz
        Frequencies [Hz]; default a log grid from f₁/100 to 100·fₙ, refined
        where consecutive phases differ by more than ``max_phase_step_deg``
        or magnitudes by more than 0.4 dB (lightly damped resonances are
        only ~2ζ wide).
    ratio
        Modal damping ratio overriding the model's.
    """
    Q, c = model.input_vector(input), model.output_row(output)
    D = model.damping_matrix(ratio)
    if f_hz is not None:
        f = np.asarray(f_hz, float)
        return FrequencyResponse(f_hz=f, response=_evaluate(model, Q, c, D, f), input=input, output=output)
    f_modes = modes(model).frequencies_hz
    low = max(f_modes[f_modes > 0].min(initial=1.0) / 100, 1e-6)
    high = 100 * max(f_modes.max(initial=1.0), low)
    f = np.geomspace(low, high, int(200 * np.log10(high / low)) + 1)
    g = _evaluate(model, Q, c, D, f)
    for _ in range(40):
        step = np.abs(np.angle(g[1:] / g[:-1], deg=True))
        gain_step = np.abs(np.diff(np.log10(np.abs(g))))
        coarse = np.flatnonzero((step > max_phase_step_deg) | (gain_step > 0.02))
        if coarse.size == 0:
            break
        mid = np.sqrt(f[coarse] * f[coarse + 1])
        f_new = np.concatenate([f, mid])
        order = np.argsort(f_new)
        f, g = f_new[order], np.concatenate([g, _evaluate(model, Q, c, D, mid)])[order]
    return FrequencyResponse(f_hz=f, response=g, input=input, output=output)


def measured_phase_drop(response: FrequencyResponse) -> float:
    """Extra phase lost across the response's band against the minimum-phase
    counterpart [deg], from the frequency response alone.

    The minimum-phase counterpart's phase change across the band follows from
    the magnitude (Bode): 90° × (slope at the top - slope at the bottom), with
    slopes in decades of |G| per decade of frequency, measured at the band
    edges where the response is asymptotic.  The extra drop is that minus the
    actual unwrapped phase change.
    """
    f, mag, phase = response.f_hz, response.magnitude, response.phase_deg
    logf, logm = np.log10(f), np.log10(mag)
    slope_low = (logm[1] - logm[0]) / (logf[1] - logf[0])
    slope_high = (logm[-1] - logm[-2]) / (logf[-1] - logf[-2])
    minimum_phase_change = 90.0 * (slope_high - slope_low)
    return float(minimum_phase_change - (phase[-1] - phase[0]))
