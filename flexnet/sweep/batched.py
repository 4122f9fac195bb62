"""The batched core: the channel data a structural point fixes, the mass
matrices of a batch of points, and the dynamics of a whole batch in single
LAPACK calls (:func:`analyze_chunk`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis import class_counts, classify_batch, discriminant_batch, modal_zeros_batch
from ..errors import ModelError
from ..expressions import evaluate_array
from ..mechanism import Mechanism
from .roles import _names

__all__ = [
    "ChannelGroup",
    "analyze_chunk",
    "batched_modes",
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


def analyze_chunk(
    K: np.ndarray, M: np.ndarray, Q: np.ndarray, c: np.ndarray, shapes: bool = False
) -> dict[str, np.ndarray]:
    """Dynamics of a batch of models: masses M (P × n × n) with K (n × n, or
    P × n × n), input vectors Q and output rows c (n, or P × n).

    Modes by :func:`batched_modes`; zeros in u = s² from the minimal modal
    form of :func:`flexnet.analysis.zeros` by
    :func:`flexnet.analysis.modal_zeros_batch`, classified by
    :func:`flexnet.analysis.classify_batch` (the rules and tolerances of the
    single-point analysis).  Points the batch cannot take (repeated
    eigenvalues, c M⁻¹ Q ≈ 0, an identically zero channel) go through
    :func:`flexnet.analysis.zeros` one by one.  ``mmp`` counts invariant
    zeros: a zero cancelling an uncontrollable or unobservable mode is an
    MMP pair.

    Returns
    -------
    dict
        ``frequencies_hz`` (P × n), ``cnmp``, ``rnmp``, ``mmp``,
        ``indeterminate`` (zero counts, P), ``zero_channel`` (bool, P),
        ``discriminant`` (scaled D, P; NaN unless n = 4),
        ``discriminant_reliable`` (bool), ``phase_drop_deg``, and ``shapes``
        (P × n × n, unit-norm) on request.
    """
    w2, phi = batched_modes(K, M)
    out: dict[str, np.ndarray] = {"frequencies_hz": np.sqrt(w2) / (2 * np.pi)}
    c_rows, Q_rows = np.broadcast_to(c, phi.shape[:2]), np.broadcast_to(Q, phi.shape[:2])
    observed, excited = np.einsum("pi,pij->pj", c_rows, phi), np.einsum("pij,pi->pj", phi, Q_rows)
    u, done = modal_zeros_batch(w2, observed, excited)
    counts = class_counts(classify_batch(u, w2.max(axis=1)))
    cancelled = u.shape[1] - np.isfinite(u).sum(axis=1)  # retained modes k give k - 1 zeros
    out["cnmp"] = counts["CNMP"]
    out["rnmp"] = counts["RNMP"]
    out["mmp"] = counts["MMP"] + 2 * cancelled
    out["indeterminate"] = counts["indeterminate"]
    out["zero_channel"] = np.zeros(u.shape[0], bool)
    n = w2.shape[1]
    if n == 4:
        out["discriminant"], out["discriminant_reliable"] = discriminant_batch(observed * excited, w2)
    else:
        out["discriminant"], out["discriminant_reliable"] = (
            np.full(u.shape[0], np.nan),
            np.zeros(u.shape[0], bool),
        )
    for p in np.flatnonzero(~done):
        _classify_singular_point(out, p, np.broadcast_to(K, M.shape)[p], M[p], Q_rows[p], c_rows[p])
    out["phase_drop_deg"] = 180.0 * (out["cnmp"] + out["rnmp"])
    if shapes:
        out["shapes"] = phi / np.linalg.norm(phi, axis=1, keepdims=True)
    return out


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
        M = mass_matrices(group, masses[start : start + chunk])
        parts.append(analyze_chunk(group.K, M, group.Q, group.c, shapes))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
