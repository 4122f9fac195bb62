"""The classes of zeros and the discriminant D of eq. (8).

A zero u = s² of an undamped channel is marginal (MMP, u < 0), a real pair
(RMP and RNMP, u > 0) or, complex, a quartet (a CMP and a CNMP pair); pairs
too close to a double real root to tell are indeterminate.  D < 0 exactly
when the zero polynomial N(u) of eq. (7) has a complex pair; it is computed
in scaled form, never from raw polynomial coefficients.
"""

from __future__ import annotations

import math

import numpy as np

#: Labels of a zero u, the classes of :data:`ZERO_LABELS`.
_ABSENT, _MMP, _REAL, _QUARTET, _INDETERMINATE = range(5)

__all__ = [
    "classify_u",
    "classify_batch",
    "class_counts",
    "cubic_discriminant",
    "discriminant",
    "discriminant_batch",
    "discriminant_terms",
    "ZERO_CLASSES",
    "REAL_TOLERANCE",
    "ORIGIN_TOLERANCE",
    "ZERO_LABELS",
]

ZERO_CLASSES = ("MMP", "RMP", "RNMP", "CMP", "CNMP")

#: Relative imaginary part |Im u|/|u| below which a pair of zeros in u = s² is
#: real.  A double real root of a pencil perturbed by roundoff ε·‖pencil‖
#: splits by O(√ε) ≈ 1.5e-8, so complex pairs closer to the real axis than
#: ~10√ε cannot be told from a double real root: they are "indeterminate".
REAL_TOLERANCE = 10 * math.sqrt(np.finfo(float).eps)
#: A zero in u with |u| below this fraction of the largest ω² is a double zero
#: at the origin (an MMP pair): a free rigid-body direction of the channel.
ORIGIN_TOLERANCE = 1e-12


#: Labels of zeros in u, by code (see :func:`classify_batch`); code 0 marks an empty slot.
ZERO_LABELS = ("", "MMP", "RMP/RNMP", "quartet", "indeterminate")


def classify_batch(u: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Label zeros given as roots u = s², for many points at once.

    Parameters
    ----------
    u
        Roots in u [rad²/s²], shape (points, zeros), complex; NaN marks an
        empty slot (points with fewer zeros).  Conjugate pairs are both listed.
    scale
        A representative |u| per point (the largest ω²) [rad²/s²], shape (points,).

    Returns
    -------
    numpy.ndarray
        Integer codes into :data:`ZERO_LABELS`, shape of ``u``:

        * ``MMP``: |u| ≤ ORIGIN_TOLERANCE·scale (a double zero at the origin),
          or u real and negative (zeros ±jω);
        * ``quartet``: |Im u| > REAL_TOLERANCE·|u| (a CMP and a CNMP zero for
          each of u, ū);
        * ``RMP/RNMP``: u real and positive (zeros ±√u);
        * ``indeterminate``: within REAL_TOLERANCE of the real axis but not
          exactly real, or within 2·REAL_TOLERANCE·|u| of another root — a
          (near-)double real root, whose class roundoff decides.
    """
    u = np.asarray(u, complex)
    valid = np.isfinite(u)
    size = np.abs(u)
    origin = valid & (size <= ORIGIN_TOLERANCE * np.asarray(scale, float)[:, None])
    near_real = valid & ~origin & (np.abs(u.imag) <= REAL_TOLERANCE * size)
    with np.errstate(invalid="ignore"):
        gap = np.abs(u[:, :, None] - u[:, None, :])
    others = valid[:, None, :] & ~np.eye(u.shape[1], dtype=bool)
    close = np.any(others & (gap <= 2 * REAL_TOLERANCE * size[:, :, None]), axis=2)
    indeterminate = near_real & ((u.imag != 0) | close)
    real = near_real & ~indeterminate
    codes = np.zeros(u.shape, int)
    codes[origin | (real & (u.real < 0))] = _MMP
    codes[real & (u.real >= 0)] = _REAL
    codes[valid & ~origin & ~near_real] = _QUARTET
    codes[indeterminate] = _INDETERMINATE
    return codes


def class_counts(codes: np.ndarray) -> dict[str, np.ndarray]:
    """Zero counts per class from :func:`classify_batch` codes, one per point.

    Each u gives two zeros: an MMP pair, one RMP and one RNMP zero, one CMP and
    one CNMP zero (its conjugate ū gives the other pair of the quartet), or two
    indeterminate ones.
    """

    def count(code: int) -> np.ndarray:
        return np.count_nonzero(codes == code, axis=-1)

    real, quartet = count(_REAL), count(_QUARTET)
    return {
        "MMP": 2 * count(_MMP),
        "RMP": real,
        "RNMP": real,
        "CMP": quartet,
        "CNMP": quartet,
        "indeterminate": 2 * count(_INDETERMINATE),
    }


def classify_u(u: np.ndarray, scale: float) -> tuple[dict[str, int], list[str]]:
    """Classify the zeros of one channel given as roots u = s² (the rules of
    :func:`classify_batch`, applied to one point).

    Parameters
    ----------
    u
        Roots in u (complex; conjugate pairs both listed).
    scale
        A representative |u| (e.g. the largest ω²) for deciding u ≈ 0.

    Returns
    -------
    counts, labels
        Zero counts per class (``MMP``, ``RMP``, ``RNMP``, ``CMP``, ``CNMP``,
        ``indeterminate``) — each u contributes two zeros — and one label per u.
    """
    codes = classify_batch(np.asarray(u, complex).reshape(1, -1), np.array([scale], float))
    counts = {k: int(v[0]) for k, v in class_counts(codes).items()}
    return counts, [ZERO_LABELS[c] for c in codes[0]]


def _s_from_u(u: np.ndarray) -> np.ndarray:
    """Both square roots ±√u of each u (rad/s)."""
    root = np.sqrt(u.astype(complex))
    s = np.concatenate([root, -root])
    return s[np.lexsort((s.imag, s.real))]


# ------------------------------------------------------------- discriminant
def cubic_discriminant(b3: float, b2: float, b1: float, b0: float) -> tuple[float, float]:
    """Δ = 18 b3 b2 b1 b0 - 4 b2³ b0 + b2² b1² - 4 b3 b1³ - 27 b3² b0² (eq. 8).

    Returns
    -------
    value, relative_size
        Δ summed with :func:`math.fsum`, and |Δ| / Σ|terms| (how far Δ stands
        above the cancellation of its terms).
    """
    terms = [18 * b3 * b2 * b1 * b0, -4 * b2**3 * b0, b2**2 * b1**2, -4 * b3 * b1**3, -27 * b3**2 * b0**2]
    value = math.fsum(terms)
    total = math.fsum(abs(t) for t in terms)
    return value, (abs(value) / total if total else 0.0)


def discriminant_batch(residue: np.ndarray, w2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """D of eq. (8) in scaled form for many 4-mode channels.

    N(u) = Σᵢ bᵢ Πⱼ≠ᵢ (u + ωⱼ²) = b₃u³ + b₂u² + b₁u + b₀ is formed with u scaled
    by the largest ωⱼ² and b by the largest |bᵢ| of each point, so its
    coefficients are O(1) (b₃ = Σbᵢ, b₂ = Σbᵢe₁, b₁ = Σbᵢe₂, b₀ = Σbᵢe₃ with eₖ
    the elementary symmetric functions of the other three ω²); the
    discriminant of the scaled cubic equals the true one times a positive
    factor (β⁻⁴ s⁻⁶ for scales β, s), so its sign is the paper's: D < 0 ⇔ one
    CNMP quartet.

    Parameters
    ----------
    residue
        Modal residues bᵢ [m/(N·s²)], (points × 4).
    w2
        ω² [rad²/s²], (points × 4).

    Returns
    -------
    D, reliable
        Scaled D (dimensionless) per point (NaN where every residue is 0) and
        whether |D| stands clear of roundoff (|D| > 1e3 ε Σ|terms|).
    """
    with np.errstate(invalid="ignore", divide="ignore"):  # a silent channel: D undefined (NaN)
        b = residue / np.abs(residue).max(axis=1, keepdims=True)
        w = w2 / w2.max(axis=1, keepdims=True)
    terms = discriminant_terms(b, w)
    value = terms.sum(axis=0)
    reliable = np.abs(value) > 1e3 * np.finfo(float).eps * np.abs(terms).sum(axis=0)
    return value, reliable


def discriminant_terms(b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The five terms of the cubic's discriminant (eq. 8), 5 × points, from scaled
    residues b and poles w (points × 4; see :func:`discriminant_batch`).  Plain
    arithmetic, so that complex arguments carry a complex-step derivative."""
    others = np.stack([np.delete(w, i, axis=1) for i in range(4)], axis=1)  # points × 4 × 3
    e1 = others.sum(axis=2)
    e2 = others[..., 0] * others[..., 1] + others[..., 0] * others[..., 2] + others[..., 1] * others[..., 2]
    e3 = others.prod(axis=2)
    b3, b2, b1, b0 = b.sum(axis=1), (b * e1).sum(axis=1), (b * e2).sum(axis=1), (b * e3).sum(axis=1)
    return np.stack(
        [18 * b3 * b2 * b1 * b0, -4 * b2**3 * b0, b2**2 * b1**2, -4 * b3 * b1**3, -27 * b3**2 * b0**2]
    )


def discriminant(residue: np.ndarray, w2: np.ndarray) -> tuple[float | None, bool]:
    """D of eq. (8) for one 4-mode channel, in scaled form (:func:`discriminant_batch`
    with one point).

    Returns
    -------
    D, reliable
        Scaled D (dimensionless) and whether |D| stands clear of roundoff;
        (None, True) unless the channel has 4 modes, a positive ω² and a
        nonzero residue.
    """
    if residue.size != 4 or float(np.max(w2)) <= 0 or not np.any(residue):
        return None, True
    value, reliable = discriminant_batch(np.asarray(residue, float)[None], np.asarray(w2, float)[None])
    return float(value[0]), bool(reliable[0])
