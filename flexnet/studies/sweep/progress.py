"""What every batched study shares: the points of a grid or of samples, a
progress bar, the store of results with its checkpoints, and the prediction
of the next operating point along a path (:func:`flexnet.studies.sweep.sweep`
and :func:`flexnet.studies.statics.static_sweep` both use them)."""

from __future__ import annotations

import copy
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexnet.errors import ModelError
from flexnet.model.statics import unknowns_of
from flexnet.studies.sweep.roles import grid_points, mass_only_parameters

__all__ = [
    "PointsResult",
    "Plan",
    "plan_points",
    "progress_bar",
    "Store",
    "Keeper",
    "predict_operating_point",
    "predict_unknowns",
]


class PointsResult:
    """What a result over a grid or samples knows of its points (a mixin of the
    result dataclasses, which give ``axes`` and ``data``)."""

    axes: dict[str, np.ndarray]
    data: dict[str, np.ndarray]

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid's shape: one entry per axis, in the order given."""
        return tuple(len(v) for v in self.axes.values())

    @property
    def done(self) -> np.ndarray:
        """Which points are computed (all of them unless the result is partial)."""
        if "done" not in self.data:
            return np.ones(self.shape, bool)
        return np.asarray(self.data["done"]).astype(bool)

    @property
    def complete(self) -> bool:
        """True when every point is computed."""
        return bool(self.done.all())


def progress_bar(total: int, enabled: bool | None):
    """A tqdm bar on a terminal for sweeps that will take a while, else a no-op."""
    if enabled is None:
        enabled = sys.stderr.isatty() and not os.environ.get("CI")
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="pt", unit_scale=True, mininterval=0.5, delay=2.0, file=sys.stderr)


@dataclass
class Plan:
    """The points of a sweep and how they group by structure."""

    axes: dict[str, np.ndarray]
    points: dict[str, np.ndarray]
    sampled: bool
    mass_only: set[str]
    structural: list[str]
    unique: np.ndarray
    inverse: np.ndarray

    @property
    def total(self) -> int:
        return int(np.prod([len(v) for v in self.axes.values()]))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())

    def groups(self) -> list[np.ndarray]:
        """The point indices of each structural group, ascending, in the order
        of ``unique`` (one stable sort instead of one scan per group)."""
        order = np.argsort(self.inverse, kind="stable")
        counts = np.bincount(self.inverse, minlength=len(self.unique))
        return np.split(order, np.cumsum(counts)[:-1])


def plan_points(mech, grid, samples) -> Plan:
    """The points of a ``grid`` (parameter → values, one axis each) or of
    ``samples`` (parameter → equal-length values), checked against the
    mechanism's parameters, and their structural grouping."""
    if (grid is None) == (samples is None):
        raise ModelError("give either a grid or samples")
    declared = set(mech.parameters)
    for name in dict(grid or samples):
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
    if len(structural) == 1:  # the same groups as below; a 1-D unique is much faster
        unique, inverse = np.unique(points[structural[0]], return_inverse=True)
        unique = unique[:, None]
    elif structural:
        unique, inverse = np.unique(
            np.column_stack([points[k] for k in structural]), axis=0, return_inverse=True
        )
    else:
        unique, inverse = np.zeros((1, 0)), np.zeros(total, int)
    return Plan(axes, points, samples is not None, mass_only, structural, unique, np.asarray(inverse).ravel())


class Store:
    """The result arrays of a sweep (flat over points) and which points are done."""

    def __init__(self, total: int, dtypes: dict | None = None):
        self.total = total
        #: Dtypes of the arrays that are not float64 (a partial result read back from a
        #: file is cast to them, so that a resumed result equals a fresh one).
        self.dtypes = dict(dtypes or {})
        self.data: dict[str, np.ndarray] = {}
        self.done = np.zeros(total, bool)
        self.elapsed = 0.0

    @property
    def done_count(self) -> int:
        return int(np.count_nonzero(self.done))

    @property
    def complete(self) -> bool:
        return bool(self.done.all())

    def put(self, idx: np.ndarray, part: dict[str, np.ndarray]) -> None:
        for key, value in part.items():
            if key not in self.data:
                fill = np.nan if np.issubdtype(value.dtype, np.floating) else 0
                self.data[key] = np.full((self.total,) + value.shape[1:], fill, value.dtype)
            self.data[key][idx] = value
        self.done[idx] = True

    def restore(self, partial) -> None:
        self.done = partial.done.ravel().copy()
        for key, value in partial.data.items():
            if key == "done":
                continue
            flat = value.reshape((self.total,) + value.shape[len(partial.axes) :])
            self.data[key] = flat.astype(self.dtypes.get(key, np.float64))
        self.elapsed = partial.elapsed_s


class Keeper:
    """Saves the partial result (``make()``, an object with ``save(path)``) to the
    checkpoint file on request and every ``every_s`` seconds."""

    def __init__(self, path: str | None, every_s: float, make: Callable[[], Any]):
        self.path, self.every_s, self.make = path, every_s, make
        self.last = time.monotonic()

    def tick(self, store: Store) -> None:
        if self.path and not store.complete and time.monotonic() - self.last >= self.every_s:
            self.save(store)

    def save(self, store: Store) -> str | None:
        if not self.path:
            return None
        tmp = f"{self.path}.partial{os.path.splitext(self.path)[1]}"
        self.make().save(tmp)
        os.replace(tmp, self.path)  # a checkpoint is never half-written
        self.last = time.monotonic()
        return self.path


def predict_unknowns(path: list, targets: list[np.ndarray]) -> np.ndarray:
    """Initial guesses z = [q, λ, F] (targets × unknowns) for the operating points
    at ``targets`` (structural values): the Lagrange extrapolation through the
    ``path``'s points ([(structural values, operating point), …], at least one)
    along its arc length, as :func:`predict_operating_point` does for one."""
    Z = np.array([unknowns_of(op) for _, op in path])
    if len(path) == 1:
        return np.repeat(Z, len(targets), axis=0)
    s = np.cumsum([0.0, *(np.linalg.norm(b - a) for (a, _), (b, _) in zip(path[:-1], path[1:]))])
    t = s[-1] + np.array([np.linalg.norm(at - path[-1][0]) for at in targets])
    others = [[j for j in range(len(s)) if j != i] for i in range(len(s))]
    with np.errstate(divide="ignore", invalid="ignore"):
        W = np.stack(
            [np.prod([(t - s[j]) / (s[i] - s[j]) for j in others[i]], axis=0) for i in range(len(s))], 1
        )
    if not np.all(np.isfinite(W)):  # repeated values: no extrapolation
        return np.repeat(Z[-1:], len(targets), axis=0)
    return W @ Z


def predict_operating_point(path: list, at: np.ndarray | None = None):
    """Initial guess for the next operating point from the last ones,
    ``path`` = [(structural values, operating point), …]: the last one, or
    its Lagrange extrapolation to ``at`` through the last two or three along
    the path's arc length (the grid's structural values are sorted)."""
    if not path:
        return None
    if len(path) == 1 or at is None:
        return path[-1][1]
    points = [p for _, p in path]
    s = np.cumsum([0.0, *(np.linalg.norm(b - a) for (a, _), (b, _) in zip(path[:-1], path[1:]))])
    target = s[-1] + float(np.linalg.norm(at - path[-1][0]))
    weights = np.array(
        [np.prod([(target - s[j]) / (s[i] - s[j]) for j in range(len(s)) if j != i]) for i in range(len(s))]
    )
    if not np.all(np.isfinite(weights)):  # repeated values: no extrapolation
        return points[-1]
    guess = copy.copy(points[-1])
    guess.q = sum(w * p.q for w, p in zip(weights, points))
    guess.multipliers = sum(w * p.multipliers for w, p in zip(weights, points))
    guess.holding_forces = {
        k: float(sum(w * p.holding_forces[k] for w, p in zip(weights, points)))
        for k in points[-1].holding_forces
    }
    return guess
