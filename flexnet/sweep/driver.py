"""The sweep driver: points grouped by structure, chunks, backends (in-process
or Dask) and progress."""

from __future__ import annotations

import copy
import os
import sys
import time
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..errors import ModelError
from ..mechanism import Mechanism
from .batched import (
    Channel,
    ChannelGroup,
    _chunk_size,
    _group,
    _stage_masses,
    analyze_chunk,
    channel_shapes,
    mass_matrices,
)
from .results import SweepResult
from .roles import grid_points, mass_only_parameters, operating_only_parameters

__all__ = ["sweep", "channel_label"]


def _progress(total: int, enabled: bool | None):
    """A tqdm bar on a terminal for sweeps that will take a while, else a no-op."""
    if enabled is None:
        enabled = sys.stderr.isatty() and not os.environ.get("CI")
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="pt", unit_scale=True, mininterval=0.5, delay=2.0, file=sys.stderr)


def _chunk_task(K, M, Q, c, options):
    return analyze_chunk(K, M, Q, c, **options)


def channel_label(names: Channel) -> str:
    """``"Fx"`` or ``"Fx,Fy"``: the name of a channel or of a square set."""
    return names if isinstance(names, str) else ",".join(names)


def sweep(
    mech: Mechanism,
    input: Channel,
    output: Channel,
    grid: Mapping[str, Iterable[float]] | None = None,
    samples: Mapping[str, np.ndarray] | None = None,
    shapes: bool = False,
    limit: tuple[float, float] | None = None,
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
    input, output
        One input and one output name, or equal-length sequences of names for
        the transmission zeros of a square channel set
        (:func:`flexnet.transmission.transmission_zeros`); the result's
        ``input`` and ``output`` are then comma-joined.
    grid
        Parameter name → values; the result has one axis per parameter.
    samples
        Parameter name → values (equal lengths): one point per index.
    shapes
        Also return unit-norm mode shapes.
    limit
        ``(MS, ε)``: also return ``band_limit_hz``, the largest band [Hz]
        over which |S| ≤ ε is compatible with ‖S‖∞ ≤ MS given each point's
        right-half-plane zeros (:func:`flexnet.limits.max_band_batch`; NaN:
        no zero limits it).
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
    options = {"shapes": shapes, "limit": limit}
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
                M = mass_matrices(group, stage_m)
                batch.add(idx, group, M)
                if batch.size >= chunk:
                    pieces.append(batch.submit(runner, options, bar))
        if batch.size:
            pieces.append(batch.submit(runner, options, bar))
        data = _assemble(pieces, runner, total, bar)
    finally:
        runner.close()
        if bar is not None:
            bar.close()
    shape = tuple(len(v) for v in axes.values())
    data = {k: v.reshape(shape + v.shape[1:]) for k, v in data.items()}
    inputs, outputs = channel_label(input), channel_label(output)
    result = SweepResult(
        mech.name,
        inputs,
        outputs,
        axes,
        data,
        points if samples is not None else {},
        time.perf_counter() - t0,
    )
    if np.any(data["zero_channel"]):
        why = (
            "is identically zero (no mode both excited and observed)"
            if isinstance(input, str)
            else "has a transfer matrix singular at every frequency"
        )
        result.notes.append(
            f"{_points(data['zero_channel'])} where {inputs} → {outputs} {why}: no zeros there"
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

    def submit(self, runner, options: dict, bar):
        idx = np.concatenate([p[0] for p in self.parts])
        M = np.concatenate([p[2] for p in self.parts])
        if len(self.parts) == 1:
            _, group, _ = self.parts[0]
            K, Q, c = group.K, group.Q, group.c
        else:

            def per_point(values):
                return np.concatenate(
                    [np.broadcast_to(v, (i.size, *v.shape)) for v, (i, _, _) in zip(values, self.parts)]
                )

            n = M.shape[-1]
            channels = [channel_shapes(g.Q, g.c, n) for _, g, _ in self.parts]
            K = per_point([g.K for _, g, _ in self.parts])
            Q, c = per_point([q for q, _ in channels]), per_point([r for _, r in channels])
        handle = runner.submit(K, M, Q, c, options)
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

    def submit(self, K, M, Q, c, options):
        if self.local:
            return _chunk_task(K, M, Q, c, options)
        return self.client.submit(_chunk_task, K, M, Q, c, options, pure=False)

    def result(self, handle):
        return handle if self.local else handle.result()

    def close(self):
        if self._own and self.client is not None:
            cluster = self.client.cluster
            self.client.close()
            if cluster is not None:
                cluster.close()
