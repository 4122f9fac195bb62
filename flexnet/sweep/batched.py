"""The batched core: the channel data a structural point fixes, the mass
matrices of a batch of points, and the dynamics of a whole batch in single
LAPACK calls (:func:`analyze_chunk`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis import REAL_TOLERANCE, ZERO_RESIDUE, _orthogonal_complement
from ..errors import ModelError
from ..expressions import evaluate_array
from ..mechanism import Mechanism
from .roles import _names

__all__ = [
    "ChannelGroup",
    "analyze_chunk",
    "stage_masses",
    "analyze_stage_masses",
    "MEMORY_BUDGET_BYTES",
]

#: Working memory a chunk may use [bytes]; keeps 10⁶-point XY studies far below 2 GB.
MEMORY_BUDGET_BYTES = 256 * 1024**2


def _chunk_size(n: int) -> int:
    per_point = 40 * n * n * 8 + 1
    return max(1, min(200_000, MEMORY_BUDGET_BYTES // per_point))


@dataclass
class ChannelGroup:
    """What a structural point fixes: K, C, Q, c and the stage→coordinate map."""

    K: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    c: np.ndarray
    coordinate_stage: np.ndarray  # stage index of each coordinate
    stage_names: list[str]
    mass_fields: list[Any]


def _group(mech: Mechanism, input: str, output: str, model=None) -> ChannelGroup:
    model = model or mech.linearize()
    names = list(mech.stages)
    coord_stage = np.array([names.index(c.rpartition(".")[0]) for c in mech.coordinates])
    fields = [mech.spec.stages[n].mass for n in names]
    return ChannelGroup(
        model.K, model.C, model.input_vector(input), model.output_row(output), coord_stage, names, fields
    )


def _stage_masses(
    mech: Mechanism, group: ChannelGroup, values: Mapping[str, np.ndarray], count: int
) -> np.ndarray:
    """Stage masses [kg], shape (points, stages), evaluated vectorized."""
    names: dict[str, np.ndarray] = {}
    raw = mech.spec.parameters
    for name in raw:  # parameters may use earlier ones
        names[name] = values[name] if name in values else np.full(count, mech.parameters[name])
    pending = [n for n in raw if n not in values and isinstance(raw[n], str) and _names(raw[n])]
    for name in pending:
        names[name] = np.broadcast_to(evaluate_array(raw[name], names), (count,))
    masses = np.column_stack(
        [np.broadcast_to(evaluate_array(f, names, "kg"), (count,)) for f in group.mass_fields]
    )
    if not np.all(masses > 0):
        raise ModelError("some sweep points give a non-positive stage mass")
    return masses


def analyze_chunk(
    K: np.ndarray, M: np.ndarray, Q: np.ndarray, c: np.ndarray, shapes: bool = False
) -> dict[str, np.ndarray]:
    """Dynamics of a batch of models: masses M (P × n × n) with K (n × n, or
    P × n × n), input vectors Q and output rows c (n, or P × n).

    Eigenproblems: M = LLᵀ, L⁻¹KL⁻ᵀψ = ω²ψ, φ = L⁻ᵀψ (batched Cholesky and
    eigh).  Zeros in u = s²: the deflated pencil of
    :func:`flexnet.analysis.pencil_zeros`, N_Qᵀ(K + uM)N_c, solved as the
    batched eigenvalues of -(N_QᵀMN_c)⁻¹N_QᵀKN_c.  Invariant zeros are
    counted (a zero cancelling an unobservable mode is an MMP pair).

    Returns
    -------
    dict
        ``frequencies_hz`` (P × n), ``cnmp``, ``rnmp``, ``mmp``,
        ``indeterminate`` (zero counts, P), ``discriminant`` (scaled D, P; NaN
        unless n = 4), ``discriminant_reliable`` (bool), ``phase_drop_deg``,
        and ``shapes`` (P × n × n, unit-norm) on request.
    """
    # one batched inverse of the Cholesky factor instead of three triangular solves; the
    # per-point check against scipy eigh (tests/test_sweep.py, 1e-9) covers its accuracy
    Linv = np.linalg.inv(np.linalg.cholesky(M))
    A = Linv @ K @ Linv.swapaxes(-1, -2)
    w2, psi = np.linalg.eigh(0.5 * (A + A.swapaxes(-1, -2)))
    phi = Linv.swapaxes(-1, -2) @ psi
    w2 = np.clip(w2, 0.0, None)
    out: dict[str, np.ndarray] = {"frequencies_hz": np.sqrt(w2) / (2 * np.pi)}
    if Q.ndim == 1 and c.ndim == 1:
        Nb, Nc = _orthogonal_complement(Q), _orthogonal_complement(c)
        NbT = Nb.T
    else:
        Nb, Nc = _complements(np.broadcast_to(Q, M.shape[:2])), _complements(np.broadcast_to(c, M.shape[:2]))
        NbT = Nb.swapaxes(-1, -2)
    Kr = NbT @ K @ Nc
    Mr = NbT @ M @ Nc  # broadcast matmul: far faster than a three-operand einsum
    c_rows, Q_rows = np.broadcast_to(c, phi.shape[:2]), np.broadcast_to(Q, phi.shape[:2])
    observed, excited = np.einsum("pi,pij->pj", c_rows, phi), np.einsum("pij,pi->pj", phi, Q_rows)
    residue = observed * excited
    # G ≡ 0 where every residue is roundoff (the rule of flexnet.analysis): set aside, like
    # points whose deflated mass pencil is singular, for the per-point path
    silent = np.abs(residue).max(axis=1) <= ZERO_RESIDUE * np.linalg.norm(observed, axis=1) * np.linalg.norm(
        excited, axis=1
    )
    regular = _regular(Mr) & ~silent
    u = np.full(Mr.shape[:2], np.nan, complex)
    if regular.any():
        u[regular] = np.linalg.eigvals(-np.linalg.solve(Mr[regular], np.broadcast_to(Kr, Mr.shape)[regular]))
    valid = np.isfinite(u)
    size = np.abs(u)
    real = valid & (np.abs(u.imag) <= REAL_TOLERANCE * size)
    exactly_real = valid & (u.imag == 0)
    scale = w2.max(axis=1, keepdims=True)
    origin = valid & (size <= 1e-12 * scale)
    complex_pair = valid & ~real & ~origin
    ordered = np.sort(np.where(exactly_real, u.real, np.inf), axis=1)
    with np.errstate(invalid="ignore"):
        gaps = np.diff(ordered, axis=1)
    close = np.isfinite(gaps) & (np.abs(gaps) <= 2 * REAL_TOLERANCE * np.abs(ordered[:, 1:]))
    indeterminate = 2 * (real & ~exactly_real & ~origin).sum(axis=1) + 4 * close.sum(axis=1)
    out["cnmp"] = complex_pair.sum(axis=1)
    out["rnmp"] = (exactly_real & ~origin & (u.real > 0)).sum(axis=1)
    out["mmp"] = 2 * ((exactly_real & (u.real < 0)) | origin).sum(axis=1)
    out["indeterminate"] = indeterminate
    out["zero_channel"] = np.zeros(u.shape[0], bool)
    out["discriminant"], out["discriminant_reliable"] = _batched_discriminant(residue, w2)
    for p in np.flatnonzero(~regular):
        _classify_singular_point(out, p, np.broadcast_to(K, M.shape)[p], M[p], Q_rows[p], c_rows[p])
    out["phase_drop_deg"] = 180.0 * (out["cnmp"] + out["rnmp"])
    if shapes:
        out["shapes"] = phi / np.linalg.norm(phi, axis=1, keepdims=True)
    return out


#: Hadamard ratio |det A| / Πᵢ‖aᵢ‖ ∈ [0, 1] of the deflated mass pencil below
#: which it counts as singular: the channel then has fewer finite zeros
#: (c M⁻¹ Q ≈ 0, relative degree above one in u) or none (G ≡ 0).
SINGULAR_RATIO = 1e-10


def _regular(Mr: np.ndarray) -> np.ndarray:
    """Points whose deflated mass pencil N_QᵀMN_c is safely invertible."""
    if Mr.shape[-1] == 0:
        return np.zeros(Mr.shape[0], bool)
    rows = np.prod(np.linalg.norm(Mr, axis=-1), axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.abs(np.linalg.det(Mr)) / rows
    return np.isfinite(ratio) & (ratio > SINGULAR_RATIO)


def _classify_singular_point(out: dict, p: int, K, M, Q, c) -> None:
    """Zero classes of one point the batched pencil cannot take, through the
    minimal modal form of :func:`flexnet.analysis.zeros` (which counts only
    finite zeros); cancelled modes are added back as MMP pairs to match the
    invariant-zero counts of the batch.  An identically zero channel has no
    zeros: its counts are 0, ``zero_channel`` is set and D is undefined."""
    from ..analysis import zeros
    from ..linear import LinearModel

    n = K.shape[0]
    model = LinearModel(M, K, np.eye(n), [], [f"z{i}" for i in range(n)], {"in": Q}, {"out": c})
    try:
        z = zeros(model, "in", "out")
    except ModelError:
        for key in ("cnmp", "rnmp", "mmp", "indeterminate"):
            out[key][p] = 0
        out["zero_channel"][p] = True
        out["discriminant"][p] = np.nan
        out["discriminant_reliable"][p] = False
        return
    out["cnmp"][p] = z.classes["CNMP"]
    out["rnmp"][p] = z.classes["RNMP"]
    out["mmp"][p] = z.classes["MMP"] + 2 * len(z.cancellations)
    out["indeterminate"][p] = z.classes["indeterminate"]


def _complements(v: np.ndarray) -> np.ndarray:
    """Orthonormal bases (P × n × n-1) of the spaces orthogonal to each row of
    ``v`` (P × n): the trailing columns of the Householder reflector that maps
    v to a multiple of e₀."""
    u = np.array(v, float)
    norm = np.linalg.norm(u, axis=1)
    u[norm == 0, 0] = 1.0  # a zero row (an empty channel) gets any basis; such points are set aside
    u[:, 0] += np.where(u[:, 0] >= 0, 1.0, -1.0) * np.linalg.norm(u, axis=1)
    H = np.eye(u.shape[1]) - 2 * u[:, :, None] * u[:, None, :] / np.einsum("pi,pi->p", u, u)[:, None, None]
    return H[:, :, 1:]


def _batched_discriminant(residue: np.ndarray, w2: np.ndarray):
    """Scaled D of eq. (8) per point (see :func:`flexnet.analysis.discriminant`)."""
    P, n = residue.shape
    if n != 4:
        return np.full(P, np.nan), np.zeros(P, bool)
    with np.errstate(invalid="ignore", divide="ignore"):  # a silent channel: D undefined (NaN)
        b = residue / np.abs(residue).max(axis=1, keepdims=True)
        w = w2 / w2.max(axis=1, keepdims=True)
    others = np.stack([np.delete(w, i, axis=1) for i in range(4)], axis=1)  # P × 4 × 3
    e1 = others.sum(axis=2)
    e2 = others[..., 0] * others[..., 1] + others[..., 0] * others[..., 2] + others[..., 1] * others[..., 2]
    e3 = others.prod(axis=2)
    b3, b2, b1, b0 = b.sum(axis=1), (b * e1).sum(axis=1), (b * e2).sum(axis=1), (b * e3).sum(axis=1)
    terms = np.stack(
        [18 * b3 * b2 * b1 * b0, -4 * b2**3 * b0, b2**2 * b1**2, -4 * b3 * b1**3, -27 * b3**2 * b0**2]
    )
    value = terms.sum(axis=0)
    reliable = np.abs(value) > 1e3 * np.finfo(float).eps * np.abs(terms).sum(axis=0)
    return value, reliable


# ------------------------------------------------- stage-mass batches
def stage_masses(mech: Mechanism, values: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
    """Stage masses [kg], shape (points, stages in ``mech.stages`` order).

    ``values`` maps mass-only parameters to arrays of equal length (one point
    each); without it, the file's masses as one row.
    """
    values = {k: np.atleast_1d(np.asarray(v, float)) for k, v in (values or {}).items()}
    count = max((v.size for v in values.values()), default=1)
    names = list(mech.stages)
    fields = [mech.spec.stages[n].mass for n in names]
    group = ChannelGroup(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, int), names, fields)
    return _stage_masses(mech, group, values, count)


def analyze_stage_masses(
    mech: Mechanism,
    input: str,
    output: str,
    masses: np.ndarray,
    shapes: bool = False,
    chunk_size: int | None = None,
    group: ChannelGroup | None = None,
) -> dict[str, np.ndarray]:
    """Analyse the channel at ``mech``'s structural point for many stage-mass sets.

    Parameters
    ----------
    masses
        Stage masses [kg], shape (points, stages in ``mech.stages`` order):
        set directly, independent of the file's mass expressions.
    group
        A precomputed :func:`_group` of ``mech`` (skips the linearization).

    Returns
    -------
    dict
        As :func:`analyze_chunk`, one entry per row of ``masses``.
    """
    masses = np.atleast_2d(np.asarray(masses, float))
    group = group or _group(mech, input, output)
    if masses.shape[1] != len(group.stage_names):
        raise ModelError(f"expected {len(group.stage_names)} stage masses per point, got {masses.shape[1]}")
    if not np.all(masses > 0):
        raise ModelError("some mass samples are not positive")
    chunk = chunk_size or _chunk_size(mech.dof)
    parts = []
    for start in range(0, masses.shape[0], chunk):
        coord_m = masses[start : start + chunk][:, group.coordinate_stage]
        M = np.einsum("ci,pc,cj->pij", group.C, coord_m, group.C)
        parts.append(analyze_chunk(group.K, M, group.Q, group.c, shapes))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
