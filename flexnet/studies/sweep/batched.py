"""The batched core: the channel data a structural point fixes, the mass
matrices of a batch of points, and the dynamics of a whole batch in single
LAPACK calls (:func:`analyze_chunk`)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse.csgraph import connected_components

from flexnet.analysis.channel_zeros import modal_zeros_batch, relative_degree_batch, split_band
from flexnet.analysis.classes import class_counts, classify_batch, discriminant_batch
from flexnet.analysis.limits import max_band_batch, rhp_zeros_from_u
from flexnet.analysis.transmission import channel_matrices, mimo_zeros_batch, transmission_zeros
from flexnet.errors import ModelError
from flexnet.format.expressions import evaluate_array
from flexnet.model.mechanism import Mechanism
from flexnet.studies.sweep.roles import _names

__all__ = [
    "ChannelGroup",
    "analyze_chunk",
    "batched_modes",
    "batched_eigenvalues",
    "decoupled_blocks",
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
    """What a structural point fixes: K, C, Q, c, and the mass model.

    The mass matrix is linear in the mass fields (docs/theory.md, "The beams'
    own mass"):

        M = Cᵀ diag(m_coordinate) C + Σₑ μₑ Bₑ,

    with m_coordinate the mass [kg] (x, y) or inertia [kg m²] (θ) of each
    coordinate's stage, and for every element with a mass field (a
    parallelogram's ``beam_mass``, a beam's ``density``) μₑ its value and
    Bₑ = Cᵀ Sₑᵀ Mₑ Sₑ C its mass per unit value at the group's operating point.
    """

    K: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    c: np.ndarray
    coordinate_field: np.ndarray  # index into ``mass_fields`` of each coordinate's mass or inertia
    stage_names: list[str]
    mass_fields: list[Any]  # stage masses (one per stage, in order), then inertias of rotating stages
    field_units: list[str] = field(default_factory=list)
    element_fields: list[Any] = field(default_factory=list)  # expressions μₑ
    element_units: list[str] = field(default_factory=list)
    element_basis: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))  # Bₑ (T × n × n)


Channel = str | Sequence[str]


def channel_vectors(model, input: Channel, output: Channel) -> tuple[np.ndarray, np.ndarray]:
    """Q and c of a channel: vectors (n) for one input and one output; Q (n × p)
    and C (p × n) for a square set of names (checked by
    :func:`flexnet.analysis.transmission.channel_matrices`)."""
    if isinstance(input, str) and isinstance(output, str):
        return model.input_vector(input), model.output_row(output)
    inputs = [input] if isinstance(input, str) else list(input)
    outputs = [output] if isinstance(output, str) else list(output)
    return channel_matrices(model, inputs, outputs)


def _stage_fields(mech: Mechanism) -> tuple[list[Any], list[str], np.ndarray]:
    """The stage mass fields (every stage's mass, then the inertia of each rotating
    stage), their units, and the field of each coordinate."""
    names = list(mech.stages)
    fields = [mech.spec.stages[n].mass for n in names]
    units = ["kg"] * len(names)
    inertia: dict[tuple[str, str], int] = {}
    for n in names:
        if mech.stages[n].rotates:
            for axis, value in _inertia_fields(mech, n):
                inertia[n, axis] = len(fields)
                fields.append(value)
                units.append("kg*m^2")
    index = []
    for coordinate in mech.coordinates:
        stage, _, axis = coordinate.rpartition(".")
        index.append(inertia[stage, axis] if (stage, axis) in inertia else names.index(stage))
    return fields, units, np.array(index, int)


def _inertia_fields(mech: Mechanism, stage: str) -> list[tuple[str, Any]]:
    """(rotation axis, inertia field) of a rotating stage: its one inertia in the
    plane, its principal values in space (a sweep's mass matrix is diagonal over
    the stages' coordinates, so products of inertia are refused)."""
    raw, rotations = mech.spec.stages[stage].inertia, mech.data.space.rotations
    if len(rotations) == 1:
        return [(rotations[0], raw)]
    J = mech.stages[stage].inertia
    if any(J[i][j] for i in range(3) for j in range(3) if i != j):
        raise ModelError(
            f"stage `{stage}`: sweeps take a stage's inertia as three principal values about x, y, z; "
            "its inertia matrix has products of inertia"
        )
    diagonal = [raw[k] if isinstance(raw[k], (int, float, str)) else raw[k][k] for k in range(3)]
    return list(zip(rotations, diagonal))


def _mass_elements(mech: Mechanism, swept: set[str]) -> list[tuple[int, Any, str]]:
    """(position, mass field, unit) of the elements whose beams have mass here or
    whose mass field uses a swept parameter (``swept``)."""
    chosen = []
    for k, e in enumerate(mech.assembly.elements):
        if e.mass_field is None:
            continue
        entry = _spec_entry(mech, e)
        value = getattr(entry, e.mass_field, None) if entry is not None else None
        if value is None or not (e.mass_value or _uses(mech, value) & swept):
            continue
        chosen.append((k, value, e.mass_unit))
    return chosen


def _element_terms(mech: Mechanism, model, chosen: list) -> tuple[list[Any], list[str], np.ndarray]:
    """The mass fields of the ``chosen`` elements (:func:`_mass_elements`) and their
    basis matrices Bₑ = Cᵀ Sₑᵀ Mₑ Sₑ C at the model's operating point."""
    assembly, q = mech.assembly, model.operating_point.q
    if not chosen:
        return [], [], np.zeros((0, model.dof, model.dof))
    blocks = assembly.element_mass_blocks(q)
    C = model.C
    basis = np.stack([C.T @ assembly.element_mass_term(q, blocks, k) @ C for k, _, _ in chosen])
    return [v for _, v, _ in chosen], [u for _, _, u in chosen], 0.5 * (basis + basis.swapaxes(1, 2))


def _uses(mech: Mechanism, value) -> set[str]:
    """The parameters a field's expression depends on, directly or through other parameters."""
    raw, found, stack = mech.spec.parameters, set(), list(_names(value) if isinstance(value, str) else ())
    while stack:
        name = stack.pop()
        if name not in found:
            found.add(name)
            stack.extend(_names(raw[name]) if isinstance(raw.get(name), str) else ())
    return found


def _spec_entry(mech: Mechanism, element):
    """The file entry an element was built from (``elements.3`` → the 4th entry)."""
    path = mech.data.origins.get(element.name)
    if mech.spec is None or path is None:
        return None
    return mech.spec.elements[int(path.rpartition(".")[2])]


@dataclass(frozen=True)
class MassModel:
    """What the mass matrix of every point of one mechanism is made of: the stage
    mass fields (:func:`_stage_fields`) and the elements with a mass field
    (:func:`_mass_elements`); shared by the groups of a path."""

    fields: list[Any]
    units: list[str]
    coordinate_field: np.ndarray
    elements: list[tuple[int, Any, str]]

    @classmethod
    def of(cls, mech: Mechanism, mass_parameters: set[str] | None = None) -> MassModel:
        return cls(*_stage_fields(mech), _mass_elements(mech, set(mass_parameters or ())))


def _group(
    mech: Mechanism,
    input: Channel,
    output: Channel,
    model=None,
    mass_parameters: set[str] | None = None,
    masses: MassModel | None = None,
) -> ChannelGroup:
    """The group of a structural point; ``mass_parameters`` are the mass-only
    parameters the sweep varies (elements whose mass they set get a basis matrix);
    ``masses`` gives what the mechanism's mass matrix is made of, when known."""
    model = model or mech.linearize()
    masses = masses or MassModel.of(mech, mass_parameters)
    fields, units, coordinate_field = masses.fields, masses.units, masses.coordinate_field
    element_fields, element_units, basis = _element_terms(mech, model, masses.elements)
    Q, c = channel_vectors(model, input, output)
    return ChannelGroup(
        K=model.K,
        C=model.C,
        Q=Q,
        c=c,
        coordinate_field=coordinate_field,
        stage_names=list(mech.stages),
        mass_fields=fields,
        field_units=units,
        element_fields=element_fields,
        element_units=element_units,
        element_basis=basis,
    )


def _evaluate_fields(
    mech: Mechanism, fields, units, values: Mapping[str, np.ndarray], count: int
) -> np.ndarray:
    """Field expressions evaluated for ``count`` points, (points × fields) [SI]."""
    names: dict[str, np.ndarray] = {}
    raw = mech.spec.parameters
    for name in raw:  # parameters may use earlier ones
        names[name] = values[name] if name in values else np.full(count, mech.parameters[name])
    pending = [n for n in raw if n not in values and isinstance(raw[n], str) and _names(raw[n])]
    for name in pending:
        names[name] = np.broadcast_to(evaluate_array(raw[name], names), (count,))
    if not fields:
        return np.zeros((count, 0))
    return np.column_stack(
        [np.broadcast_to(evaluate_array(f, names, unit), (count,)) for f, unit in zip(fields, units)]
    )


def _stage_masses(
    mech: Mechanism, group: ChannelGroup, values: Mapping[str, np.ndarray], count: int
) -> tuple[np.ndarray, np.ndarray]:
    """The mass fields of ``count`` points: stage masses and inertias (points ×
    stage fields) and element mass values (points × element fields), SI."""
    stage = _evaluate_fields(mech, group.mass_fields, group.field_units, values, count)
    if not np.all(stage > 0):
        raise ModelError("some sweep points give a non-positive stage mass or inertia")
    element = _evaluate_fields(mech, group.element_fields, group.element_units, values, count)
    if not np.all(element >= 0):
        raise ModelError("some sweep points give a negative beam mass or density")
    return stage, element


def decoupled_blocks(K: np.ndarray, M: np.ndarray) -> list[np.ndarray]:
    """The sets of coordinates that K and M couple: the connected components of
    the pattern of their nonzero entries, over every point of the batch (K n × n
    or P × n × n, M P × n × n).

    Only exact zeros separate two sets, so treating each set on its own changes no
    number: a planar mechanism in a three-dimensional file, symmetric about its
    mid-plane, has its in-plane and out-of-plane coordinates in two such sets at
    every in-plane operating point."""
    pattern = M.any(axis=0) if M.ndim == 3 else M != 0
    pattern = pattern | (K.any(axis=0) if K.ndim == 3 else K != 0)
    count, labels = connected_components(pattern, directed=False)
    return [np.flatnonzero(labels == k) for k in range(count)]


def batched_modes(K: np.ndarray, M: np.ndarray, factors: bool = False):
    """ω² [rad²/s²] (P × n, ascending) and mass-normalized shapes φ (P × n × n)
    [1/√kg]; with ``factors`` also (L⁻¹, L⁻¹KL⁻ᵀ).

    M = LLᵀ, L⁻¹KL⁻ᵀψ = ω²ψ, φ = L⁻ᵀψ, by batched Cholesky and eigh.  One
    batched inverse of the Cholesky factor replaces three triangular solves;
    the per-point check against scipy eigh (tests/test_sweep.py, 1e-9)
    covers its accuracy.  A diagonal M (stages on massless beams, no
    constraints) gives L⁻¹ = diag(1/√m) directly.  Coordinates that K and M do
    not couple (:func:`decoupled_blocks`) are solved block by block: the same
    modes, at the cost of the blocks' sizes (Σ nᵦ³ instead of n³).
    """
    blocks = decoupled_blocks(K, M)
    if len(blocks) > 1:
        return _blockwise_modes(K, M, blocks, factors)
    n = M.shape[-1]
    if not np.any(M[:, ~np.eye(n, dtype=bool)]):
        scale = 1.0 / np.sqrt(np.diagonal(M, axis1=1, axis2=2))  # (P × n)
        A = scale[:, :, None] * K * scale[:, None, :]
        w2, psi = np.linalg.eigh(A)  # reads the lower triangle: A is symmetric to roundoff
        phi = scale[:, :, None] * psi
        Linv = None if not factors else scale[:, :, None] * np.eye(n)
    else:
        Linv, A = _whitened(K, M)
        w2, psi = np.linalg.eigh(A)  # reads the lower triangle: A is symmetric to roundoff
        phi = Linv.swapaxes(-1, -2) @ psi
    if factors:
        return np.clip(w2, 0.0, None), phi, (Linv, A)
    return np.clip(w2, 0.0, None), phi


def _whitened(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(L⁻¹, A = L⁻¹KL⁻ᵀ) with M = LLᵀ (P × n × n): A's eigenvalues are ω² [rad²/s²]."""
    Linv = np.linalg.inv(np.linalg.cholesky(M))
    return Linv, Linv @ K @ Linv.swapaxes(-1, -2)


def batched_eigenvalues(K: np.ndarray, M: np.ndarray) -> np.ndarray:
    """ω² [rad²/s²] (P × n, ascending) alone, without the shapes of :func:`batched_modes`."""
    return np.clip(np.linalg.eigvalsh(_whitened(K, M)[1]), 0.0, None)


def _blockwise_modes(K: np.ndarray, M: np.ndarray, blocks: list[np.ndarray], factors: bool):
    """:func:`batched_modes` of each decoupled block, assembled over all n
    coordinates and sorted by ω² at each point (the shapes zero outside their block)."""
    points, n = M.shape[0], M.shape[-1]
    w2 = np.empty((points, n))
    phi, Linv, A = np.zeros((points, n, n)), np.zeros((points, n, n)), np.zeros((points, n, n))
    start = 0
    for block in blocks:
        rows, modes = block[:, None], np.arange(start, start + block.size)
        K_b = K[..., rows, block]
        w2[:, modes], phi[:, rows, modes], (Linv[:, rows, block], A[:, rows, block]) = batched_modes(
            K_b, M[:, rows, block], factors=True
        )
        start += block.size
    order = np.argsort(w2, axis=1, kind="stable")
    w2, phi = np.take_along_axis(w2, order, axis=1), np.take_along_axis(phi, order[:, None, :], axis=2)
    return (w2, phi, (Linv, A)) if factors else (w2, phi)


def mass_matrices(group: ChannelGroup, masses) -> np.ndarray:
    """Mass matrices [kg, kg m, kg m²] of a batch of points at one structural point, (P × n × n).

    M = Cᵀ diag(m_coordinate) C + Σₑ μₑ Bₑ (see :class:`ChannelGroup`).
    ``masses`` is what :func:`_stage_masses` returns, or just the stage fields
    (points × stage fields) when no element carries mass.  The one place the
    sweep assembles M.
    """
    stage, element = masses if isinstance(masses, tuple) else (masses, None)
    coordinate_masses = np.asarray(stage, float)[:, group.coordinate_field]
    # the product of the single-point linearization, Cᵀ (m C), point by point in BLAS:
    # the same roundoff as there (a zero the channel has at the origin is roundoff
    # and its class depends on it)
    M = group.C.T @ (coordinate_masses[:, :, None] * group.C)
    if element is not None and element.shape[1]:
        n = M.shape[-1]
        M = M + (element @ group.element_basis.reshape(element.shape[1], n * n)).reshape(-1, n, n)
    return M


def assemble_masses(
    mech: Mechanism, group: ChannelGroup, values: Mapping[str, np.ndarray], count: int
) -> np.ndarray:
    """M (P × n × n) for ``count`` points whose mass-only parameters take ``values``."""
    return mass_matrices(group, _stage_masses(mech, group, values, count))


def channel_shapes(Q: np.ndarray, c: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Q as (n × p) or (P × n × p) and c as (p × n) or (P × p × n): a vector (n) is one column or row."""
    Q, c = np.asarray(Q, float), np.asarray(c, float)
    return (Q.reshape(n, 1) if Q.ndim == 1 else Q), (c.reshape(1, n) if c.ndim == 1 else c)


def _channel_coordinates(K: np.ndarray, M: np.ndarray, Q: np.ndarray, c: np.ndarray) -> np.ndarray | None:
    """The coordinates of the :func:`decoupled_blocks` that the channel's inputs Q
    (n × p or P × n × p) or outputs c (p × n or P × p × n) touch, ascending; None
    when they touch all of them (or none).  The other blocks' modes are
    uncontrollable and unobservable: each is a cancelled pole of the channel."""
    n = M.shape[-1]
    touched = np.any(Q.reshape(-1, n, Q.shape[-1]) != 0, axis=(0, 2))
    touched |= np.any(c.reshape(-1, c.shape[-2], n) != 0, axis=(0, 1))
    blocks = decoupled_blocks(K, M)
    kept = [block for block in blocks if touched[block].any()]
    if not kept or len(kept) == len(blocks):
        return None
    return np.sort(np.concatenate(kept))


def analyze_chunk(
    K: np.ndarray,
    M: np.ndarray,
    Q: np.ndarray,
    c: np.ndarray,
    shapes: bool = False,
    zeros: bool = False,
    limit: tuple[float, float] | None = None,
    rho: np.ndarray | int | None = None,
) -> dict[str, np.ndarray]:
    """Dynamics of a batch of models: masses M (P × n × n) with K (n × n, or
    P × n × n), inputs Q (n × p, P × n × p, or a vector n for p = 1) and
    outputs c (p × n, P × p × n, or a vector n).  ``rho`` is the relative
    degree of each point's channel (p = 1), computed here when not given.

    Modes by :func:`batched_modes`; zeros in u = s² from the minimal modal
    form of :func:`flexnet.analysis.zeros` (one channel,
    :func:`flexnet.analysis.modal_zeros_batch`) or of
    :func:`flexnet.analysis.transmission.transmission_zeros` (a square set of p
    channels, :func:`flexnet.analysis.transmission.mimo_zeros_batch`), classified by
    :func:`flexnet.analysis.classify_batch` (the rules and tolerances of the
    single-point analysis).  Points the batch cannot take (repeated
    eigenvalues, c M⁻¹ Q ≈ 0, an identically zero channel or a singular
    transfer matrix) go through the single-point function one by one.
    ``mmp`` counts invariant zeros: a zero cancelling an uncontrollable or
    unobservable mode is an MMP pair.  Blocks of coordinates that K and M do
    not couple to the channel's (:func:`decoupled_blocks`; in-plane and
    out-of-plane coordinates of a mechanism symmetric about its plane) give
    their frequencies alone, each of their modes such a cancelled pair.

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
        (:func:`flexnet.analysis.limits.max_band_batch`; NaN: not limited).
    """
    n = M.shape[-1]
    Q, c = channel_shapes(Q, c, n)
    full = (K, M, Q, c)
    channel = None if shapes or n == 4 else _channel_coordinates(K, M, Q, c)
    silent = np.zeros((M.shape[0], 0))
    if channel is not None:  # the modes of blocks the channel does not touch: frequencies alone
        others = np.setdiff1d(np.arange(n), channel)
        silent = batched_eigenvalues(K[..., others[:, None], others], M[:, others[:, None], others])
        K, M = K[..., channel[:, None], channel], M[:, channel[:, None], channel]
        Q, c = Q[..., channel, :], c[..., channel]
    w2, phi, factored = batched_modes(K, M, factors=True)
    points = w2.shape[0]
    every = np.sort(np.concatenate([w2, silent], axis=1), axis=1)
    scale = every[:, -1]  # the largest ω² of all modes, the scale of the zeros' classes
    out: dict[str, np.ndarray] = {"frequencies_hz": np.sqrt(every) / (2 * np.pi)}
    CP, PQ = c @ phi, phi.swapaxes(-1, -2) @ Q  # CΦ (P × p × n), ΦᵀQ (P × n × p)
    p = CP.shape[1]
    infinite = np.zeros(points, int)  # zeros at infinity beyond the first (relative degree - 1)
    if p == 1:
        if rho is None:
            rho = relative_degree_batch(K, M, Q[..., 0], c[..., 0, :], factored)
        rho = np.broadcast_to(np.asarray(rho, int), (points,))
        u, done = modal_zeros_batch(w2, CP[:, 0], PQ[:, :, 0], rho)
        infinite = rho - 1
    else:
        u, done = mimo_zeros_batch(w2, CP, PQ)
    # each retained mode beyond p gives one zero; each silent mode is cancelled
    cancelled = u.shape[1] - np.isfinite(u).sum(axis=1) - infinite + silent.shape[1]
    u, far = split_band(u, scale)
    counts = class_counts(classify_batch(u, scale))
    u = np.concatenate([u, np.full((points, silent.shape[1]), np.nan, complex)], axis=1)  # n - p slots
    out["cnmp"] = counts["CNMP"]
    out["rnmp"] = counts["RNMP"]
    out["mmp"] = counts["MMP"] + 2 * cancelled
    out["indeterminate"] = counts["indeterminate"]
    out["zero_channel"] = np.zeros(points, bool)
    out["out_of_band"] = far
    out["u"] = u
    if n == 4 and p == 1:
        out["discriminant"], out["discriminant_reliable"] = discriminant_batch(CP[:, 0] * PQ[:, :, 0], w2)
    else:
        out["discriminant"], out["discriminant_reliable"] = np.full(points, np.nan), np.zeros(points, bool)
    K, M, Q, c = full
    Ks = np.broadcast_to(K, M.shape)
    Qs, cs = np.broadcast_to(Q, (points, *Q.shape[-2:])), np.broadcast_to(c, (points, *c.shape[-2:]))
    for k in np.flatnonzero(~done):
        _classify_singular_point(out, k, Ks[k], M[k], Qs[k], cs[k])
    out["phase_drop_deg"] = 180.0 * (out["cnmp"] + out["rnmp"])
    if limit is not None:
        codes = classify_batch(out["u"], scale)
        out["band_limit_hz"] = max_band_batch(rhp_zeros_from_u(out["u"], codes), *limit)
    if shapes:
        out["shapes"] = phi / np.linalg.norm(phi, axis=1, keepdims=True)
    if not zeros:
        del out["u"]
    return out


#: Work below which a chunk is not split across threads (thread start-up and the
#: concatenation cost more than they save), in points × n³ (the batched
#: eigensolvers' cost): 4000 points of the 4-DOF SR4DOF.  Counted in points
#: alone, the chunks of a 20-coordinate mechanism (2000 points under
#: :data:`MEMORY_BUDGET_BYTES`) never reached it.
THREAD_MIN_WORK = 4000 * 4**3


def cores() -> int:
    """Cores this process may use (a chunk's linear algebra is split across them)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def analyze_chunk_threaded(K, M, Q, c, threads: int, **options) -> dict[str, np.ndarray]:
    """:func:`analyze_chunk` with the points split across ``threads`` threads.

    numpy's batched LAPACK calls release the GIL, so the slices run on
    separate cores.  Every point is computed by the same operations as in one
    call; LAPACK's kernels may round differently on differently aligned
    slices, so results agree with one call to roundoff (frequencies to
    1e-12 relative on sr4dof_beams; bit for bit on the SR4DOF), and a sweep is
    bit-reproducible for a given number of cores.
    """
    points = M.shape[0]
    if threads < 2 or points * M.shape[-1] ** 3 < THREAD_MIN_WORK:
        return analyze_chunk(K, M, Q, c, **options)
    from concurrent.futures import ThreadPoolExecutor

    bounds = np.linspace(0, points, threads + 1).astype(int)

    def part(a: int, b: int):
        def take(x):  # per-point K, Q and c are stacks (P × …); shared ones are not
            return x[a:b] if np.ndim(x) == 3 else x

        local = {k: (v[a:b] if np.ndim(v) and np.shape(v)[0] == points else v) for k, v in options.items()}
        return analyze_chunk(take(K), M[a:b], take(Q), take(c), **local)

    with ThreadPoolExecutor(max_workers=threads) as pool:
        parts = list(pool.map(lambda ab: part(*ab), zip(bounds[:-1], bounds[1:])))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _classify_singular_point(out: dict, k: int, K, M, Q, c) -> None:
    """Zero classes of one point the batched pencil cannot take (Q n × p, c p × n),
    through :func:`flexnet.analysis.zeros` (p = 1) or
    :func:`flexnet.analysis.transmission.transmission_zeros`, which count only finite
    transmission zeros; cancelled modes are added back as MMP pairs to match
    the invariant-zero counts of the batch.  Where no zeros are defined (an
    identically zero channel, a singular transfer matrix) the counts are 0,
    ``zero_channel`` is set and D is undefined."""
    from flexnet.analysis.channel_zeros import zeros
    from flexnet.model.linear import LinearModel

    n, p = K.shape[0], Q.shape[1]
    inputs = {f"in{j}": Q[:, j] for j in range(p)}
    outputs = {f"out{j}": c[j] for j in range(p)}
    model = LinearModel(
        M=M,
        K=K,
        C=np.eye(n),
        coordinates=[],
        independent=[f"z{i}" for i in range(n)],
        inputs=inputs,
        outputs=outputs,
    )
    try:
        z = zeros(model, "in0", "out0") if p == 1 else transmission_zeros(model, list(inputs), list(outputs))
    except ModelError:
        for key in ("cnmp", "rnmp", "mmp", "indeterminate", "out_of_band"):
            out[key][k] = 0
        out["zero_channel"][k] = True
        out["discriminant"][k] = np.nan
        out["discriminant_reliable"][k] = False
        return
    out["cnmp"][k] = z.classes["CNMP"]
    out["rnmp"][k] = z.classes["RNMP"]
    out["mmp"][k] = z.classes["MMP"] + 2 * len(z.cancellations)
    out["indeterminate"][k] = z.classes["indeterminate"]
    out["out_of_band"][k] = z.out_of_band.size // 2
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
    fields = [mech.spec.stages[n].mass for n in mech.stages]
    masses = _evaluate_fields(mech, fields, ["kg"] * len(fields), values, count)
    if not np.all(masses > 0):
        raise ModelError("some sweep points give a non-positive stage mass")
    return masses


def fields_from_stage_masses(mech: Mechanism, group: ChannelGroup, masses: np.ndarray):
    """Mass fields of points whose stage masses are set directly: the inertia of a
    rotating stage scales with its mass (the same body, heavier), element masses
    stay at the file's values."""
    nominal_stage, nominal_element = _stage_masses(mech, group, {}, 1)
    stages = len(group.stage_names)
    inertia_of = [group.stage_names.index(n) for n in group.stage_names if mech.stages[n].rotates]
    ratio = masses[:, inertia_of] / nominal_stage[:, inertia_of]
    stage = np.column_stack([masses, nominal_stage[:, stages:] * ratio])
    return stage, np.broadcast_to(nominal_element, (masses.shape[0], nominal_element.shape[1]))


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
        M = mass_matrices(group, fields_from_stage_masses(mech, group, masses[start : start + chunk]))
        parts.append(analyze_chunk_threaded(group.K, M, group.Q, group.c, cores(), shapes=shapes))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
