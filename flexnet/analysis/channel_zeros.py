"""The zeros of a channel of a :class:`~flexnet.model.linear.LinearModel`: their
classes, the discriminant, the phase drop they cause, cancellations and the
relative degree; also batched for sweeps.

Zeros come from the structured pencil (:func:`flexnet.analysis.pencil.pencil_zeros`)
of the minimal modal channel, never through polynomial coefficients.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg

from flexnet.analysis.classes import _s_from_u, classify_u, discriminant
from flexnet.analysis.modal import Modes, modes
from flexnet.analysis.pencil import (
    INFINITE_TOLERANCE,
    _orthogonal_complement,
    orthogonal_complement,
    pencil_zeros,
)
from flexnet.errors import ModelError
from flexnet.model.linear import LinearModel

__all__ = [
    "ChannelZeros",
    "zeros",
    "damped_zeros",
    "modal_zeros_batch",
    "relative_degree_batch",
    "split_band",
    "BAND_FACTOR",
    "CANCELLATION_TOLERANCE",
]
#: A mode whose residue is at most this fraction of ‖c·Φ‖‖ΦᵀQ‖ (the largest
#: residue any mode could have, see :func:`_residue_scale`) is treated as
#: cancelled (uncontrollable or unobservable): that is roundoff, since exactly
#: cancelled modes come out near 1e-16.  Weak physical couplings must be kept:
#: they reach 1e-9 (SR4DOF mode 2 at Y1o = 5 % near the CNMP edge), and
#: dropping a residue δ moves a near-double zero by ~√δ (3e-5 for 1e-9),
#: enough to misclassify it (tests/test_boundary_mpmath.py).
CANCELLATION_TOLERANCE = 1e-12
#: Residue, relative to ‖c·Φ‖‖ΦᵀQ‖ (the largest a mode's could be), below
#: which it is roundoff: exactly decoupled channels come out near 1e-16.
ZERO_RESIDUE = 1e-12
#: Relative eigenvalue gap below which modes form one repeated eigenvalue.
CLUSTER_TOLERANCE = 1e-8
#: |Σᵢ rᵢ| / (‖r‖√k) over the k retained modes (c M⁻¹ Q against its largest
#: possible size) above which the modal zero pencil has relative degree one in
#: u and a well-conditioned mass block, so all k - 1 zeros are finite and
#: :func:`modal_zeros_batch` solves it by one batched eigenvalue call.  Below
#: it (c M⁻¹ Q nearly zero, relative degree two or more) the per-point QZ path
#: of :func:`zeros` sets the infinite zeros aside; shipped channels sit near
#: 0.3-0.5.
REGULAR_COSINE = 1e-3
#: A Markov parameter c(M⁻¹K)ᵏM⁻¹Q at most this fraction of |c|·|M⁻¹Q|·‖M⁻¹K‖ᵏ
#: is zero.  They are computed from the physical M, K, Q, c (not from modal
#: residues), so a coupling the mechanism's structure rules out (output and
#: input on different stages with no mass between them) comes out exactly 0;
#: the rest carry roundoff near 1e-15.  Modal residues are not good enough:
#: their sums carry eigenvector errors of ε·ω²_max/ω²_min (3e-12 for the SR4DOF
#: of real beams), which would leave spurious zeros far above every mode.
MARKOV_TOLERANCE = 1e-12
#: Zeros beyond this multiple of the highest natural frequency lie outside the
#: band any lumped model describes (and where its Markov parameters are at the
#: level of roundoff or of the condensed beam mass): they are reported as
#: ``out_of_band`` and not classified.
BAND_FACTOR = 10.0


@dataclass
class ChannelZeros:
    """Zeros of one input→output channel of the undamped model.

    Attributes
    ----------
    input, output
        Channel names.
    u
        Zeros in u = s² [rad²/s²] of the minimal transfer function.
    zeros
        Zeros in s [rad/s] (±√u), cancellations removed.
    classes
        Counts of ``MMP``, ``RMP``, ``RNMP``, ``CMP``, ``CNMP`` zeros (a CNMP
        quartet gives ``CNMP: 2``) and ``indeterminate``.
    cancellations
        Modes cancelled by a coincident zero: ``{"mode", "frequency_hz",
        "reason", "zero_hz"}`` (1-based mode numbers).
    discriminant
        D of eq. (8) in scaled form (4-DOF channels), else None; see
        :func:`discriminant`.
    discriminant_reliable
        False where |D| is within roundoff of zero.
    phase_drop_deg
        Extra phase lost against the minimum-phase counterpart:
        180° × number of right-half-plane zeros.
    residues, frequencies_hz
        Modal data the zeros come from.
    out_of_band
        Zeros s [rad/s] beyond :data:`BAND_FACTOR` times the highest natural
        frequency: listed, not classified.
    relative_degree
        ρ of G(u) = c(K + uM)⁻¹Q in u (:func:`relative_degree_batch`).
    """

    input: str
    output: str
    u: np.ndarray
    zeros: np.ndarray
    classes: dict[str, int]
    cancellations: list[dict]
    discriminant: float | None
    discriminant_reliable: bool
    phase_drop_deg: float
    residues: np.ndarray
    frequencies_hz: np.ndarray
    labels: list[str] = field(default_factory=list)
    out_of_band: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    relative_degree: int = 1

    @property
    def zeros_hz(self) -> np.ndarray:
        """Zeros s/2π [Hz]."""
        return self.zeros / (2 * np.pi)

    @property
    def has_cnmp(self) -> bool:
        return self.classes["CNMP"] > 0

    @property
    def discriminant_sign(self) -> int:
        """Sign of the polynomial discriminant of the numerator N(u), any number of modes.

        Disc N = lead^(2d-2) Πᵢ<ⱼ (uᵢ - uⱼ)²: each complex-conjugate pair of roots
        contributes a negative factor (uᵢ - ūᵢ)² = -4 (Im uᵢ)², every other
        factor pairs up positive, so sign(Disc N) = (-1)^(CNMP quartets).  For
        the 4-DOF cubic this is the sign of D in eq. (8).  0 when a root is
        indeterminate (a numerically double root: Disc N ≈ 0).
        """
        if self.classes["indeterminate"]:
            return 0
        return -1 if (self.classes["CNMP"] // 2) % 2 else 1


def _clusters(w2: np.ndarray) -> list[list[int]]:
    """Group indices of (sorted) eigenvalues that coincide to CLUSTER_TOLERANCE."""
    groups: list[list[int]] = []
    for i, value in enumerate(w2):
        if groups and abs(value - w2[groups[-1][-1]]) <= CLUSTER_TOLERANCE * max(abs(value), 1e-300):
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def _residue_scale(obs: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
    """Per point, the residue size that cancellations are judged against [m/(N·s²)].

    The largest residue, but at least ZERO_RESIDUE/CANCELLATION_TOLERANCE of
    ‖c·Φ‖‖ΦᵀQ‖ (the largest any mode could have), so that a channel whose
    residues are all roundoff is seen as identically zero.  ``obs`` and
    ``ctrl`` are (points × modes).
    """
    r = np.abs(obs * ctrl).max(axis=-1, initial=0.0)
    bound = np.linalg.norm(obs, axis=-1) * np.linalg.norm(ctrl, axis=-1)
    return np.maximum(np.maximum(r, ZERO_RESIDUE * bound / CANCELLATION_TOLERANCE), np.finfo(float).tiny)


def _has_cluster(w2: np.ndarray) -> np.ndarray:
    """Points (rows of ascending ω²) with two eigenvalues within CLUSTER_TOLERANCE (see :func:`_clusters`)."""
    gap = np.diff(w2, axis=-1)
    return np.any(np.abs(gap) <= CLUSTER_TOLERANCE * np.maximum(np.abs(w2[..., 1:]), 1e-300), axis=-1)


def relative_degree_batch(
    K: np.ndarray, M: np.ndarray, Q: np.ndarray, c: np.ndarray, factored: tuple | None = None
) -> np.ndarray:
    """ρ per point: the relative degree in u of G(u) = c(K + uM)⁻¹Q.

    The first k ≥ 1 whose Markov parameter c(M⁻¹K)^(k-1)M⁻¹Q exceeds
    :data:`MARKOV_TOLERANCE` of its largest possible size, from the physical
    matrices in the symmetric form (cL⁻ᵀ)(L⁻¹KL⁻ᵀ)^(k-1)(L⁻¹Q) with M = LLᵀ.
    G has k_retained - ρ finite zeros.

    Parameters
    ----------
    K, M
        (n × n) or (P × n × n) [N/m, kg].
    Q, c
        (n) or (P × n).
    factored
        ``(L⁻¹, L⁻¹KL⁻ᵀ)`` when the caller has them (the sweep's modes), for
        the same points.
    """
    M = np.asarray(M, float)
    M = M.reshape((-1, *M.shape[-2:]))
    points, n = M.shape[0], M.shape[-1]
    if factored is None:
        Linv = np.linalg.inv(np.linalg.cholesky(M))
        A = Linv @ np.broadcast_to(K, M.shape) @ Linv.swapaxes(-1, -2)
    else:
        Linv, A = factored
    A = A / np.maximum(np.abs(A).sum(axis=1).max(axis=1), np.finfo(float).tiny)[:, None, None]  # ‖A‖₁ = 1
    v = np.einsum("pij,pj->pi", Linv, np.broadcast_to(np.asarray(Q, float), (points, n)))
    c = np.einsum("pij,pj->pi", Linv, np.broadcast_to(np.asarray(c, float), (points, n)))
    size = np.linalg.norm(c, axis=1) * np.linalg.norm(v, axis=1)
    rho = np.full(points, n)
    open_ = np.ones(points, bool)
    for k in range(n):
        hit = open_ & (np.abs(np.einsum("pi,pi->p", c, v)) > MARKOV_TOLERANCE * size)
        rho[hit] = k + 1
        open_ &= ~hit
        if not open_.any():
            break
        v = np.einsum("pij,pj->pi", A, v)
    return rho


def _zero_dynamics(w: np.ndarray, r: np.ndarray, rho: int) -> np.ndarray:
    """The k - ρ zeros in u of G(u) = Σⱼ rⱼ/(u + wⱼ) with relative degree ρ ≥ 1, batched (R × k).

    With F = -diag(w), b = r, c = 1ᵀ the zeros are the eigenvalues of the zero
    dynamics Nᵀ(I - b cF^(ρ-1)/(cF^(ρ-1)b)) F N on the kernel N of
    [c; cF; …; cF^(ρ-1)] (which that map leaves invariant), so no infinite
    eigenvalue appears; u is scaled by the largest w.
    """
    scale = w.max(axis=1, keepdims=True)
    F = -w / scale
    rows = np.stack([F**j for j in range(rho)], axis=1)  # c F^j, (R × ρ × k)
    N = orthogonal_complement(rows.swapaxes(1, 2))  # (R × k × k-ρ)
    lead = rows[:, -1, :]
    gain = np.einsum("rk,rk->r", lead, r)
    # Nᵀ F N - (Nᵀb)(cF^ρ N)/gain, F diagonal: no k × k product
    Nt = N.swapaxes(1, 2)
    Z = Nt @ (F[:, :, None] * N)
    left = np.einsum("rjk,rk->rj", Nt, r)  # Nᵀb
    right = np.einsum("rk,rkj->rj", lead * F, N)  # cF^ρ N
    Z -= left[:, :, None] * right[:, None, :] / gain[:, None, None]
    return scale * np.linalg.eigvals(Z)


def modal_zeros_batch(
    w2: np.ndarray, obs: np.ndarray, ctrl: np.ndarray, rho: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Zeros in u = s² of many SISO channels G(u) = Σⱼ rⱼ/(u + ωⱼ²), batched.

    The pencil of :func:`zeros` — the minimal modal form, A = diag(ωⱼ²),
    E = -I, b = r, c = 1 over the retained modes (cancelled ones removed by
    the rule of :func:`zeros`) — deflated to N_bᵀ(A - uE)N_c and solved as
    u = eig(-(N_bᵀN_c)⁻¹ N_bᵀAN_c) for all points with the same number of
    retained modes in one call.  Points this cannot take exactly — repeated
    eigenvalues (their residues are defined only per cluster), no retained
    mode, or |Σr| ≤ REGULAR_COSINE·‖r‖√k (c M⁻¹ Q ≈ 0: fewer finite zeros) —
    are flagged for the per-point path.

    Parameters
    ----------
    w2
        ω² [rad²/s²], ascending, (points × n).
    obs, ctrl
        c·φⱼ and φⱼ·Q of mass-normalized shapes, (points × n).

    rho
        Relative degree per point (:func:`relative_degree_batch`); points with
        ρ ≥ 2 are solved by their zero dynamics (:func:`_zero_dynamics`).
        Without it every point is taken as ρ = 1.

    Returns
    -------
    u, done
        Zeros in u [rad²/s²], (points × n-1), NaN in unused slots; and which
        points were solved here (the others are NaN throughout).
    """
    points, n = w2.shape
    rho = np.ones(points, int) if rho is None else np.asarray(rho, int)
    r = obs * ctrl
    keep = np.abs(r) > CANCELLATION_TOLERANCE * _residue_scale(obs, ctrl)[:, None]
    kept = keep.sum(axis=1)
    u = np.full((points, max(n - 1, 0)), np.nan, complex)
    done = ~_has_cluster(w2) & (kept >= 1)
    code = np.unique(kept[done] * (n + 1) + rho[done])  # one integer per (kept, rho): a 1-D unique is fast
    for k, degree in ((int(k), int(d)) for k, d in zip(*np.divmod(code, n + 1)) if k > d):
        rows = np.flatnonzero(done & (kept == k) & (rho == degree))
        order = np.argsort(~keep[rows], axis=1, kind="stable")[:, :k]  # retained modes first, in order
        wk = np.take_along_axis(w2[rows], order, axis=1)
        rk = np.take_along_axis(r[rows], order, axis=1)
        if degree > 1:
            u[rows, : k - degree] = _zero_dynamics(wk, rk, degree)
            continue
        regular = np.abs(rk.sum(axis=1)) > REGULAR_COSINE * np.linalg.norm(rk, axis=1) * np.sqrt(k)
        done[rows[~regular]] = False
        rows, wk, rk = rows[regular], wk[regular], rk[regular]
        if rows.size:
            Nb = orthogonal_complement(rk[:, :, None])
            Nc = orthogonal_complement(np.ones((k, 1)))
            NbT = Nb.swapaxes(-1, -2)
            u[rows, : k - 1] = np.linalg.eigvals(np.linalg.solve(NbT @ Nc, -(NbT @ (wk[:, :, None] * Nc))))
    return u, done


def split_band(u: np.ndarray, w2_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Zeros in u within (BAND_FACTOR·ω_max)² and the count beyond, per point
    (u: points × zeros, NaN-padded; beyond-band entries become NaN)."""
    u = np.array(u, complex)
    with np.errstate(invalid="ignore"):
        far = np.isfinite(u) & (np.abs(u) > BAND_FACTOR**2 * np.asarray(w2_max, float)[:, None])
    u[far] = np.nan
    return u, far.sum(axis=1)


def minimal_modal_channel(m: Modes, obs: np.ndarray, ctrl: np.ndarray):
    """Retained poles ω² and residues of the minimal realization, the cancelled
    modes, and the (0-based) mode standing for each retained pole.  Within a cluster of repeated eigenvalues only the
    combined residue is meaningful (its eigenvectors are arbitrary)."""
    w2 = m.omega**2
    r = obs * ctrl
    rmax = float(_residue_scale(obs[None], ctrl[None])[0])
    omax = max(np.abs(obs).max(initial=0.0), np.finfo(float).tiny)
    cmax = max(np.abs(ctrl).max(initial=0.0), np.finfo(float).tiny)
    kept_w2, kept_r, cancelled, kept_modes = [], [], [], []
    for group in _clusters(w2):
        total = r[group].sum()
        keep = abs(total) > CANCELLATION_TOLERANCE * rmax
        if keep:
            kept_modes.append(group[0])
            kept_w2.append(w2[group].mean())
            kept_r.append(total)
        dropped = group[1:] if keep else group
        for i in dropped:
            unobservable = abs(obs[i]) <= math.sqrt(CANCELLATION_TOLERANCE) * omax
            uncontrollable = abs(ctrl[i]) <= math.sqrt(CANCELLATION_TOLERANCE) * cmax
            reason = (
                "unobservable and uncontrollable"
                if unobservable and uncontrollable
                else "unobservable"
                if unobservable
                else "uncontrollable"
                if uncontrollable
                else "repeated eigenvalue (one residue per repeated pole)"
            )
            cancelled.append(
                {
                    "mode": i + 1,
                    "frequency_hz": float(m.frequencies_hz[i]),
                    "reason": reason,
                    "zero_hz": complex(0.0, float(m.frequencies_hz[i])),
                }
            )
    return np.array(kept_w2), np.array(kept_r), cancelled, kept_modes


def zeros(model: LinearModel, input: str, output: str) -> ChannelZeros:
    """Zeros of the undamped channel ``input`` → ``output`` and their classes.

    The transfer function is reduced to its minimal modal form
    G(u) = Σⱼ rⱼ/(u + ωⱼ²) over the controllable and observable poles
    (cancelled modes are listed in ``cancellations``), and its zeros in u are
    the finite eigenvalues of the structured pencil of :func:`pencil_zeros`
    with A = diag(ωⱼ²), E = -I, b = r, c = 1.

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.analysis import zeros
    >>> model = flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.05, dm23=0.05).linearize()
    >>> z = zeros(model, "P", "X1")
    >>> z.classes["CNMP"], z.phase_drop_deg
    (2, 360.0)
    """
    m = modes(model)
    Q, c = model.input_vector(input), model.output_row(output)
    obs, ctrl = c @ m.shapes, m.shapes.T @ Q
    w2, r, cancelled, _ = minimal_modal_channel(m, obs, ctrl)
    if r.size == 0:
        raise ModelError(f"the channel {input} → {output} has no observable and controllable mode")
    rho = int(relative_degree_batch(model.K, model.M, Q, c)[0])
    if w2.size > rho:
        # G(u) = Σ rⱼ/(u + ωⱼ²) = c(uI + Λ)⁻¹r with c = 1: k - ρ finite zeros
        u = _smallest(pencil_zeros(np.diag(w2), -np.eye(w2.size), r, np.ones(w2.size)), w2.size - rho)
    else:
        u = np.zeros(0, complex)
    scale = float((m.omega**2).max(initial=1.0))
    inside = np.isfinite(split_band(u[None], np.array([scale]))[0][0])
    far, u = u[~inside], u[inside]
    classes, labels = classify_u(u, scale)
    residue = obs * ctrl
    disc, reliable = (None, True)
    if model.dof == 4:
        disc, reliable = discriminant(residue, m.omega**2)
    drop = 180.0 * (classes["RNMP"] + classes["CNMP"])
    return ChannelZeros(
        input=input,
        output=output,
        u=u,
        zeros=_s_from_u(u),
        classes=classes,
        cancellations=cancelled,
        discriminant=disc,
        discriminant_reliable=reliable,
        phase_drop_deg=drop,
        residues=residue,
        frequencies_hz=m.frequencies_hz,
        labels=labels,
        out_of_band=_s_from_u(far),
        relative_degree=rho,
    )


def damped_zeros(model: LinearModel, input: str, output: str, ratio: float | None = None) -> np.ndarray:
    """Invariant zeros s [rad/s] of the damped channel c(Ms² + Ds + K)⁻¹Q.

    These are the zeros of the state space :meth:`LinearModel.to_statespace`
    (including any that cancel uncontrollable or unobservable modes).  The
    quadratic pencil is deflated as in :func:`pencil_zeros` to
    N_Qᵀ(M s² + D s + K)N_c and linearized as
    [[0, I], [-K', -D']] - σ [[I, 0], [0, M']] in the scaled variable
    σ = s/ω_s (ω_s² = ‖K‖/‖M‖), which keeps both blocks O(1).
    """
    Q, c = model.input_vector(input), model.output_row(output)
    if not np.any(Q) or not np.any(c):
        raise ModelError(f"the channel {input} → {output} is empty")
    m = modes(model)
    if minimal_modal_channel(m, c @ m.shapes, m.shapes.T @ Q)[1].size == 0:
        raise ModelError(
            f"the channel {input} → {output} is identically zero (no mode is both excited and observed): "
            "it has no zeros"
        )
    Nb, Nc = _orthogonal_complement(Q), _orthogonal_complement(c)
    scale = float(max(m.omega.max(initial=0.0), 1e-300))
    D = model.damping_matrix(ratio)
    Kr = Nb.T @ model.K @ Nc / scale**2
    Dr = Nb.T @ D @ Nc / scale
    Mr = Nb.T @ model.M @ Nc
    k = Kr.shape[0]
    if k == 0:
        return np.zeros(0, complex)
    eye, zero = np.eye(k), np.zeros((k, k))
    A = np.block([[zero, eye], [-Kr, -Dr]])
    E = np.block([[eye, zero], [zero, Mr]])
    alpha, beta = linalg.eigvals(A, E, homogeneous_eigvals=True)
    finite = np.abs(beta) > INFINITE_TOLERANCE * np.abs(alpha)
    sigma = alpha[finite] / beta[finite]
    # the exported state space (velocities scaled by ω_s) divided by ω_s has O(1) norm
    A_s, B_s, C_s, _ = model.state_matrices(input, output, ratio)
    s = scale * _smallest(sigma, A_s.shape[0] - _relative_degree(A_s / scale, B_s[:, 0], C_s[0]))
    return s[np.lexsort((s.imag, s.real))]


def _relative_degree(A: np.ndarray, b: np.ndarray, c: np.ndarray, tolerance: float = 1e-12) -> int:
    """ρ: the first k ≥ 1 with a Markov parameter c A^(k-1) b clear of roundoff.

    A SISO system of order n has exactly n - ρ finite invariant zeros
    (det [[sI - A, b], [c, 0]] has degree n - ρ), so ρ tells how many of a
    pencil's eigenvalues are finite.  ``A`` should be scaled to O(1) norm.
    Roundoff in c A^k b is ~k n ε |c||A|^k|b| ≈ 1e-14 here; ``tolerance``
    keeps a 100× margin, and couplings weaker than it put their zeros
    beyond 1e4 ω_s, outside any lumped model.
    """
    v = b.astype(float)
    norm_a = max(np.linalg.norm(A, 2), 1e-300)
    size = np.linalg.norm(c) * np.linalg.norm(b)
    for k in range(1, A.shape[0] + 1):
        if abs(c @ v) > tolerance * size * norm_a ** (k - 1):
            return k
        v = A @ v
    return A.shape[0]


def _smallest(z: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` eigenvalues of smallest magnitude.

    Infinite eigenvalues in Jordan chains of length k are perturbed by
    roundoff to finite values of size ~ε^(-1/k), so whatever exceeds the
    known number of finite zeros is the largest of them.
    """
    if count >= z.size:
        return z
    return z[np.argsort(np.abs(z))[: max(count, 0)]]
