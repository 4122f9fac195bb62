"""Transmission zeros of square MIMO channels of the undamped model.

For p inputs (columns of Q, n × p) and p outputs (rows of C, p × n) the
transmission zeros in u = s² are the u at which the p × p transfer matrix
G(u) = C (K + uM)⁻¹ Q loses rank: the finite eigenvalues of the structured
pencil

    [[K + u M,  Q],
     [C,        0]]

restricted to its controllable and observable part.  With mass-normalized
modes Φ the congruence diag(Φᵀ, I) · pencil · diag(Φ, I) turns it into the
modal pencil [[Ω² + uI, ΦᵀQ], [CΦ, 0]] (Ω² = diag ωⱼ²), whose uncontrollable
or unobservable modes are removed exactly: every cluster of repeated
eigenvalues contributes a residue matrix Rⱼ = CΦⱼΦⱼᵀQ (p × p), and keeps
rank(Rⱼ) states (its singular vectors), so G(u) = Σⱼ Rⱼ/(u + ωⱼ²) is
realized minimally.  The pencil is then deflated as the SISO one of
:func:`flexnet.analysis.pencil_zeros` — to N_Bᵀ(Ω² + uI)N_C with
orthonormal complements N_B of range(B) and N_C of the row space of C — and
solved by QZ; zeros are never computed through polynomial coefficients.
For p = 1 this is the pencil of :func:`flexnet.analysis.zeros`.

The classes (MMP, RMP/RNMP, CMP/CNMP, indeterminate) are those of
:func:`flexnet.analysis.classify_u`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from flexnet.analysis.channel_zeros import (
    CANCELLATION_TOLERANCE,
    REGULAR_COSINE,
    ZERO_RESIDUE,
    _clusters,
    _has_cluster,
    split_band,
)
from flexnet.analysis.classes import _s_from_u, classify_u
from flexnet.analysis.modal import Modes, modes
from flexnet.analysis.pencil import orthogonal_complement, pencil_zeros
from flexnet.errors import ModelError
from flexnet.model.linear import LinearModel

__all__ = [
    "TransmissionZeros",
    "transmission_zeros",
    "channel_matrices",
    "mimo_zeros_batch",
    "FrequencyResponseMatrix",
    "frequency_response_matrix",
    "RANK_TOLERANCE",
]

#: Singular value ratio σ_min/σ_max of Q (or C, or G(u) at a generic u)
#: below which it is rank deficient.  Distinct actuators and sensors give
#: ratios of 1e-3 or more; an exactly repeated or opposite one gives roundoff.
RANK_TOLERANCE = 1e-10


@dataclass
class TransmissionZeros:
    """Transmission zeros of a square MIMO channel of the undamped model.

    Attributes
    ----------
    inputs, outputs
        Channel names (p of each).
    u
        Zeros in u = s² [rad²/s²].
    zeros
        Zeros in s [rad/s] (±√u).
    classes
        Counts of ``MMP``, ``RMP``, ``RNMP``, ``CMP``, ``CNMP`` and
        ``indeterminate`` zeros (as :func:`flexnet.analysis.zeros`).
    labels
        One class label per u.
    cancellations
        Modes removed from the minimal realization (no input reaches them or
        no output sees them): ``{"mode", "frequency_hz", "reason"}``.
    frequencies_hz
        Natural frequencies [Hz].
    out_of_band
        Zeros s [rad/s] beyond :data:`flexnet.analysis.BAND_FACTOR` times the
        highest natural frequency: listed, not classified (as for one channel).
    """

    inputs: list[str]
    outputs: list[str]
    u: np.ndarray
    zeros: np.ndarray
    classes: dict[str, int]
    labels: list[str]
    cancellations: list[dict]
    frequencies_hz: np.ndarray
    notes: list[str] = field(default_factory=list)
    out_of_band: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def zeros_hz(self) -> np.ndarray:
        """Zeros s/2π [Hz]."""
        return self.zeros / (2 * np.pi)

    @property
    def rhp_zeros(self) -> int:
        """Zeros in the open right half plane (RNMP and CNMP)."""
        return self.classes["RNMP"] + self.classes["CNMP"]


def channel_matrices(
    model: LinearModel, inputs: Sequence[str], outputs: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Q (n × p) and C (p × n) of a square channel set, checked.

    Raises
    ------
    ModelError
        If the set is not square, a name repeats, or Q or C is rank deficient
        (two inputs or outputs act along the same independent direction).
    """
    inputs, outputs = list(inputs), list(outputs)
    if len(inputs) != len(outputs):
        raise ModelError(
            f"transmission zeros need as many inputs as outputs, got {len(inputs)} inputs "
            f"({', '.join(inputs)}) and {len(outputs)} outputs ({', '.join(outputs)})"
        )
    for kind, names in (("input", inputs), ("output", outputs)):
        if len(set(names)) != len(names):
            raise ModelError(f"an {kind} is listed twice: {', '.join(names)}")
    Q = np.column_stack([model.input_vector(i) for i in inputs])
    C = np.vstack([model.output_row(o) for o in outputs])
    for kind, names, matrix in (("inputs", inputs, Q), ("outputs", outputs, C)):
        rank = _rank(matrix)
        if rank < len(names):
            raise ModelError(
                f"the {kind} {', '.join(names)} are linearly dependent on the independent coordinates "
                f"({'Q' if kind == 'inputs' else 'C'} has rank {rank} < {len(names)}): "
                "the channel set has no transmission zeros"
            )
    return Q, C


def _rank(matrix: np.ndarray) -> int:
    sigma = np.linalg.svd(matrix, compute_uv=False)
    if sigma.size == 0 or sigma[0] == 0:
        return 0
    return int(np.sum(sigma > RANK_TOLERANCE * sigma[0]))


def _minimal_modal_realization(m: Modes, CP: np.ndarray, PQ: np.ndarray):
    """(ω², B, C, cancelled) of the minimal realization of Σⱼ Rⱼ/(u + ωⱼ²).

    ``CP`` = CΦ (p × n), ``PQ`` = ΦᵀQ (n × p).  Each cluster of repeated
    eigenvalues keeps rank(R) states, R = Σ over the cluster of CΦⱼΦⱼᵀQ, as
    R = (U√S)(√SVᵀ); singular values at or below :func:`_residue_floor` are
    roundoff.
    """
    w2 = m.omega**2
    floor = float(_residue_floor(CP[None], PQ[None])[0])
    kept_w2, blocks_b, blocks_c, cancelled = [], [], [], []
    for group in _clusters(w2):
        U, S, Vt = np.linalg.svd(CP[:, group] @ PQ[group, :])
        rank = int(np.sum(S > floor))
        root = np.sqrt(S[:rank])
        kept_w2 += [w2[group].mean()] * rank
        blocks_c.append(U[:, :rank] * root)
        blocks_b.append(root[:, None] * Vt[:rank])
        for i in group[rank:]:
            unseen = np.linalg.norm(CP[:, i]) <= np.sqrt(CANCELLATION_TOLERANCE) * np.abs(CP).max()
            reason = "unobservable" if unseen else "uncontrollable"
            if len(group) > 1:
                reason = "repeated eigenvalue (rank of the residue matrix below the multiplicity)"
            cancelled.append({"mode": i + 1, "frequency_hz": float(m.frequencies_hz[i]), "reason": reason})
    p = CP.shape[0]
    B = np.vstack(blocks_b) if blocks_b else np.zeros((0, p))
    C = np.hstack(blocks_c) if blocks_c else np.zeros((p, 0))
    return np.array(kept_w2), B, C, cancelled


def _residue_floor(CP: np.ndarray, PQ: np.ndarray) -> np.ndarray:
    """Residue size at or below which a mode is cancelled, per point [m/(N·s²)]:
    CANCELLATION_TOLERANCE × ‖CΦ‖₂‖ΦᵀQ‖₂ (the largest residue any mode could
    have), the SISO rule of :func:`flexnet.analysis.zeros` for p = 1 (the
    floor ZERO_RESIDUE/CANCELLATION_TOLERANCE there is 1)."""
    bound = np.linalg.norm(CP, ord=2, axis=(-2, -1)) * np.linalg.norm(PQ, ord=2, axis=(-2, -1))
    return np.maximum(
        CANCELLATION_TOLERANCE * max(1.0, ZERO_RESIDUE / CANCELLATION_TOLERANCE) * bound, 1e-300
    )


def _normal_rank(w2: np.ndarray, B: np.ndarray, C: np.ndarray) -> int:
    """Rank of G(u) = C(uI + Ω²)⁻¹B at two generic complex u (its rank almost everywhere)."""
    top = float(w2.max(initial=1.0))
    ranks = []
    for u in (top * (0.37 + 0.61j), top * (-1.3 + 0.17j)):
        ranks.append(_rank(C @ (B / (u + w2)[:, None])))
    return max(ranks)


def transmission_zeros(
    model: LinearModel, inputs: Sequence[str], outputs: Sequence[str]
) -> TransmissionZeros:
    """Transmission zeros of the undamped square channel set ``inputs`` → ``outputs``.

    See the module docstring for the pencil.  Infinite eigenvalues of the
    deflated pencil (C M⁻¹ Q singular) are set aside by the |β|/|α| test of
    :func:`flexnet.analysis.pencil_zeros`.

    Raises
    ------
    ModelError
        For a non-square or rank-deficient set, and for a set whose transfer
        matrix is singular at every frequency (normal rank below p: the
        pencil is singular and transmission zeros are not defined).

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.analysis.transmission import transmission_zeros
    >>> model = flexnet.load("mechanisms/xy_stage.yaml", Ymso=0.05).linearize()
    >>> z = transmission_zeros(model, ["Fx", "Fy"], ["Xms", "Yms"])
    >>> z.classes["CNMP"], z.u.size
    (0, 8)
    """
    Q, C = channel_matrices(model, inputs, outputs)
    p = Q.shape[1]
    m = modes(model)
    w2, B, Cm, cancelled = _minimal_modal_realization(m, C @ m.shapes, m.shapes.T @ Q)
    label = f"{', '.join(inputs)} → {', '.join(outputs)}"
    if w2.size < p or _normal_rank(w2, B, Cm) < p:
        raise ModelError(
            f"the transfer matrix of {label} is singular at every frequency (normal rank below {p}): "
            "the zero pencil is singular and transmission zeros are not defined"
        )
    u = pencil_zeros(np.diag(w2), -np.eye(w2.size), B, Cm) if w2.size > p else np.zeros(0, complex)
    scale = float((m.omega**2).max(initial=1.0))
    inside = np.isfinite(split_band(u[None], np.array([scale]))[0][0])
    far, u = u[~inside], u[inside]
    classes, labels = classify_u(u, scale)
    return TransmissionZeros(
        inputs=list(inputs),
        outputs=list(outputs),
        u=u,
        zeros=_s_from_u(u),
        classes=classes,
        labels=labels,
        cancellations=cancelled,
        frequencies_hz=m.frequencies_hz,
        out_of_band=_s_from_u(far),
    )


def mimo_zeros_batch(w2: np.ndarray, CP: np.ndarray, PQ: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Transmission zeros in u of many square channel sets, batched.

    Parameters
    ----------
    w2
        ω² [rad²/s²], ascending, (points × n).
    CP, PQ
        CΦ (points × p × n) and ΦᵀQ (points × n × p) of mass-normalized shapes.

    Returns
    -------
    u, done
        Zeros in u [rad²/s²], (points × n-p), NaN in unused slots, and which
        points were solved here: those with distinct eigenvalues, every mode
        reached by some input and seen by some output (the full modal form
        is then minimal) and C M⁻¹ Q = CΦΦᵀQ far from singular (σ_min >
        REGULAR_COSINE·‖CΦ‖₂‖ΦᵀQ‖₂: all n - p zeros finite), solved as
        eig(-(N_BᵀN_C)⁻¹N_BᵀΩ²N_C).  The others need
        :func:`transmission_zeros`.
    """
    points, p, n = CP.shape
    size = np.linalg.norm(CP, axis=1) * np.linalg.norm(PQ, axis=2)  # ‖Rⱼ‖ of each rank-one residue
    reached = np.all(size > _residue_floor(CP, PQ)[:, None], axis=1)
    # C M⁻¹ Q = CΦΦᵀQ against its largest possible size ‖CΦ‖₂‖ΦᵀQ‖₂ (for p = 1
    # the cosine of analysis.modal_zeros_batch): a small σ_min means some
    # direction has relative degree two or more, and its zeros are infinite.
    sigma = np.linalg.svd(CP @ PQ, compute_uv=False)
    bound = np.linalg.norm(CP, ord=2, axis=(-2, -1)) * np.linalg.norm(PQ, ord=2, axis=(-2, -1))
    well = sigma[:, -1] > REGULAR_COSINE * bound
    done = ~_has_cluster(w2) & reached & well & (n > p)
    u = np.full((points, max(n - p, 0)), np.nan, complex)
    rows = np.flatnonzero(done)
    if rows.size:
        Nb = orthogonal_complement(PQ[rows])
        Nc = orthogonal_complement(CP[rows].swapaxes(-1, -2))
        NbT = Nb.swapaxes(-1, -2)
        u[rows] = np.linalg.eigvals(np.linalg.solve(NbT @ Nc, -(NbT @ (w2[rows, :, None] * Nc))))
    return u, done


@dataclass
class FrequencyResponseMatrix:
    """G(j2πf) of a square channel set of the damped model.

    Attributes
    ----------
    f_hz
        Frequencies [Hz].
    response
        Complex G, each entry in its channel's unit (m/N, rad/(N m), …:
        :meth:`flexnet.model.quantities.Units.channels`), (frequencies × p outputs × p inputs).
    inputs, outputs
        Channel names (columns and rows of G).
    """

    f_hz: np.ndarray
    response: np.ndarray
    inputs: list[str]
    outputs: list[str]

    @property
    def singular_values(self) -> np.ndarray:
        """Singular values of G at each frequency [m/N when every entry is], (frequencies × p), descending."""
        return np.linalg.svd(self.response, compute_uv=False)

    def channel(self, output: int, input: int):
        """The SISO :class:`~flexnet.analysis.FrequencyResponse` of one entry of G."""
        from flexnet.analysis.response import FrequencyResponse

        return FrequencyResponse(
            f_hz=self.f_hz,
            response=self.response[:, output, input],
            input=self.inputs[input],
            output=self.outputs[output],
        )


def frequency_response_matrix(
    model: LinearModel,
    inputs: Sequence[str],
    outputs: Sequence[str],
    f_hz: np.ndarray | None = None,
    ratio: float | None = None,
) -> FrequencyResponseMatrix:
    """G(jω) = C (K - ω²M + jωD)⁻¹ Q of the damped model for a square channel set.

    Parameters
    ----------
    f_hz
        Frequencies [Hz]; default a log grid (400 per decade) from f₁/100 to
        100·fₙ with 161 extra points across ±40 half-power widths (ζfᵢ) of
        every mode, so lightly damped resonances are resolved.
    ratio
        Modal damping ratio overriding the model's.
    """
    Q, C = channel_matrices(model, inputs, outputs)
    D = model.damping_matrix(ratio)
    if f_hz is None:
        f_modes = modes(model).frequencies_hz
        zeta = ratio if ratio is not None else model.damping.get("ratio", 1e-3)
        low = max(f_modes[f_modes > 0].min(initial=1.0) / 100, 1e-6)
        high = 100 * max(f_modes.max(initial=1.0), low)
        near = [f * (1 + max(zeta, 1e-6) * np.linspace(-40, 40, 161)) for f in f_modes if f > 0]
        f_hz = np.unique(
            np.concatenate([np.geomspace(low, high, int(400 * np.log10(high / low)) + 1), *near])
        )
        f_hz = f_hz[f_hz > 0]
    f = np.asarray(f_hz, float)
    omega = 2 * np.pi * f
    G = np.empty((f.size, C.shape[0], Q.shape[1]), complex)
    for start in range(0, f.size, 2048):
        w = omega[start : start + 2048, None, None]
        dynamic = model.K[None] - w**2 * model.M[None] + 1j * w * D[None]
        G[start : start + 2048] = C @ np.linalg.solve(dynamic, np.broadcast_to(Q, (w.shape[0], *Q.shape)))
    return FrequencyResponseMatrix(f, G, list(inputs), list(outputs))
