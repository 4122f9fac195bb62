"""Static states over a grid or samples of parameters: load–deflection and
stress curves and maps.

At every point the static equilibrium is solved (:mod:`flexnet.model.statics`)
and its displacements [m, rad], holding forces [N, N m] and each element's
axial force [N] and largest stress [Pa] (:mod:`flexnet.model.stresses`) are
kept.  Points are visited in grid order (the last axis fastest), each solve
starting from the extrapolation of the last equilibria
(:func:`~flexnet.studies.sweep.progress.predict_operating_point`): where
only loads or prescribed displacements change the mechanism is not rebuilt,
elsewhere it is rebuilt and Newton still starts from the last equilibrium.
A point without equilibrium holds NaN and is counted in the notes.

Like :func:`flexnet.studies.sweep.sweep`, a static sweep saves its partial
result to a checkpoint file on Ctrl-C (and every minute) and resumes it.  A
resumed sweep follows the same path of continuation through the points done,
so its results equal an uninterrupted run's to the solver's tolerance (each
equilibrium converged to a scaled residual of 1e-9); not bit for bit, because
a beam starts its interior solve from the last state it saw.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexnet.errors import ConvergenceError, ModelError
from flexnet.model.statics import OperatingPoint, solve_operating_point
from flexnet.model.stresses import element_stresses
from flexnet.studies.sweep.progress import (
    Keeper,
    Plan,
    PointsResult,
    Store,
    plan_points,
    predict_operating_point,
    progress_bar,
)
from flexnet.studies.sweep.roles import operating_only_parameters

__all__ = ["StaticsResult", "StaticsInterrupted", "static_sweep"]

#: The result arrays and the units of their values (trailing axis: coordinates,
#: prescribed coordinates, or elements).
ARRAYS = ("displacements", "holding_forces", "axial_force_n", "max_stress_pa")


class StaticsInterrupted(KeyboardInterrupt):
    """A static sweep stopped by Ctrl-C; ``saved`` says where the partial result went."""

    def __init__(self, saved: str | None, done: int, total: int):
        super().__init__(f"static sweep interrupted after {done} of {total} points")
        self.saved, self.done, self.total = saved, done, total


@dataclass
class StaticsResult(PointsResult):
    """Static states over a grid (or samples).

    Attributes
    ----------
    mechanism
        The mechanism's name.
    axes
        Parameter → values, in the order given (samples: ``{"sample": 0..N-1}``).
    coordinates, prescribed, elements
        The names along the trailing axis of ``displacements`` [m, rad],
        ``holding_forces`` [N, N m], and ``axial_force_n`` [N] and ``max_stress_pa`` [Pa].
    data
        The arrays, shaped ``shape + (names,)``; ``done`` (partial results only)
        marks the points computed.  NaN: no equilibrium, or a stress not known.
    samples
        For random samples, each parameter's drawn values.
    """

    mechanism: str
    axes: dict[str, np.ndarray]
    coordinates: list[str]
    prescribed: list[str]
    elements: list[str]
    data: dict[str, np.ndarray]
    samples: dict[str, np.ndarray] = field(default_factory=dict)
    elapsed_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    fingerprint: str = ""

    def displacement(self, coordinate: str) -> np.ndarray:
        """The displacement [m] or rotation [rad] of ``coordinate`` over the grid."""
        return self.data["displacements"][..., self.coordinates.index(coordinate)]

    def stress(self, element: str) -> np.ndarray:
        """The largest stress [Pa] of ``element`` over the grid."""
        return self.data["max_stress_pa"][..., self.elements.index(element)]

    def to_json(self) -> dict[str, Any]:
        """The JSON contract of ``flexnet statics --grid … --json``: ``axes`` in the
        order given, and each quantity as an array shaped like the grid (null: NaN)."""
        data = self.data

        def by_name(key: str, names: list[str]) -> dict[str, Any]:
            return {n: _nullable(data[key][..., i]) for i, n in enumerate(names)}

        return {
            "mechanism": self.mechanism,
            "axes": [{"name": k, "values": v.tolist()} for k, v in self.axes.items()],
            "coordinates": self.coordinates,
            "displacements": by_name("displacements", self.coordinates),
            "holding_forces": by_name("holding_forces", self.prescribed),
            "elements": {
                n: {
                    "axial_force_n": _nullable(data["axial_force_n"][..., i]),
                    "max_stress_pa": _nullable(data["max_stress_pa"][..., i]),
                }
                for i, n in enumerate(self.elements)
            },
            "samples": {k: v.tolist() for k, v in self.samples.items()},
            "elapsed_s": self.elapsed_s,
            "notes": self.notes,
            "complete": self.complete,
            **({"done": self.done.tolist()} if not self.complete else {}),
            "fingerprint": self.fingerprint,
        }

    def save(self, path: str) -> None:
        """Save as JSON (``.json``): :meth:`to_json` plus the raw arrays, so :meth:`load` reads it back."""
        if not path.endswith(".json"):
            raise ModelError(f"a static sweep is saved as .json, got `{path}`")
        raw = {k: v.tolist() for k, v in self.data.items()}
        meta = {
            "coordinates": self.coordinates,
            "prescribed": self.prescribed,
            "element_names": self.elements,
        }
        with open(path, "w") as fh:
            json.dump({**self.to_json(), **meta, "data": raw}, fh)

    @classmethod
    def load(cls, path: str) -> StaticsResult:
        """Read a result saved by :meth:`save`."""
        with open(path) as fh:
            raw = json.load(fh)
        data = {k: np.asarray(v, dtype=bool if k == "done" else float) for k, v in raw["data"].items()}
        return cls(
            mechanism=raw["mechanism"],
            axes={a["name"]: np.asarray(a["values"], float) for a in raw["axes"]},
            coordinates=raw["coordinates"],
            prescribed=raw["prescribed"],
            elements=raw["element_names"],
            data=data,
            samples={k: np.asarray(v, float) for k, v in raw.get("samples", {}).items()},
            elapsed_s=float(raw["elapsed_s"]),
            notes=list(raw.get("notes", [])),
            fingerprint=raw.get("fingerprint", ""),
        )


def _nullable(array: np.ndarray):
    """A nested list with NaN as None (JSON null)."""
    return np.where(np.isnan(array), None, array).tolist()


def _fingerprint(mech, plan: Plan) -> str:
    """A digest of what fixes a static sweep's numbers: the file as parsed, the
    overrides and the points."""
    digest = hashlib.sha256()
    spec = mech.spec.model_dump(mode="json") if mech.spec is not None else mech.name
    digest.update(
        json.dumps([spec, {k: repr(v) for k, v in sorted(mech.overrides.items())}], sort_keys=True).encode()
    )
    for name, values in [*plan.axes.items(), *(plan.points.items() if plan.sampled else [])]:
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(values, float).tobytes())
    return "statics-" + digest.hexdigest()[:24]


class _Solver:
    """The equilibrium at each point, continued from the last ones."""

    def __init__(self, mech, names: list[str]):
        self.mech = mech
        self.operating_only = set(names) <= operating_only_parameters(mech)
        self.path: list[tuple[np.ndarray, OperatingPoint]] = []

    def state(self, values: dict[str, float]):
        """(assembly, operating point) at ``values``."""
        at = np.array(list(values.values()), float)
        initial = predict_operating_point(self.path, at)
        if self.operating_only:
            mech = self.mech
            op = mech.operating_point_at(initial, **values)
        else:
            mech = self.mech.with_parameters(**values)
            op = solve_operating_point(mech.assembly, initial=initial if _same_size(initial, mech) else None)
        self.path = [*self.path[-2:], (at, op)]
        return mech.assembly, op


def _same_size(op: OperatingPoint | None, mech) -> bool:
    return op is not None and len(op.q) == mech.assembly.n


def _point(solver: _Solver, values: dict[str, float], names: dict[str, list[str]]) -> dict[str, np.ndarray]:
    """The arrays of one point (NaN where it has no equilibrium)."""
    assembly, op = solver.state(values)
    stresses = element_stresses(assembly, op)
    return {
        "displacements": np.array([op.displacements[c] for c in names["coordinates"]]),
        "holding_forces": np.array([op.holding_forces[c] for c in names["prescribed"]]),
        "axial_force_n": np.array([stresses[e].axial_force_n for e in names["elements"]]),
        "max_stress_pa": np.array([stresses[e].max_stress_pa for e in names["elements"]]),
    }


def static_sweep(
    mech,
    grid: Mapping[str, Iterable[float]] | None = None,
    samples: Mapping[str, np.ndarray] | None = None,
    checkpoint: str | None = None,
    resume: bool = False,
    progress: bool | None = None,
    on_point: Callable[[int, int], None] | None = None,
    checkpoint_every_s: float = 60.0,
) -> StaticsResult:
    """Static states of ``mech`` over a parameter ``grid`` or ``samples`` (module notes).

    Parameters
    ----------
    grid
        Parameter name → values [SI]; one axis per parameter, in the order given.
    samples
        Parameter name → values (equal lengths): one point per index.
    checkpoint
        A ``.json`` file: on Ctrl-C (and every ``checkpoint_every_s`` seconds)
        the points done are saved there, with ``done`` marking them, and
        :class:`StaticsInterrupted` is raised.
    resume
        Continue the partial result in ``checkpoint`` (it must come from the
        same mechanism, overrides and points).
    on_point
        Called as ``on_point(done, total)`` after each point.
    """
    t0 = time.perf_counter()
    plan = plan_points(mech, grid, samples)
    names = {
        "coordinates": list(mech.assembly.coordinates),
        "prescribed": [p.coordinate for p in mech.data.prescribed],
        "elements": [e.name for e in mech.assembly.elements],
    }
    fingerprint = _fingerprint(mech, plan)
    store = Store(plan.total)
    failures: list[str] = []

    def result(partial: bool) -> StaticsResult:
        return _result(
            mech, plan, store, names, failures, partial, fingerprint, store.elapsed + time.perf_counter() - t0
        )

    if resume:
        store.restore(_partial(checkpoint, fingerprint, plan))
    keeper = Keeper(checkpoint, checkpoint_every_s, lambda: result(partial=True))
    bar = progress_bar(plan.total - store.done_count, progress)
    try:
        _run(mech, plan, store, names, failures, keeper, bar, on_point)
    except KeyboardInterrupt:
        saved = keeper.save(store) if store.done_count else None
        raise StaticsInterrupted(saved, store.done_count, plan.total) from None
    finally:
        if bar is not None:
            bar.close()
    return result(partial=False)


def _run(mech, plan: Plan, store: Store, names, failures: list[str], keeper, bar, on_point) -> None:
    """Every point in grid order; points already done are solved again only to
    carry the continuation (so that a resumed sweep follows the same path)."""
    solver = _Solver(mech, list(plan.points))
    blank = {
        k: np.full(len(names[n]), np.nan)
        for k, n in zip(ARRAYS, ("coordinates", "prescribed", "elements", "elements"))
    }
    todo = np.flatnonzero(~store.done)
    last = todo[-1] if todo.size else -1
    for i in range(last + 1):
        values = {k: float(v[i]) for k, v in plan.points.items()}
        try:
            part = _point(solver, values, names)
        except ConvergenceError as exc:
            solver.path = []
            part = blank
            if not store.done[i]:
                failures.append(f"{_where(values)}: {exc}")
        if store.done[i]:
            continue
        store.put(np.array([i]), {k: v[None] for k, v in part.items()})
        if bar is not None:
            bar.update(1)
        keeper.tick(store)
        if on_point is not None:
            on_point(store.done_count, plan.total)


def _where(values: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in values.items())


def _partial(path: str | None, fingerprint: str, plan: Plan) -> StaticsResult:
    if path is None:
        raise ModelError("resume needs the result file of the interrupted static sweep")
    if not os.path.exists(path):
        raise ModelError(f"nothing to resume: `{path}` does not exist (run without --resume)")
    partial = StaticsResult.load(path)
    if partial.fingerprint != fingerprint or partial.shape != plan.shape:
        raise ModelError(
            f"`{path}` holds a different static sweep (mechanism, parameters or points differ): "
            "run without --resume, or give the file of the interrupted run"
        )
    return partial


def _result(
    mech, plan: Plan, store: Store, names, failures, partial: bool, fingerprint, elapsed
) -> StaticsResult:
    shape = plan.shape
    sizes = dict(zip(ARRAYS, (len(names[n]) for n in ("coordinates", "prescribed", "elements", "elements"))))
    data = {
        k: store.data.get(k, np.full((store.total, sizes[k]), np.nan)).reshape(shape + (sizes[k],))
        for k in ARRAYS
    }
    if partial:
        data["done"] = store.done.reshape(shape)
    done = store.done.reshape(shape)
    notes = []
    missing = int(np.count_nonzero(done & np.isnan(data["displacements"]).any(axis=-1)))
    if missing:
        first = f"; the first: {failures[0]}" if failures else ""
        notes.append(f"{missing} point(s) without a static equilibrium (NaN){first}")
    stressed = {e.name for e in mech.assembly.elements if "stress" in e.capabilities}
    unknown = [
        e
        for i, e in enumerate(names["elements"])
        if e in stressed and np.all(np.isnan(data["max_stress_pa"][..., i]))
    ]
    if unknown and missing < store.total:
        notes.append(f"stress not known (the file gives no section) for: {', '.join(unknown)}")
    if partial:
        notes.append(
            f"partial result: {store.done_count} of {store.total} points done (`done`); finish it with resume"
        )
    return StaticsResult(
        mechanism=mech.name,
        axes=plan.axes,
        coordinates=names["coordinates"],
        prescribed=names["prescribed"],
        elements=names["elements"],
        data=data,
        samples=plan.points if plan.sampled else {},
        elapsed_s=elapsed,
        notes=notes,
        fingerprint=fingerprint,
    )
