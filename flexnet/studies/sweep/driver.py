"""The sweep driver: points grouped by structure, chunks, backends (in-process
or Dask) and progress."""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from flexnet.errors import ModelError
from flexnet.model.mechanism import Mechanism
from flexnet.studies.sweep.batched import (
    Channel,
    ChannelGroup,
    MassModel,
    _chunk_size,
    _group,
    _stage_masses,
    analyze_chunk_threaded,
    channel_shapes,
    cores,
    mass_matrices,
)
from flexnet.studies.sweep.progress import (
    Keeper,
    Plan,
    Store,
    plan_points,
    predict_operating_point,
    predict_unknowns,
    progress_bar,
)
from flexnet.studies.sweep.results import COUNT_KEYS, SweepResult
from flexnet.studies.sweep.roles import operating_only_parameters

__all__ = ["sweep", "channel_label", "SweepInterrupted"]


def _chunk_task(K, M, Q, c, options, threads: int = 1):
    return analyze_chunk_threaded(K, M, Q, c, threads, **options)


def channel_label(names: Channel) -> str:
    """``"Fx"`` or ``"Fx,Fy"``: the name of a channel or of a square set."""
    return names if isinstance(names, str) else ",".join(names)


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C (or a hook); ``saved`` says where the partial
    result went (None: nothing was saved), ``done`` and ``total`` count points."""

    def __init__(self, saved: str | None, done: int, total: int):
        super().__init__(f"sweep interrupted after {done} of {total} points")
        self.saved, self.done, self.total = saved, done, total


def _fingerprint(mech: Mechanism, inputs: str, outputs: str, plan: Plan, options: dict) -> str:
    """A digest of everything that fixes a sweep's numbers: the mechanism file as
    parsed, the --set values, the channel, the points and the options."""
    digest = hashlib.sha256()
    spec = mech.spec.model_dump(mode="json") if mech.spec is not None else mech.name
    text = json.dumps(
        [spec, {k: repr(v) for k, v in sorted(mech.overrides.items())}, inputs, outputs], sort_keys=True
    )
    digest.update(text.encode())
    digest.update(repr(sorted(options.items())).encode())
    for name, values in [*plan.axes.items(), *(plan.points.items() if plan.sampled else [])]:
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(values, float).tobytes())
    return digest.hexdigest()[:32]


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
    checkpoint: str | None = None,
    resume: bool = False,
    on_chunk: Callable[[int, int], None] | None = None,
    checkpoint_every_s: float = 60.0,
) -> SweepResult:
    """Evaluate the channel ``input`` → ``output`` over a parameter grid or samples.

    Parameters
    ----------
    mech
        The mechanism (its file's parameters are the defaults).
    input, output
        One input and one output name, or equal-length sequences of names for
        the transmission zeros of a square channel set
        (:func:`flexnet.analysis.transmission.transmission_zeros`); the result's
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
        right-half-plane zeros (:func:`flexnet.analysis.limits.max_band_batch`; NaN:
        no zero limits it).
    backend
        ``"local"`` (in-process) or ``"dask"`` (a local ``dask.distributed``
        cluster, or ``scheduler``'s address; needs the ``dask`` extra).  Chunks
        lost with a Dask worker are submitted again (up to 3 times).
    checkpoint
        A result file (``.nc``, ``.json``, ``.csv``): on an interrupt
        (Ctrl-C) and every ``checkpoint_every_s`` seconds the points done so
        far are saved there as a partial result, whose ``done`` array records
        which points are finished; :class:`SweepInterrupted` is then raised.
    resume
        Continue the partial result in ``checkpoint``: only the points not
        done are computed, and the finished result equals an uninterrupted
        run's array for array (every point is computed independently of the
        chunks it shares).  The file must come from the same sweep (same
        mechanism, parameters, channel, points and options).
    on_chunk
        Called as ``on_chunk(points_done, total)`` after each chunk is stored.
    """
    t0 = time.perf_counter()
    plan = plan_points(mech, grid, samples)
    inputs, outputs = channel_label(input), channel_label(output)
    options = {"shapes": shapes, "limit": limit}
    fingerprint = _fingerprint(mech, inputs, outputs, plan, options)

    def result_of(store: Store, partial: bool) -> SweepResult:
        return _result(
            mech.name,
            inputs,
            outputs,
            plan,
            store,
            partial,
            fingerprint,
            store.elapsed + time.perf_counter() - t0,
        )

    store = Store(plan.total, _DTYPES)
    if resume:
        store.restore(_partial(checkpoint, fingerprint, plan))
        if store.complete:
            return result_of(store, partial=False)
    keeper = Keeper(checkpoint, checkpoint_every_s, lambda: result_of(store, partial=True))
    runner = _Runner(backend, scheduler, client)
    bar = progress_bar(plan.total - store.done_count, progress)

    def stored(idx: np.ndarray, part: dict) -> None:
        store.put(idx, part)
        if bar is not None:
            bar.update(idx.size)
        keeper.tick(store)
        if on_chunk is not None:
            on_chunk(store.done_count, plan.total)

    try:
        pending = []
        for idx, handle in _submit_chunks(mech, input, output, plan, store.done, chunk_size, runner, options):
            if runner.local:
                stored(idx, handle)
            else:
                pending.append((idx, handle))
        for idx, part in runner.gather(pending):
            stored(idx, part)
    except KeyboardInterrupt:
        saved = keeper.save(store) if store.done_count else None
        raise SweepInterrupted(saved, store.done_count, plan.total) from None
    finally:
        runner.close()
        if bar is not None:
            bar.close()
    result = result_of(store, partial=False)
    if runner.resubmitted:
        result.notes.append(f"{runner.resubmitted} chunk(s) submitted again after their Dask worker was lost")
    return result


def _submit_chunks(mech, input, output, plan: Plan, done: np.ndarray, chunk_size, runner, options):
    """Yield (point indices, handle) for every chunk of points not yet done."""
    chunk = chunk_size or _chunk_size(mech.dof)
    batch = _Batch()
    moves_operating_point_only = bool(plan.structural) and set(plan.structural) <= operating_only_parameters(
        mech
    )
    groups = (_path_groups if moves_operating_point_only else _rebuilt_groups)(
        mech, input, output, plan, done
    )
    masses_for: dict[bytes, np.ndarray] = {}  # stage masses by mass-only values (shared across groups)
    for index, group_mech, group in groups:
        for start in range(0, index.size, chunk):
            idx = index[start : start + chunk]
            idx = idx[~done[idx]]
            if not idx.size:
                continue
            values = {k: plan.points[k][idx] for k in plan.mass_only}
            if moves_operating_point_only:
                tag = b"".join(values[k].tobytes() for k in sorted(values)) + idx.size.to_bytes(8, "little")
                if tag not in masses_for:
                    masses_for[tag] = _stage_masses(group_mech, group, values, idx.size)
                stage_m = masses_for[tag]
            else:
                stage_m = _stage_masses(group_mech, group, values, idx.size)
            batch.add(idx, group, mass_matrices(group, stage_m))
            if batch.size >= chunk:
                yield batch.submit(runner, options)
    if batch.size:
        yield batch.submit(runner, options)


def _rebuilt_groups(mech, input, output, plan: Plan, done: np.ndarray):
    """(point indices, mechanism, group) of each structural group with points to
    do: the mechanism rebuilt with the group's structural values."""
    for key, index in zip(plan.unique, plan.groups()):
        if (~done[index]).any():
            values = dict(zip(plan.structural, map(float, key)))
            group_mech = mech.with_parameters(**values) if plan.structural else mech
            yield index, group_mech, _group(group_mech, input, output, mass_parameters=set(plan.mass_only))


#: Operating points solved together along a path where the assembly stacks (after
#: the first three, one by one); elsewhere each is continued from the one before.
PATH_BLOCK = 16


def _path_groups(mech, input, output, plan: Plan, done: np.ndarray):
    """(point indices, mechanism, group) of each structural group with points to do,
    where the structural parameters only move the operating point: the same
    mechanism, each equilibrium continued from a prediction along the path
    (:func:`predict_operating_point`), in blocks of :data:`PATH_BLOCK` solved and
    linearized together (:meth:`~flexnet.model.mechanism.Mechanism.operating_points_at`,
    :meth:`~flexnet.model.mechanism.Mechanism.linearize_many`).  Every block is
    solved, done or not, so that a resumed sweep follows the same path."""
    keys, indices = [np.asarray(k, float) for k in plan.unique], plan.groups()
    masses = MassModel.of(mech, set(plan.mass_only))
    path: list = []  # the last operating points (with their structural values)
    size = PATH_BLOCK if mech.assembly.stacks() else 1
    for start in range(0, len(keys), size):
        block = list(range(start, min(start + size, len(keys))))
        ops, path = _path_block(mech, plan, [keys[k] for k in block], path)
        todo = [i for i, k in enumerate(block) if (~done[indices[k]]).any()]
        models = mech.linearize_many([ops[i] for i in todo])
        for i, model in zip(todo, models):
            yield indices[block[i]], mech, _group(mech, input, output, model, masses=masses)


#: The path's points a block's predictions go through, counted back from its last
#: point, once it holds that many: a quartic over the last block, whose error along
#: sr4dof_3d's path is some 10⁻¹² of L where three neighbours' parabola leaves 10⁻⁹
#: (docs/performance.md, "Kept tangents, banded chains, a longer predictor").
SPREAD = (16, 12, 8, 4, 0)


def _predictors(path: list) -> list:
    """The points of ``path`` a block's predictions go through: :data:`SPREAD`, or
    its last three while it is shorter."""
    if len(path) > SPREAD[0]:
        return [path[-1 - back] for back in SPREAD]
    return path[-3:]


def _path_block(mech, plan: Plan, keys: list[np.ndarray], path: list) -> tuple[list, list]:
    """The operating points at ``keys`` (structural values) and the path's last
    points after them: one by one while the path holds fewer than three, then
    together from predictions through :func:`_predictors`."""
    values = [dict(zip(plan.structural, map(float, key))) for key in keys]
    ops = []
    while len(path) < 3 and len(ops) < len(keys):
        k = len(ops)
        ops.append(mech.operating_point_at(predict_operating_point(path, keys[k]), **values[k]))
        path = [*path, (keys[k], ops[-1])]
    rest = range(len(ops), len(keys))
    if rest:
        guesses = predict_unknowns(_predictors(path), [keys[k] for k in rest])
        solved = mech.operating_points_at(guesses, [values[k] for k in rest])
        path = [*path, *zip((keys[k] for k in rest), solved)]
        ops += solved
    return ops, path[-1 - SPREAD[0] :]


#: Dtypes of the result arrays that are not float64 (a partial result read
#: back from a file is cast to them, so a resumed result equals a fresh one).
_DTYPES = {
    **dict.fromkeys(COUNT_KEYS, np.int64),
    "zero_channel": bool,
    "discriminant_reliable": bool,
}


def _partial(path: str | None, fingerprint: str, plan: Plan) -> SweepResult:
    """The partial result in ``path``, checked to come from this sweep."""
    if path is None:
        raise ModelError("resume needs the result file of the interrupted sweep")
    if not os.path.exists(path):
        raise ModelError(f"nothing to resume: `{path}` does not exist (run the sweep without --resume)")
    partial = SweepResult.load(path)
    if partial.fingerprint != fingerprint:
        raise ModelError(
            f"`{path}` holds a different sweep (mechanism, parameters, channel, points or options differ): "
            "run without --resume, or give the file of the interrupted run"
        )
    if partial.shape != plan.shape:
        raise ModelError(f"`{path}` has {partial.shape} points, this sweep {plan.shape}")
    return partial


def _result(
    name, inputs, outputs, plan: Plan, store: Store, partial: bool, fingerprint, elapsed
) -> SweepResult:
    shape = plan.shape
    data = {k: v.reshape(shape + v.shape[1:]) for k, v in store.data.items()}
    if partial:
        data["done"] = store.done.reshape(shape)
    result = SweepResult(
        mechanism=name,
        input=inputs,
        output=outputs,
        axes=plan.axes,
        data=data,
        samples=plan.points if plan.sampled else {},
        elapsed_s=elapsed,
        fingerprint=fingerprint,
    )
    if partial:
        result.notes.append(
            f"partial result: {store.done_count} of {store.total} points done (`done`); finish it with resume"
        )
    done = store.done.reshape(shape)
    if np.any(data["zero_channel"]):
        why = (
            "is identically zero (no mode both excited and observed)"
            if "," not in inputs
            else "has a transfer matrix singular at every frequency"
        )
        result.notes.append(
            f"{_points(data['zero_channel'])} where {inputs} → {outputs} {why}: no zeros there"
        )
    if np.any(data["indeterminate"][done]):
        result.notes.append(
            f"{_points(data['indeterminate'][done])} with zeros too close to a double real root to classify"
        )
    return result


class _Batch:
    """Points of one or more structural groups gathered into one chunk task,
    so that small groups (one operating point each) share batched LAPACK calls."""

    def __init__(self):
        self.parts: list[tuple[np.ndarray, ChannelGroup, np.ndarray]] = []
        self.size = 0

    def add(self, idx: np.ndarray, group: ChannelGroup, M: np.ndarray) -> None:
        self.parts.append((idx, group, M))
        self.size += idx.size

    def submit(self, runner, options: dict):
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
        self.parts, self.size = [], 0
        return idx, handle


def _points(flags: np.ndarray) -> str:
    count = int(np.count_nonzero(flags))
    return f"{count} point{'' if count == 1 else 's'}"


def _lost_worker_errors() -> tuple[type[BaseException], ...]:
    """Exceptions a Dask future raises when the worker holding it is lost."""
    try:
        from distributed.comm.core import CommClosedError
        from distributed.scheduler import KilledWorker
    except ImportError:
        return ()
    from concurrent.futures import CancelledError

    return (KilledWorker, CommClosedError, CancelledError)


_LOST_WORKER = _lost_worker_errors()


class _Runner:
    """Runs chunk tasks in-process or on a Dask cluster."""

    RETRIES = 3

    def __init__(self, backend: str, scheduler: str | None, client: Any):
        self.local = backend == "local"
        self.threads = cores() if self.local else 1
        self.client = None
        self.resubmitted = 0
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
        """The chunk's result (local), or (future, arguments) on Dask."""
        if self.local:
            return _chunk_task(K, M, Q, c, options, self.threads)
        args = (K, M, Q, c, options)
        return self.client.submit(_chunk_task, *args, pure=False), args

    def gather(self, pending: list):
        """Yield (point indices, result) of Dask chunks as they finish; a chunk
        whose worker was lost is submitted again, up to ``RETRIES`` times."""
        if not pending:
            return
        from dask.distributed import as_completed

        index = {}
        for idx, (future, args) in pending:
            index[future.key] = (idx, args, 0)
        queue = as_completed([future for _, (future, _) in pending])
        for future in queue:
            idx, args, tries = index.pop(future.key)
            try:
                part = future.result()
            except _LOST_WORKER as exc:
                if tries >= self.RETRIES:
                    raise ModelError(
                        f"a sweep chunk failed {tries + 1} times on lost workers: {exc}"
                    ) from None
                self.resubmitted += 1
                again = self.client.submit(_chunk_task, *args, pure=False)
                index[again.key] = (idx, args, tries + 1)
                queue.add(again)
                continue
            yield idx, part

    def close(self):
        if self._own and self.client is not None:
            cluster = self.client.cluster
            self.client.close()
            if cluster is not None:
                cluster.close()
