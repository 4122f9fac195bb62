"""The batched core: the channel data a structural point fixes, the mass
matrices of a batch of points, and the dynamics of a whole batch in single
LAPACK calls (:func:`analyze_chunk`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis import class_counts, classify_batch, discriminant_batch, modal_zeros_batch
from ..errors import ModelError
from ..expressions import evaluate_array
from ..limits import max_band_batch, rhp_zeros_from_u
from ..mechanism import Mechanism
from ..transmission import channel_matrices, mimo_zeros_batch, transmission_zeros
from .roles import _names

__all__ = [
    "ChannelGroup",
    "analyze_chunk",
    "batched_modes",
    "channel_vectors",
    "channel_shapes",
    "mass_matrices",
    "assemble_masses",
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


Channel = str | Sequence[str]


def channel_vectors(model, input: Channel, output: Channel) -> tuple[np.ndarray, np.ndarray]:
    """Q and c of a channel: vectors (n) for one input and one output; Q (n × p)
    and C (p × n) for a square set of names (checked by
    :func:`flexnet.transmission.channel_matrices`)."""
    if isinstance(input, str) and isinstance(output, str):
        return model.input_vector(input), model.output_row(output)
    inputs = [input] if isinstance(input, str) else list(input)
    outputs = [output] if isinstance(output, str) else list(output)
    return channel_matrices(model, inputs, outputs)


def _group(mech: Mechanism, input: Channel, output: Channel, model=None) -> ChannelGroup:
    model = model or mech.linearize()
    names = list(mech.stages)
    coord_stage = np.array([names.index(c.rpartition(".")[0]) for c in mech.coordinates])
    fields = [mech.spec.stages[n].mass for n in names]
    Q, c = channel_vectors(model, input, output)
    return ChannelGroup(model.K, model.C, Q, c, coord_stage, names, fields)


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


def batched_modes(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ω² [rad²/s²] (P × n, ascending) and mass-normalized shapes φ (P × n × n) [1/√kg].

    M = LLᵀ, L⁻¹KL⁻ᵀψ = ω²ψ, φ = L⁻ᵀψ, by batched Cholesky and eigh.  One
    batched inverse of the Cholesky factor replaces three triangular solves;
    the per-point check against scipy eigh (tests/test_sweep.py, 1e-9)
    covers its accuracy.
    """
    Linv = np.linalg.inv(np.linalg.cholesky(M))
    A = Linv @ K @ Linv.swapaxes(-1, -2)
    w2, psi = np.linalg.eigh(0.5 * (A + A.swapaxes(-1, -2)))
    return np.clip(w2, 0.0, None), Linv.swapaxes(-1, -2) @ psi


def mass_matrices(group: ChannelGroup, masses: np.ndarray) -> np.ndarray:
    """Mass matrices [kg] of a batch of points at one structural point, (P × n × n).

    M = Cᵀ diag(m) C (docs/theory.md §5) with m the mass of each coordinate's
    stage and C the group's velocity map.  ``masses`` are the stage masses
    [kg], (P × stages in ``group.stage_names`` order), the coefficients of
    the mass-only parameters (see :func:`assemble_masses`).  The one place
    the sweep assembles M: a mass model with more terms (beam mass, stage
    inertia) replaces this function and :func:`_stage_masses`.
    """
    coordinate_masses = np.asarray(masses)[:, group.coordinate_stage]
    return np.einsum("ci,pc,cj->pij", group.C, coordinate_masses, group.C)


def assemble_masses(
    mech: Mechanism, group: ChannelGroup, values: Mapping[str, np.ndarray], count: int
) -> np.ndarray:
    """M [kg] (P × n × n) for ``count`` points whose mass-only parameters take ``values``."""
    return mass_matrices(group, _stage_masses(mech, group, values, count))


def channel_shapes(Q: np.ndarray, c: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Q as (n × p) or (P × n × p) and c as (p × n) or (P × p × n): a vector (n) is one column or row."""
    Q, c = np.asarray(Q, float), np.asarray(c, float)
    return (Q.reshape(n, 1) if Q.ndim == 1 else Q), (c.reshape(1, n) if c.ndim == 1 else c)


def analyze_chunk(
    K: np.ndarray,
    M: np.ndarray,
    Q: np.ndarray,
    c: np.ndarray,
    shapes: bool = False,
    zeros: bool = False,
    limit: tuple[float, float] | None = None,
) -> dict[str, np.ndarray]:
    """Dynamics of a batch of models: masses M (P × n × n) with K (n × n, or
    P × n × n), inputs Q (n × p, P × n × p, or a vector n for p = 1) and
    outputs c (p × n, P × p × n, or a vector n).

    Modes by :func:`batched_modes`; zeros in u = s² from the minimal modal
    form of :func:`flexnet.analysis.zeros` (one channel,
    :func:`flexnet.analysis.modal_zeros_batch`) or of
    :func:`flexnet.transmission.transmission_zeros` (a square set of p
    channels, :func:`flexnet.transmission.mimo_zeros_batch`), classified by
    :func:`flexnet.analysis.classify_batch` (the rules and tolerances of the
    single-point analysis).  Points the batch cannot take (repeated
    eigenvalues, c M⁻¹ Q ≈ 0, an identically zero channel or a singular
    transfer matrix) go through the single-point function one by one.
    ``mmp`` counts invariant zeros: a zero cancelling an uncontrollable or
    unobservable mode is an MMP pair.

    Returns
    -------
    dict
        ``frequencies_hz`` (P × n), ``cnmp``, ``rnmp``, ``mmp``,
        ``indeterminate`` (zero counts, P), ``zero_channel`` (bool, P: no
        zeros are defined), ``discriminant`` (scaled D, P; NaN unless n = 4
        and p = 1), ``discriminant_reliable`` (bool), ``phase_drop_deg``
        (180° per right-half-plane zero), and on request the zeros ``u``
        (P × n-p, complex, rad²/s², NaN-padded; ``zeros=True``),
        ``shapes`` (P × n × n, unit-norm) and, with ``limit=(MS, ε)``,
        ``band_limit_hz`` (P): the largest band [Hz] with |S| ≤ ε and
        ‖S‖∞ ≤ MS the point's right-half-plane zeros allow
        (:func:`flexnet.limits.max_band_batch`; NaN: not limited).
    """
    w2, phi = batched_modes(K, M)
    points, n = w2.shape
    out: dict[str, np.ndarray] = {"frequencies_hz": np.sqrt(w2) / (2 * np.pi)}
    Q, c = channel_shapes(Q, c, n)
    CP, PQ = c @ phi, phi.swapaxes(-1, -2) @ Q  # CΦ (P × p × n), ΦᵀQ (P × n × p)
    p = CP.shape[1]
    if p == 1:
        u, done = modal_zeros_batch(w2, CP[:, 0], PQ[:, :, 0])
    else:
        u, done = mimo_zeros_batch(w2, CP, PQ)
    counts = class_counts(classify_batch(u, w2.max(axis=1)))
    cancelled = u.shape[1] - np.isfinite(u).sum(axis=1)  # each retained mode beyond p gives one zero
    out["cnmp"] = counts["CNMP"]
    out["rnmp"] = counts["RNMP"]
    out["mmp"] = counts["MMP"] + 2 * cancelled
    out["indeterminate"] = counts["indeterminate"]
    out["zero_channel"] = np.zeros(points, bool)
    out["u"] = u
    if n == 4 and p == 1:
        out["discriminant"], out["discriminant_reliable"] = discriminant_batch(CP[:, 0] * PQ[:, :, 0], w2)
    else:
        out["discriminant"], out["discriminant_reliable"] = np.full(points, np.nan), np.zeros(points, bool)
    Ks = np.broadcast_to(K, M.shape)
    Qs, cs = np.broadcast_to(Q, (points, *Q.shape[-2:])), np.broadcast_to(c, (points, *c.shape[-2:]))
    for k in np.flatnonzero(~done):
        _classify_singular_point(out, k, Ks[k], M[k], Qs[k], cs[k])
    out["phase_drop_deg"] = 180.0 * (out["cnmp"] + out["rnmp"])
    if limit is not None:
        codes = classify_batch(out["u"], w2.max(axis=1))
        out["band_limit_hz"] = max_band_batch(rhp_zeros_from_u(out["u"], codes), *limit)
    if shapes:
        out["shapes"] = phi / np.linalg.norm(phi, axis=1, keepdims=True)
    if not zeros:
        del out["u"]
    return out


def _classify_singular_point(out: dict, k: int, K, M, Q, c) -> None:
    """Zero classes of one point the batched pencil cannot take (Q n × p, c p × n),
    through :func:`flexnet.analysis.zeros` (p = 1) or
    :func:`flexnet.transmission.transmission_zeros`, which count only finite
    transmission zeros; cancelled modes are added back as MMP pairs to match
    the invariant-zero counts of the batch.  Where no zeros are defined (an
    identically zero channel, a singular transfer matrix) the counts are 0,
    ``zero_channel`` is set and D is undefined."""
    from ..analysis import zeros
    from ..linear import LinearModel

    n, p = K.shape[0], Q.shape[1]
    inputs = {f"in{j}": Q[:, j] for j in range(p)}
    outputs = {f"out{j}": c[j] for j in range(p)}
    model = LinearModel(M, K, np.eye(n), [], [f"z{i}" for i in range(n)], inputs, outputs)
    try:
        z = zeros(model, "in0", "out0") if p == 1 else transmission_zeros(model, list(inputs), list(outputs))
    except ModelError:
        for key in ("cnmp", "rnmp", "mmp", "indeterminate"):
            out[key][k] = 0
        out["zero_channel"][k] = True
        out["discriminant"][k] = np.nan
        out["discriminant_reliable"][k] = False
        return
    out["cnmp"][k] = z.classes["CNMP"]
    out["rnmp"][k] = z.classes["RNMP"]
    out["mmp"][k] = z.classes["MMP"] + 2 * len(z.cancellations)
    out["indeterminate"][k] = z.classes["indeterminate"]
    out["u"][k] = np.nan
    out["u"][k, : z.u.size] = z.u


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
    input: Channel,
    output: Channel,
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
        M = mass_matrices(group, masses[start : start + chunk])
        parts.append(analyze_chunk(group.K, M, group.Q, group.c, shapes))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
