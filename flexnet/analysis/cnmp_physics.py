"""Where CNMP quartets come from: modal residues, the residue-sign rule, the
mode pair behind each quartet and a two-mode-plus-residual model of it.

Undamped, with mass-normalized shapes φᵢ, a channel is G(u) = Σᵢ rᵢ/(u + ωᵢ²),
u = s², rᵢ = (c·φᵢ)(φᵢ·Q) [m/(N·s²)] (docs/theory.md §7).  On the real u axis
G is real and continuous between its poles -ωᵢ², where it jumps from ∓∞ to
±∞:

* between adjacent poles -ωᵢ₊₁² < u < -ωᵢ², G runs from +sign(rᵢ₊₁)·∞ to
  -sign(rᵢ)·∞.  If rᵢ and rᵢ₊₁ have the **same sign** G changes sign there:
  an odd number of real zeros, at least one marginal (MMP) pair between the
  two modes, is forced onto the imaginary axis.  If they have **opposite
  signs** the number is even — possibly zero, or two that can meet and
  leave the axis as a complex pair;
* beyond the top pole (u < -ω_k²) G runs from -sign(r_k)·∞ to
  -sign(Σr)·0, and above the lowest one (u > -ω₁², which holds the real
  positive u of RMP/RNMP pairs) from sign(r₁)·∞ to sign(Σr)·0: an odd number
  of zeros where sign(r_k) ≠ sign(Σr) (resp. sign(r₁) ≠ sign(Σr)).

With k retained modes and Σr ≠ 0 there are exactly k − 1 zeros in u
(:func:`flexnet.analysis.zeros`).  So with c sign changes in the
frequency-ordered residues (k − 1 − c same-sign neighbours, each holding a
real zero) and δ₁ = [sign r₁ ≠ sign Σr], δ_k = [sign r_k ≠ sign Σr], at most

    q_max = ⌊(c − δ₁ − δ_k) / 2⌋

zeros pairs can be complex: **a CNMP quartet needs c − δ₁ − δ_k ≥ 2**, at
least two sign alternations of the residues beyond those the outer ranges
use up.  Collocated channels (all rᵢ > 0, c = 0) never have one.  The rule
is necessary, not sufficient: tests/test_cnmp_physics.py counts how often
it holds on random mechanisms with and without quartets.

A quartet forms when two real zeros in one opposite-sign interval meet (a
double root, D = 0 for 4 DOF) and leave the real axis: its **generating
pair** is the adjacent pair of retained modes with opposite-sign residues
whose interval in u holds Re u of the quartet (the nearest such interval
otherwise).  The **two-mode-plus-residual model** keeps that pair exactly
and replaces the others by their behaviour near the quartet: modes above
it by the static residual Σ rⱼ/ωⱼ² (a feedthrough in u) and modes below it
by the mass residual Σ rⱼ/u (a pole at u = 0):

    G₂(u) = r_a/(u + ω_a²) + r_b/(u + ω_b²) + Σ_below rⱼ/u + Σ_above rⱼ/ωⱼ²,

whose zeros — the eigenvalues of a 3-state realization, not polynomial
roots — approximate the quartet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexnet.analysis.channel_zeros import ChannelZeros, minimal_modal_channel
from flexnet.analysis.modal import modes
from flexnet.analysis.pencil import pencil_zeros
from flexnet.model.linear import LinearModel

__all__ = [
    "modal_residues",
    "retained_modes",
    "SignRule",
    "sign_rule",
    "Quartet",
    "quartets",
    "two_mode_zeros",
]


def modal_residues(model: LinearModel, input: str, output: str) -> list[dict]:
    """Every mode's residue rᵢ = (c·φᵢ)(φᵢ·Q) [m/(N·s²); the channel's unit over s²,
    :meth:`flexnet.model.quantities.Units.residue`], so that
    G(s) = Σ rᵢ/(s² + ωᵢ²): ``[{"mode", "frequency_hz", "residue"}]`` (1-based modes)."""
    m = modes(model)
    r = (model.output_row(output) @ m.shapes) * (m.shapes.T @ model.input_vector(input))
    return [
        {"mode": i + 1, "frequency_hz": float(f), "residue": float(v)}
        for i, (f, v) in enumerate(zip(m.frequencies_hz, r))
    ]


@dataclass
class SignRule:
    """The residue-sign count of a channel's minimal modal form (module docstring).

    Attributes
    ----------
    signs
        sign(rᵢ) of the retained modes, ascending frequency.
    changes
        c: sign changes between neighbours.
    low, high
        δ₁ and δ_k: whether the outer ranges must hold a real zero.
    max_quartets
        q_max = ⌊(c − δ₁ − δ_k)/2⌋ (≥ 0).
    """

    signs: np.ndarray
    changes: int
    low: bool
    high: bool

    @property
    def max_quartets(self) -> int:
        return max((self.changes - int(self.low) - int(self.high)) // 2, 0)

    @property
    def allows_quartet(self) -> bool:
        """c − δ₁ − δ_k ≥ 2: the necessary condition for a CNMP quartet."""
        return self.max_quartets >= 1


def sign_rule(residues: np.ndarray) -> SignRule:
    """:class:`SignRule` of retained residues (ascending frequency, none zero)."""
    signs = np.sign(np.asarray(residues, float))
    total = np.sign(np.sum(residues))
    changes = int(np.count_nonzero(signs[1:] != signs[:-1]))
    return SignRule(signs, changes, bool(signs[0] != total), bool(signs[-1] != total))


@dataclass
class Quartet:
    """One CMP/CNMP quartet and the mode pair that generates it.

    Attributes
    ----------
    u
        The zero in u = s² with Im u > 0 [rad²/s²].
    zero_hz
        Its CNMP zero s/2π [Hz] (Re > 0, Im > 0).
    modes
        The generating pair, 1-based mode numbers (``None`` on a side for a
        quartet of an outer range: below the first or above the last mode).
    frequencies_hz, residues
        Their natural frequencies [Hz] and residues [m/(N·s²)].
    approximation_hz
        The CNMP zero of the two-mode-plus-residual model [Hz], or None if
        that model has no complex pair.
    relative_error
        |u₂ − u| / |u| of the model's zero (None without one).
    real_part_error
        |Re s₂ − Re s| / Re s of the CNMP zero s: how well the model gets the
        distance from the imaginary axis (None without one).
    """

    u: complex
    zero_hz: complex
    modes: tuple[int | None, int | None]
    frequencies_hz: tuple[float | None, float | None]
    residues: tuple[float | None, float | None]
    approximation_hz: complex | None
    relative_error: float | None
    real_part_error: float | None = None


def _intervals(w2: np.ndarray, signs: np.ndarray) -> list[tuple[int, int]]:
    """Adjacent retained modes (a, a+1) with opposite-sign residues."""
    return [(a, a + 1) for a in range(w2.size - 1) if signs[a] != signs[a + 1]]


def _distance(x: float, low: float, high: float) -> float:
    return 0.0 if low <= x <= high else min(abs(x - low), abs(x - high))


def two_mode_zeros(w2: np.ndarray, r: np.ndarray, a: int, b: int) -> np.ndarray:
    """Zeros in u [rad²/s²] of the two-mode-plus-residual model of retained
    modes ``a`` < ``b`` (indices into ``w2``, ``r``; module docstring).

    Realized as G₂(u) = Σ ρⱼ/(u + λⱼ) + d with poles λ = (0, ω_a², ω_b²),
    residues ρ = (Σ_below r, r_a, r_b) (the mass residual's pole dropped
    when there is none) and feedthrough d = Σ_above r/ω²: its zeros are the
    eigenvalues of -(Λ + ρ1ᵀ/d) for d ≠ 0, else those of the pencil of
    :func:`flexnet.analysis.pencil_zeros`.
    """
    below, above = slice(0, a), slice(b + 1, None)
    mass = float(np.sum(r[below]))
    static = float(np.sum(r[above] / w2[above]))
    poles, weights = [w2[a], w2[b]], [r[a], r[b]]
    if a > 0:
        poles, weights = [0.0, *poles], [mass, *weights]
    lam, rho = np.array(poles), np.array(weights)
    if static != 0.0:
        return np.linalg.eigvals(-(np.diag(lam) + np.outer(rho, np.ones(lam.size)) / static))
    return pencil_zeros(np.diag(lam), -np.eye(lam.size), rho, np.ones(lam.size))


def retained_modes(model: LinearModel, input: str, output: str):
    """(ω² [rad²/s²], residues [m/(N·s²)], 0-based mode numbers) of the minimal
    modal form of :func:`flexnet.analysis.zeros`, ascending frequency, and the
    :class:`~flexnet.analysis.Modes`."""
    m = modes(model)
    obs, ctrl = model.output_row(output) @ m.shapes, m.shapes.T @ model.input_vector(input)
    w2, r, _, kept = minimal_modal_channel(m, obs, ctrl)
    return w2, r, kept, m


def quartets(model: LinearModel, z: ChannelZeros) -> list[Quartet]:
    """The quartets of the channel ``z`` (from :func:`flexnet.analysis.zeros`),
    each with its generating mode pair and two-mode-plus-residual zero."""
    w2, r, kept, m = retained_modes(model, z.input, z.output)
    out = []
    signs = np.sign(r)
    candidates = _intervals(w2, signs)
    for u, label in zip(z.u, z.labels):
        if label != "quartet" or u.imag <= 0:
            continue
        x = -u.real  # the quartet's "ω²"
        ranges = [(a, b, w2[a], w2[b]) for a, b in candidates] + [
            (None, 0, 0.0, w2[0]),
            (w2.size - 1, None, w2[-1], np.inf),
        ]
        a, b, *_ = min(ranges, key=lambda t: _distance(x, t[2], t[3]))
        out.append(_quartet(m, w2, r, kept, complex(u), a, b))
    return out


def _quartet(m, w2, r, kept, u: complex, a, b) -> Quartet:
    s = np.sqrt(u)
    zero_hz = complex(abs(s.real), abs(s.imag)) / (2 * np.pi)
    mode = tuple(None if i is None else kept[i] + 1 for i in (a, b))
    freqs = tuple(None if i is None else float(m.frequencies_hz[kept[i]]) for i in (a, b))
    res = tuple(None if i is None else float(r[i]) for i in (a, b))
    approx_hz = error = None
    if a is not None and b is not None:
        candidates = two_mode_zeros(w2, r, a, b)
        complex_ones = candidates[np.abs(candidates.imag) > 1e-9 * np.abs(candidates)]
        if complex_ones.size:
            best = complex_ones[np.argmin(np.abs(complex_ones - u))]
            root = np.sqrt(complex(best.real, abs(best.imag)))
            approx_hz = complex(abs(root.real), abs(root.imag)) / (2 * np.pi)
            error = float(abs(complex(best.real, abs(best.imag)) - u) / abs(u))
            real_error = float(abs(approx_hz.real - zero_hz.real) / zero_hz.real)
            return Quartet(
                u=u,
                zero_hz=zero_hz,
                modes=mode,
                frequencies_hz=freqs,
                residues=res,
                approximation_hz=approx_hz,
                relative_error=error,
                real_part_error=real_error,
            )
    return Quartet(
        u=u,
        zero_hz=zero_hz,
        modes=mode,
        frequencies_hz=freqs,
        residues=res,
        approximation_hz=approx_hz,
        relative_error=error,
    )
