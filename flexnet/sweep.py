"""Batched parameter studies.

A sweep evaluates a channel's dynamics at many parameter points.  Points are
split by what they change:

* **structural** parameters (anything but stage masses: geometry,
  stiffnesses, the operating point) need a new operating point, velocity map
  C and stiffness K — solved once per distinct structural combination;
* **mass-only** parameters (referenced only by stage masses) change only
  M = Cᵀ diag(m) C, which is assembled for a whole chunk of points at once
  with numpy broadcasting.

Each chunk's eigenproblems and zero pencils are then solved by single batched
LAPACK calls (:func:`analyze_chunk`).  Chunks bound the memory and are the
unit of work of the backends (in-process, or Dask).
"""

from __future__ import annotations

import copy
import os
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .analysis import REAL_TOLERANCE, ZERO_RESIDUE, _orthogonal_complement
from .errors import ModelError
from .expressions import ExpressionError, evaluate_array, names_in
from .mechanism import Mechanism

__all__ = [
    "SweepResult",
    "ChannelGroup",
    "sweep",
    "analyze_chunk",
    "mass_only_parameters",
    "operating_only_parameters",
    "grid_points",
    "stage_masses",
    "analyze_stage_masses",
    "MEMORY_BUDGET_BYTES",
]

#: Working memory a chunk may use [bytes]; keeps 10⁶-point XY studies far below 2 GB.
MEMORY_BUDGET_BYTES = 256 * 1024**2

_NOT_NUMERIC = {
    "type",
    "name",
    "from",
    "to",
    "primary",
    "secondary",
    "reference",
    "stage",
    "coordinate",
    "held_by",
    "fixed",
    "label",
    "model",
    "modulus",
    "description",
    "independent",
    "count",
}


# ------------------------------------------------------------------ roles
def _numeric_leaves(tree: Any, path: str = ""):
    """(path, value) of every string leaf that may hold an expression."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            if key in _NOT_NUMERIC or (key in ("direction", "axis") and isinstance(value, str)):
                continue
            yield from _numeric_leaves(value, f"{path}.{key}" if path else str(key))
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            yield from _numeric_leaves(value, f"{path}.{i}")
    elif isinstance(tree, str):
        yield path, tree


def _names(value: str) -> set[str]:
    try:
        return names_in(value)
    except ExpressionError:
        return set()


def _parameter_roles(mech: Mechanism) -> dict[str, set[str]]:
    """For each parameter, which kinds of field depend on it (directly or
    through other parameters): ``mass`` (stage masses), ``operating``
    (the ``operating_point`` section) or ``structure`` (everything else)."""
    spec = mech.spec.model_dump(by_alias=True)
    params = spec.pop("parameters", {})
    uses = {p: _names(v) if isinstance(v, str) else set() for p, v in params.items()}
    roles: dict[str, set[str]] = {p: set() for p in params}
    for path, value in _numeric_leaves(spec):
        if path.startswith("stages.") and path.endswith(".mass"):
            role = "mass"
        elif path.startswith("operating_point."):
            role = "operating"
        else:
            role = "structure"
        stack = list(_names(value))
        seen: set[str] = set()
        while stack:
            name = stack.pop()
            if name in seen or name not in roles:
                continue
            seen.add(name)
            roles[name].add(role)
            stack.extend(uses.get(name, ()))
    return roles


def mass_only_parameters(mech: Mechanism) -> set[str]:
    """Parameters that only stage masses depend on (directly or through other parameters)."""
    return {p for p, r in _parameter_roles(mech).items() if r <= {"mass"}}


def operating_only_parameters(mech: Mechanism) -> set[str]:
    """Parameters that only the operating point (prescribed displacements, loads) depends on."""
    return {p for p, r in _parameter_roles(mech).items() if r == {"operating"}}


def grid_points(grid: Mapping[str, Iterable[float]]) -> dict[str, np.ndarray]:
    """Flatten a grid (first axis first, 'ij' order) into per-parameter point arrays."""
    axes = [np.asarray(list(v), float) for v in grid.values()]
    mesh = np.meshgrid(*axes, indexing="ij") if axes else []
    return {name: m.ravel() for name, m in zip(grid, mesh)}


# ------------------------------------------------------------ batched core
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
    from .analysis import zeros
    from .linear import LinearModel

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


# ------------------------------------------------------------------ result
@dataclass
class SweepResult:
    """Labelled results of a sweep.

    ``axes`` maps each grid parameter to its values (grid order, first axis
    first); arrays in ``data`` have shape ``shape`` (+ trailing mode axes).
    For random samples ``axes`` is ``{"sample": 0..N-1}`` and ``samples``
    holds the drawn parameter values.
    """

    mechanism: str
    input: str
    output: str
    axes: dict[str, np.ndarray]
    data: dict[str, np.ndarray]
    samples: dict[str, np.ndarray] = field(default_factory=dict)
    elapsed_s: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())

    @property
    def points(self) -> int:
        return int(np.prod(self.shape))

    def to_json(self) -> dict[str, Any]:
        """The JSON contract of ``flexnet sweep --json``."""
        disc = self.data["discriminant"]
        return {
            "mechanism": self.mechanism,
            "input": self.input,
            "output": self.output,
            "axes": {k: v.tolist() for k, v in self.axes.items()},
            "cnmp": self.data["cnmp"].tolist(),
            "discriminant": None if np.all(np.isnan(disc)) else np.where(np.isnan(disc), None, disc).tolist(),
            "phase_drop_deg": self.data["phase_drop_deg"].tolist(),
            "frequencies_hz": self.data["frequencies_hz"].tolist(),
            "samples": {k: v.tolist() for k, v in self.samples.items()},
            "points": self.points,
            "elapsed_s": self.elapsed_s,
            "notes": self.notes,
        }

    def to_xarray(self):
        """An xarray.Dataset with the parameter axes as dimensions (needs the ``netcdf`` extra)."""
        import xarray as xr

        dims = list(self.axes)
        variables = {}
        for name, array in self.data.items():
            extra = [f"{name}_{i}" for i in range(array.ndim - len(dims))]
            if name == "frequencies_hz":
                extra = ["mode"]
            elif name == "shapes":
                extra = ["coordinate", "mode"]
            variables[name] = (dims + extra, array.astype(float) if array.dtype == bool else array)
        for name, values in self.samples.items():
            variables[f"sample_{name}"] = (dims, values)
        ds = xr.Dataset(variables, coords={k: v for k, v in self.axes.items()})
        ds.attrs.update(
            mechanism=self.mechanism, input=self.input, output=self.output, elapsed_s=self.elapsed_s
        )
        ds["frequencies_hz"].attrs["units"] = "Hz"
        ds["phase_drop_deg"].attrs["units"] = "deg"
        return ds

    def save(self, path: str) -> None:
        """Save as NetCDF (``.nc``), JSON (``.json``) or CSV (``.csv``, one row per point)."""
        import json

        if path.endswith(".nc"):
            self.to_xarray().to_netcdf(path, engine="h5netcdf")
        elif path.endswith(".json"):
            with open(path, "w") as fh:
                json.dump({**self.to_json(), "data": {k: v.tolist() for k, v in self.data.items()}}, fh)
        elif path.endswith(".csv"):
            self._save_csv(path)
        else:
            raise ModelError(f"unknown result format `{path}`: use .nc, .json or .csv")

    def _save_csv(self, path: str) -> None:
        import csv

        flat = {**grid_points(self.axes), **{f"sample_{k}": v for k, v in self.samples.items()}}
        columns = list(flat) + [k for k, v in self.data.items() if v.ndim == len(self.axes)]
        modes = self.data["frequencies_hz"].shape[-1]
        with open(path, "w", newline="") as fh:
            fh.write(
                f"# flexnet sweep; mechanism={self.mechanism}; input={self.input}; output={self.output}; "
                f"axes={','.join(self.axes)}; elapsed_s={self.elapsed_s!r}\n"
            )
            writer = csv.writer(fh)
            writer.writerow(columns + [f"f{i + 1}_hz" for i in range(modes)])
            freq = self.data["frequencies_hz"].reshape(-1, modes)
            for k in range(self.points):
                row = [flat[c][k] for c in flat] + [self.data[c].ravel()[k] for c in columns[len(flat) :]]
                writer.writerow(row + list(freq[k]))

    @classmethod
    def _load_csv(cls, path: str) -> SweepResult:
        import csv

        with open(path, newline="") as fh:
            header = dict(part.strip().split("=", 1) for part in fh.readline().lstrip("# ").split(";")[1:])
            rows = list(csv.DictReader(fh))
        names = header["axes"].split(",")
        axes = {n: np.unique(np.array([float(r[n]) for r in rows])) for n in names}
        if names == ["sample"]:
            axes = {"sample": np.arange(len(rows))}
        shape = tuple(len(v) for v in axes.values())
        freq_columns = [c for c in rows[0] if c.startswith("f") and c.endswith("_hz") and c[1:-3].isdigit()]
        data: dict[str, np.ndarray] = {}
        samples = {
            c.removeprefix("sample_"): np.array([float(r[c]) for r in rows])
            for c in rows[0]
            if c.startswith("sample_")
        }
        for column in rows[0]:
            if column in names or column in freq_columns or column.startswith("sample_"):
                continue
            raw = [r[column] for r in rows]
            if raw[0] in ("True", "False"):
                data[column] = np.array([v == "True" for v in raw]).reshape(shape)
            elif column in ("cnmp", "rnmp", "mmp", "indeterminate"):
                data[column] = np.array([int(float(v)) for v in raw]).reshape(shape)
            else:
                data[column] = np.array([float(v) for v in raw]).reshape(shape)
        data["frequencies_hz"] = np.array([[float(r[c]) for c in freq_columns] for r in rows]).reshape(
            shape + (len(freq_columns),)
        )
        return cls(
            header["mechanism"],
            header["input"],
            header["output"],
            axes,
            data,
            samples,
            float(header["elapsed_s"]),
        )

    @classmethod
    def load(cls, path: str) -> SweepResult:
        """Reload a result saved as ``.nc``, ``.json`` or ``.csv``."""
        import json

        if path.endswith(".csv"):
            return cls._load_csv(path)

        if path.endswith(".nc"):
            import xarray as xr

            ds = xr.load_dataset(path, engine="h5netcdf")
            dims = [d for d in ds["cnmp"].dims]
            axes = {d: ds[d].values for d in dims}
            data = {k: ds[k].values for k in ds.data_vars if not k.startswith("sample_")}
            samples = {
                k.removeprefix("sample_"): ds[k].values for k in ds.data_vars if k.startswith("sample_")
            }
            return cls(
                ds.attrs["mechanism"],
                ds.attrs["input"],
                ds.attrs["output"],
                axes,
                data,
                samples,
                float(ds.attrs["elapsed_s"]),
            )
        with open(path) as fh:
            raw = json.load(fh)
        axes = {k: np.asarray(v) for k, v in raw["axes"].items()}
        data = {
            k: np.asarray(v, dtype=float if k not in ("cnmp", "rnmp", "mmp", "indeterminate") else int)
            for k, v in raw["data"].items()
        }
        samples = {k: np.asarray(v) for k, v in raw.get("samples", {}).items()}
        return cls(
            raw["mechanism"],
            raw["input"],
            raw["output"],
            axes,
            data,
            samples,
            raw["elapsed_s"],
            raw.get("notes", []),
        )


# ------------------------------------------------------------------ driver
def _chunk_size(n: int) -> int:
    per_point = 40 * n * n * 8 + 1
    return max(1, min(200_000, MEMORY_BUDGET_BYTES // per_point))


def _progress(total: int, enabled: bool | None):
    """A tqdm bar on a terminal for sweeps that will take a while, else a no-op."""
    if enabled is None:
        enabled = sys.stderr.isatty() and not os.environ.get("CI")
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="pt", unit_scale=True, mininterval=0.5, delay=2.0, file=sys.stderr)


def _chunk_task(K, M, Q, c, shapes):
    return analyze_chunk(K, M, Q, c, shapes)


def sweep(
    mech: Mechanism,
    input: str,
    output: str,
    grid: Mapping[str, Iterable[float]] | None = None,
    samples: Mapping[str, np.ndarray] | None = None,
    shapes: bool = False,
    backend: str = "local",
    scheduler: str | None = None,
    progress: bool | None = None,
    chunk_size: int | None = None,
    client: Any = None,
) -> SweepResult:
    """Evaluate the channel ``input`` → ``output`` over a parameter grid or samples.

    Parameters
    ----------
    mech
        The mechanism (its file's parameters are the defaults).
    grid
        Parameter name → values; the result has one axis per parameter.
    samples
        Parameter name → values (equal lengths): one point per index.
    shapes
        Also return unit-norm mode shapes.
    backend
        ``"local"`` (in-process) or ``"dask"`` (a local ``dask.distributed``
        cluster, or ``scheduler``'s address; needs the ``dask`` extra).
    """
    t0 = time.perf_counter()
    if (grid is None) == (samples is None):
        raise ModelError("give either a grid or samples")
    declared = set(mech.parameters)
    chosen = dict(grid or samples)
    for name in chosen:
        if name not in declared:
            raise ModelError(
                f"cannot sweep `{name}`: no such parameter (declared: {', '.join(sorted(declared))})"
            )
    if grid is not None:
        axes = {k: np.asarray(list(v), float) for k, v in grid.items()}
        points = grid_points(axes)
    else:
        points = {k: np.asarray(v, float) for k, v in samples.items()}
        lengths = {v.size for v in points.values()}
        if len(lengths) != 1:
            raise ModelError("all sampled parameters need the same number of samples")
        axes = {"sample": np.arange(lengths.pop())}
    total = int(np.prod([len(v) for v in axes.values()]))
    mass_only = mass_only_parameters(mech) & set(points)
    structural = [k for k in points if k not in mass_only]
    keys = np.column_stack([points[k] for k in structural]) if structural else np.zeros((total, 0))
    unique, inverse = (
        np.unique(keys, axis=0, return_inverse=True)
        if structural
        else (np.zeros((1, 0)), np.zeros(total, int))
    )
    inverse = np.asarray(inverse).ravel()
    n = mech.dof
    chunk = chunk_size or _chunk_size(n)
    runner = _Runner(backend, scheduler, client)
    bar = _progress(total, progress)
    pieces: list[tuple[np.ndarray, Any]] = []
    batch = _Batch()
    try:
        moves_operating_point_only = bool(structural) and set(structural) <= operating_only_parameters(mech)
        path: list = []  # the last two operating points, for continuation
        masses_for: dict[bytes, np.ndarray] = {}  # stage masses by mass-only values (shared across groups)
        for g, key in enumerate(unique):
            index = np.flatnonzero(inverse == g)
            values = dict(zip(structural, map(float, key)))
            if moves_operating_point_only:
                # same mechanism, new equilibrium: continue Newton from the previous point
                path = [*path[-1:], mech.operating_point_at(_predict(path), **values)]
                group_mech = mech
                group = _group(mech, input, output, mech.linearize(operating_point=path[-1]))
            else:
                group_mech = mech.with_parameters(**values) if structural else mech
                group = _group(group_mech, input, output)
            for start in range(0, index.size, chunk):
                idx = index[start : start + chunk]
                values = {k: points[k][idx] for k in mass_only}
                if moves_operating_point_only:
                    tag = b"".join(values[k].tobytes() for k in sorted(values)) + idx.size.to_bytes(
                        8, "little"
                    )
                    if tag not in masses_for:
                        masses_for[tag] = _stage_masses(group_mech, group, values, idx.size)
                    stage_m = masses_for[tag]
                else:
                    stage_m = _stage_masses(group_mech, group, values, idx.size)
                coord_m = stage_m[:, group.coordinate_stage]
                M = np.einsum("ci,pc,cj->pij", group.C, coord_m, group.C)
                batch.add(idx, group, M)
                if batch.size >= chunk:
                    pieces.append(batch.submit(runner, shapes, bar))
        if batch.size:
            pieces.append(batch.submit(runner, shapes, bar))
        data = _assemble(pieces, runner, total, bar)
    finally:
        runner.close()
        if bar is not None:
            bar.close()
    shape = tuple(len(v) for v in axes.values())
    data = {k: v.reshape(shape + v.shape[1:]) for k, v in data.items()}
    result = SweepResult(
        mech.name, input, output, axes, data, points if samples is not None else {}, time.perf_counter() - t0
    )
    if np.any(data["zero_channel"]):
        result.notes.append(
            f"{_points(data['zero_channel'])} where {input} → {output} is identically zero "
            "(no mode both excited and observed): no zeros there"
        )
    if np.any(data["indeterminate"]):
        result.notes.append(
            f"{_points(data['indeterminate'])} with zeros too close to a double real root to classify"
        )
    return result


def _predict(path: list):
    """Initial guess for the next operating point: the last one, or the secant
    through the last two (the grid's structural values are sorted)."""
    if not path:
        return None
    if len(path) == 1:
        return path[-1]
    last, before = path[-1], path[-2]
    guess = copy.copy(last)
    guess.q = 2 * last.q - before.q
    guess.multipliers = 2 * last.multipliers - before.multipliers
    guess.holding_forces = {k: 2 * v - before.holding_forces[k] for k, v in last.holding_forces.items()}
    return guess


class _Batch:
    """Points of one or more structural groups gathered into one chunk task,
    so that small groups (one operating point each) share batched LAPACK calls."""

    def __init__(self):
        self.parts: list[tuple[np.ndarray, ChannelGroup, np.ndarray]] = []
        self.size = 0

    def add(self, idx: np.ndarray, group: ChannelGroup, M: np.ndarray) -> None:
        self.parts.append((idx, group, M))
        self.size += idx.size

    def submit(self, runner, shapes: bool, bar):
        idx = np.concatenate([p[0] for p in self.parts])
        M = np.concatenate([p[2] for p in self.parts])
        if len(self.parts) == 1:
            _, group, _ = self.parts[0]
            K, Q, c = group.K, group.Q, group.c
        else:

            def per_point(attr):
                return np.concatenate(
                    [
                        np.broadcast_to(getattr(g, attr), (i.size, *getattr(g, attr).shape))
                        for i, g, _ in self.parts
                    ]
                )

            K, Q, c = per_point("K"), per_point("Q"), per_point("c")
        handle = runner.submit(K, M, Q, c, shapes)
        if bar is not None and runner.local:
            bar.update(idx.size)
        self.parts, self.size = [], 0
        return idx, handle


def _points(flags: np.ndarray) -> str:
    count = int(np.count_nonzero(flags))
    return f"{count} point{'' if count == 1 else 's'}"


def _assemble(pieces, runner, total, bar) -> dict[str, np.ndarray]:
    data: dict[str, np.ndarray] = {}
    for idx, handle in pieces:
        part = runner.result(handle)
        for key, value in part.items():
            if key not in data:
                data[key] = np.zeros((total,) + value.shape[1:], value.dtype)
            data[key][idx] = value
        if bar is not None and not runner.local:
            bar.update(idx.size)
    return data


class _Runner:
    """Runs chunk tasks in-process or on a Dask cluster."""

    def __init__(self, backend: str, scheduler: str | None, client: Any):
        self.local = backend == "local"
        self.client = None
        self._own = False
        if backend not in ("local", "dask"):
            raise ModelError(f"unknown backend `{backend}`: use local or dask")
        if not self.local:
            try:
                from dask.distributed import Client, LocalCluster
            except ImportError:
                raise ModelError(
                    "the dask backend needs the dask extra: pip install 'flexnet[dask]'"
                ) from None
            if client is not None:
                self.client = client
            elif scheduler:
                self.client, self._own = Client(scheduler), True
            else:
                cluster = LocalCluster(
                    n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self.client, self._own = Client(cluster), True

    def submit(self, K, M, Q, c, shapes):
        if self.local:
            return _chunk_task(K, M, Q, c, shapes)
        return self.client.submit(_chunk_task, K, M, Q, c, shapes, pure=False)

    def result(self, handle):
        return handle if self.local else handle.result()

    def close(self):
        if self._own and self.client is not None:
            cluster = self.client.cluster
            self.client.close()
            if cluster is not None:
                cluster.close()
