"""From a validated file to the mechanism graph.

Evaluates parameters and every numeric field (SI units), checks that the
values are physical and the names refer to declared stages, builds each
entry under ``elements`` through the element registry
(:mod:`flexnet.model.elements.registry`: a DPFM becomes two parallelograms, a
parallelogram of real beams two beams), and builds a
:class:`networkx.MultiGraph` whose nodes are stages (plus ``ground``) and
whose edges carry the :mod:`flexnet.model.elements` objects under the attribute
``element``.
All problems are collected and raised together as one :class:`SchemaError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from flexnet.errors import Problem, SchemaError
from flexnet.format.dimensions import Definition, Use, analyse, with_given
from flexnet.format.expressions import (
    MAX_MAGNITUDE,
    ExpressionError,
    evaluate,
    evaluate_array,
    names_in,
    quantity,
)
from flexnet.format.schema import GROUND, MechanismSpec
from flexnet.format.source import line_of
from flexnet.format.units import Dimension
from flexnet.model.elements import PLANE, Element, Space, element_type, space_of

if TYPE_CHECKING:
    import networkx as nx
from flexnet.model.quantities import coordinate_unit

__all__ = [
    "Stage",
    "Channel",
    "Prescription",
    "MechanismData",
    "build",
    "check_given_dimensions",
    "AXES",
    "coordinate_name",
]

#: The components of a stage's pose: x, y [m] and θ [rad] (counterclockwise).
AXES = ("x", "y", "theta")
_NAMED_DIRECTIONS = {
    "+x": (1.0, 0.0, 0.0),
    "x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}
_IN_SPACE_ONLY = ("+z", "z", "-z", "rx", "ry", "rz")


def coordinate_name(stage: str, axis: str) -> str:
    """``STAGE.x`` / ``STAGE.y``."""
    return f"{stage}.{axis}"


@dataclass(frozen=True)
class Stage:
    """A rigid stage: mass [kg], inertia about ``position`` (None: its rotations
    are held), fixed coordinates, position at rest [m].

    In the plane the inertia is the moment of inertia about the normal [kg m²];
    in space (``space``) the 3 × 3 inertia matrix in global axes [kg m²]."""

    name: str
    mass: float
    fixed: tuple[str, ...] = ()
    position: tuple[float, ...] | None = None
    label: str | None = None
    inertia: float | tuple | None = None
    space: Space = PLANE

    @property
    def rotates(self) -> bool:
        """True when the stage has a rotation coordinate (``NAME.theta``; in space
        any of ``NAME.rx .ry .rz``)."""
        return self.inertia is not None and not set(self.space.rotations) <= set(self.fixed)

    def free_axes(self) -> tuple[str, ...]:
        """The pose components that are coordinates, in the space's axis order."""
        rotations = self.space.rotations
        return tuple(
            a
            for a in self.space.axes
            if a not in self.fixed and (a not in rotations or self.inertia is not None)
        )

    def inertia_between(self, axis_a: str, axis_b: str) -> float:
        """The stage's mass matrix entry between two of its axes [kg, kg m²]."""
        rotations = self.space.rotations
        if axis_a not in rotations or axis_b not in rotations:
            return self.mass if axis_a == axis_b else 0.0
        if self.space.pose == 3:
            return self.inertia
        return float(self.inertia[rotations.index(axis_a)][rotations.index(axis_b)])


@dataclass(frozen=True)
class Channel:
    """A force (or moment) input or a displacement (or rotation) output: the
    stage and a unit direction over its pose (x, y, θ)."""

    name: str
    stage: str
    direction: np.ndarray

    @property
    def rotational(self) -> bool:
        """True for a moment input or a rotation output (``direction: theta``, or
        ``rx``, ``ry``, ``rz`` in space)."""
        half = len(self.direction) // 2 if len(self.direction) == 6 else 2
        return bool(np.any(self.direction[half:]))


@dataclass(frozen=True)
class Prescription:
    """A prescribed displacement [m] of ``coordinate``, held by a force along
    ``holder`` (a unit force pattern: the named input's, or the coordinate's own)."""

    coordinate: str
    value: float
    holder: Channel


@dataclass
class MechanismData:
    """Everything the physics needs, in SI units."""

    name: str
    parameters: dict[str, float]
    stages: dict[str, Stage]
    elements: list[Element]
    inputs: dict[str, Channel]
    outputs: dict[str, Channel]
    prescribed: list[Prescription]
    loads: list[Channel]  # direction scaled by the force [N]
    preferred_independent: list[str]
    geometric_stiffness: bool
    damping: dict[str, Any]
    file: str | None = None
    warnings: list[str] = field(default_factory=list)
    #: Element name → where it is defined in the file (``elements.3, line 41``).
    sources: dict[str, str] = field(default_factory=dict)
    #: Element name → the path of its entry (``elements.3``).
    origins: dict[str, str] = field(default_factory=dict)
    #: Parameter name → its dimension (None where no use constrains it; see :mod:`flexnet.format.dimensions`).
    parameter_dimensions: dict[str, Dimension | None] = field(default_factory=dict)
    #: What the dimensional analysis read: the parameters' definitions and the fields' uses.
    dimension_inputs: tuple[tuple[Definition, ...], tuple[Use, ...]] = ((), ())
    #: The plane or space (``space: 3d``): the components of a stage's pose.
    space: Space = PLANE

    @cached_property
    def graph(self) -> nx.MultiGraph:
        """Stages (and ``ground``) as nodes, elements as edges (attribute ``element``),
        built on first use (networkx takes a fifth of a second to import)."""
        return _graph(self.stages, self.elements)

    def where(self, element: str) -> str:
        """``name (elements.3, line 41)`` for messages."""
        place = self.sources.get(element)
        return f"{element} ({place})" if place else element


class _Resolver:
    """Evaluates fields with their paths, collecting every problem; also the
    context the element builders of :mod:`flexnet.model.elements.registry` see."""

    max_magnitude = MAX_MAGNITUDE

    def __init__(self, lines: Mapping[str, int], file: str | None, declared: Mapping[str, Any] | None = None):
        self.lines = lines
        self.file = file
        self.names: dict[str, float] = {}
        self.problems: list[Problem] = []
        #: Parameters that could not be evaluated; fields using them are not
        #: reported again (the parameter's own problem says it all).
        self.failed: set[str] = set()
        self.declared = declared or {}
        self.stages: dict[str, Stage] = {}
        #: What :func:`flexnet.format.dimensions.analyse` checks, gathered as fields are evaluated.
        self.definitions: list[Definition] = []
        self.uses: list[Use] = []
        self.dimensions: dict[str, Dimension | None] = {}
        #: The plane or space of the file (its ``space`` field).
        self.space: Space = PLANE

    def problem(self, path: str, message: str) -> None:
        self.problems.append(Problem(path, message, line_of(self.lines, path)))

    def number(self, value: Any, path: str, unit: str | None = None, positive: bool = False) -> float:
        """The value [SI] of a field expecting ``unit`` (an SI unit text, ``""``
        dimensionless, None unchecked); its dimension is checked by
        :meth:`check_dimensions` once every field is read."""
        try:
            result = evaluate(value, self.names)
            if isinstance(value, str):
                self._use(value, path, unit)
        except ExpressionError as exc:
            if not _names(value) & self.failed:
                self.problem(path, str(exc))
            return math.nan
        if positive and not result > 0:
            self.problem(path, f"must be positive, got {result:g}")
        return result

    def _use(self, text: str, path: str, unit: str | None) -> None:
        given = quantity(text)
        expected = None if unit is None else Dimension.of(unit)
        if given is None and names_in(text):
            self.uses.append(Use(path, line_of(self.lines, path), text, None, expected, unit or ""))
        elif given is not None and expected is not None:
            self.uses.append(Use(path, line_of(self.lines, path), text, given[1], expected, unit))

    def parameter(self, name: str, value: Any, declared: Any, overridden: bool = False) -> None:
        """Evaluate parameter ``name`` (``value``: the file's ``declared`` one,
        or an override) into :attr:`names`, and record where its dimension
        comes from: an override with units or an expression has its own, a
        bare one keeps that of the ``declared`` value it replaces."""
        path = f"parameters.{name}"
        try:
            self.names[name] = evaluate(value, self.names)
        except ExpressionError as exc:
            if not _names(value) & self.failed:
                self.problem(path, str(exc))
            self.failed.add(name)
            self.definitions.append(Definition(name, path, line_of(self.lines, path)))
            return
        own = overridden and isinstance(value, str)
        self.definitions.append(self._definition(name, path, value if own else declared, own))

    def _definition(self, name: str, path: str, source: Any, override: bool) -> Definition:
        """The :class:`~flexnet.format.dimensions.Definition` of a parameter whose
        dimension comes from ``source``: a bare number, a quantity or an expression."""
        line = line_of(self.lines, path)
        if not isinstance(source, str):
            return Definition(name, path, line)
        try:
            given = quantity(source)
        except ExpressionError:  # an unknown unit in the file, reported unless overridden
            return Definition(name, path, line)
        origin = f"{'set to' if override else 'declared as'} `{source.strip()}`"
        if given is not None:
            return Definition(name, path, line, dimension=given[1], origin=origin, override=override)
        return Definition(name, path, line, text=source, origin=origin if override else "", override=override)

    def check_dimensions(self) -> None:
        """Check every number's dimension (:func:`flexnet.format.dimensions.analyse`);
        the problems found go first, as they explain any odd value."""
        analysis = analyse(tuple(self.definitions), tuple(self.uses))
        self.problems[:0] = analysis.problems
        self.dimensions = dict(analysis.dimensions)

    def point(self, value: Any, path: str) -> np.ndarray:
        """A point [m] given as ``[x, y]`` (``[x, y, z]`` in space)."""
        dim = self.space.dim
        if len(value) != dim:
            self.problem(
                path, self._size_message(len(value), "a point", "[x, y]" if dim == 2 else "[x, y, z]")
            )
            return np.full(dim, np.nan)
        return np.array([self.number(v, f"{path}.{i}", "m") for i, v in enumerate(value)])

    def _size_message(self, size: int, what: str, form: str) -> str:
        """Why a vector of ``size`` components does not fit this file's space."""
        if self.space.dim == 2 and size == 3:
            return (
                f"{what} has three components, which is for files in space: add `space: 3d`, or write {form}"
            )
        return f"{what} here is {form}, got {size} components"

    def direction(self, value: Any, path: str) -> np.ndarray:
        """A unit vector of the plane (or of space): a named axis or ``[dx, dy]`` (``[dx, dy, dz]``)."""
        dim = self.space.dim
        fallback = np.eye(dim)[0]
        if isinstance(value, str):
            if value in ("theta", "rx", "ry", "rz"):
                named = "+x, -x, +y, -y" + (", +z, -z" if dim == 3 else "")
                self.problem(
                    path, f"`{value}` is not a direction of translation here; use {named} or a vector"
                )
                return fallback
            if dim == 2 and value in _IN_SPACE_ONLY:
                self.problem(
                    path, f"`{value}` is a direction in space; this file is planar (add `space: 3d`)"
                )
                return fallback
            return np.array(_NAMED_DIRECTIONS[value][:dim])
        if len(value) != dim:
            self.problem(
                path,
                self._size_message(len(value), "the direction", "[dx, dy]" if dim == 2 else "[dx, dy, dz]"),
            )
            return fallback
        vec = np.array([self.number(v, f"{path}.{i}") for i, v in enumerate(value)])
        norm = float(np.linalg.norm(vec))
        if not np.all(np.isfinite(vec)):
            return fallback
        if norm == 0:
            self.problem(path, "the direction vector is zero")
            return fallback
        return vec / norm

    def pose_direction(self, value: Any, path: str) -> np.ndarray:
        """A unit direction over a pose: ``theta`` or a planar direction (x, y, θ);
        in space ``rx``, ``ry``, ``rz`` or a direction (x, y, z, rx, ry, rz)."""
        space = self.space
        if isinstance(value, str) and value in space.rotations:
            return np.eye(space.pose)[space.axes.index(value)]
        if space.pose == 6 and value == "theta":
            self.problem(path, "`theta` is the rotation of a planar file; in space use rx, ry or rz")
            return np.eye(6)[5]
        if space.pose == 3 and value in ("rx", "ry", "rz"):
            self.problem(
                path,
                f"`{value}` is a rotation in space; this file is planar (use `theta`, or add `space: 3d`)",
            )
            return np.eye(3)[2]
        return np.concatenate([self.direction(value, path), np.zeros(space.pose - space.dim)])

    def stage(self, name: str, path: str, allow_ground: bool = True) -> str:
        if name == GROUND and allow_ground:
            return name
        if name not in self.declared:
            known = ", ".join(sorted(self.declared)) or "none"
            self.problem(path, f"stage `{name}` is not declared under `stages` (declared: {known})")
        return name

    def position(self, name: str) -> np.ndarray | None:
        """Position at rest [m] of a stage, or None (ground, unknown or not given)."""
        stage = self.stages.get(name)
        if stage is None or stage.position is None:
            return None
        return np.asarray(stage.position, float)

    def rotates(self, name: str) -> bool:
        stage = self.stages.get(name)
        return bool(stage and stage.rotates)

    def acts_only_on_fixed(self, pose_direction: np.ndarray, name: str) -> bool:
        """True when ``pose_direction`` has no component along a coordinate of stage ``name``."""
        if not np.all(np.isfinite(pose_direction)):
            return False
        if name != GROUND and name not in self.stages:
            return False
        free = () if name == GROUND else self.stages[name].free_axes()
        return all(pose_direction[k] == 0 for k, axis in enumerate(self.space.axes) if axis in free)

    def raise_if_any(self) -> None:
        if self.problems:
            raise SchemaError(self.problems, file=self.file)


def _resolve_parameters(spec: MechanismSpec, overrides: Mapping[str, Any], res: _Resolver) -> None:
    """Evaluate parameters in dependency order (a parameter may use others)."""
    undeclared = sorted(set(overrides) - set(spec.parameters))
    for name in undeclared:
        declared = ", ".join(sorted(spec.parameters)) or "none"
        res.problems.append(
            Problem(f"parameters.{name}", f"cannot set `{name}`: no such parameter (declared: {declared})")
        )
    raw = {**spec.parameters, **{k: v for k, v in overrides.items() if k in spec.parameters}}
    pending = dict(raw)
    while pending:
        known = set(res.names) | res.failed
        ready = [n for n, v in pending.items() if _names(v) <= known]
        if not ready:
            _report_unresolved(pending, known, res)
            res.failed.update(pending)
            return
        for n in ready:
            res.parameter(n, pending.pop(n), spec.parameters[n], n in overrides)


def _report_unresolved(pending: Mapping[str, Any], known: set[str], res: _Resolver) -> None:
    """Report parameters using undeclared names, and cycles of definitions;
    parameters that merely depend on those are not reported again."""
    import networkx as nx  # only for a file in error

    uses = nx.DiGraph()
    for n, v in pending.items():
        uses.add_node(n)
        uses.add_edges_from((n, m) for m in _names(v) if m in pending)
        unknown = sorted(_names(v) - known - set(pending))
        if unknown:
            res.problem(f"parameters.{n}", f"unknown name `{unknown[0]}`")
    for component in nx.strongly_connected_components(uses):
        cycle = sorted(component)
        if len(cycle) > 1 or uses.has_edge(cycle[0], cycle[0]):
            for n in cycle:
                res.problem(f"parameters.{n}", f"circular definition: {' → '.join([*cycle, cycle[0]])}")


def _names(value: Any) -> set[str]:
    try:
        return names_in(value)
    except ExpressionError:
        return set()


def _elements(spec: MechanismSpec, res: _Resolver) -> tuple[list[Element], dict[str, str], dict[str, str]]:
    """The elements, through the registry, where each comes from in the file
    (``elements.3, line 41``) and the path of its entry (``elements.3``)."""
    elements: list[Element] = []
    names: dict[str, str] = {}
    origin: dict[str, str] = {}
    for i, e in enumerate(spec.elements):
        path = f"elements.{i}"
        kind = element_type(e.type)
        name = e.name or f"{kind.prefix}{i + 1}"
        if name in names:
            res.problem(f"{path}.name", f"duplicate element name `{name}` (also {names[name]})")
        names[name] = path
        built = kind.build(e, name, path, res)
        if res.space.pose == 6 and any("space" not in el.capabilities for el in built):
            res.problem(
                path, f"`{e.type}` elements act in the plane only; this file is in space (`space: 3d`)"
            )
            built = []
        for element in built:
            if element.a == element.b:
                res.problem(path, f"element `{name}` joins stage `{element.a}` to itself")
                break
        for element in built:
            origin[element.name] = path
        elements += built
    sources = {}
    for e in elements:  # a module's elements come from its entry
        line = line_of(dict(res.lines), origin[e.name])
        sources[e.name] = f"{origin[e.name]}, line {line}" if line is not None else origin[e.name]
    return elements, sources, origin


def _channel(name: str, stage: str, direction: Any, path: str, res: _Resolver, what: str) -> Channel:
    res.stage(stage, f"{path}.stage", allow_ground=False)
    channel = Channel(name, stage, res.pose_direction(direction, f"{path}.direction"))
    rotations = res.space.rotations
    if stage in res.stages and direction in rotations and not res.stages[stage].rotates:
        res.problem(
            f"{path}.direction",
            f"{what} `{name}` acts on the rotation of stage `{stage}`, which does not rotate "
            f"(give it an `inertia`, and do not fix `{direction}`)",
        )
    elif stage in res.stages and res.acts_only_on_fixed(channel.direction, stage):
        fixed = ", ".join(coordinate_name(stage, a) for a in res.stages[stage].fixed)
        effect = "read zero" if what == "output" else "do nothing"
        res.problem(
            f"{path}.direction",
            f"{what} `{name}` acts along {fixed}, which a bearing fixes (`stages.{stage}.fixed`); it would {effect}",
        )
    return channel


def _coordinate_channel(text: str, path: str, res: _Resolver) -> Channel | None:
    stage, _, axis = text.rpartition(".")
    axes = res.space.axes
    if axis not in axes or not stage:
        names = (
            "STAGE.x, STAGE.y or STAGE.theta" if res.space.pose == 3 else "STAGE.x, .y, .z, .rx, .ry or .rz"
        )
        res.problem(path, f"`{text}` is not a coordinate; write {names}")
        return None
    if stage not in res.stages:
        res.problem(path, f"stage `{stage}` is not declared under `stages`")
        return None
    if axis in res.space.rotations and res.stages[stage].inertia is None:
        res.problem(
            path, f"stage `{stage}` does not rotate (give it an `inertia`), so `{text}` is not a coordinate"
        )
        return None
    if axis in res.stages[stage].fixed:
        res.problem(path, f"coordinate `{text}` is fixed by a bearing")
        return None
    return Channel(text, stage, np.eye(len(axes))[axes.index(axis)])


def _operating_point(spec, inputs, res):
    prescribed = []
    for i, p in enumerate(spec.operating_point.prescribed):
        path = f"operating_point.prescribed.{i}"
        target = _coordinate_channel(p.coordinate, f"{path}.coordinate", res)
        value = res.number(p.value, f"{path}.value", coordinate_unit(p.coordinate))
        if target is None:
            continue
        if p.held_by is None:
            holder = target
        elif p.held_by in inputs:
            holder = inputs[p.held_by]
        else:
            if p.held_by.rpartition(".")[2] not in res.space.axes:
                declared = ", ".join(inputs) or "none"
                res.problem(
                    f"{path}.held_by",
                    f"`{p.held_by}` is neither an input (declared: {declared}) nor a coordinate STAGE.x / STAGE.y",
                )
                continue
            holder = _coordinate_channel(p.held_by, f"{path}.held_by", res)
            if holder is None:
                continue
        prescribed.append(Prescription(p.coordinate, value, holder))
    seen = [p.coordinate for p in prescribed]
    for c in {c for c in seen if seen.count(c) > 1}:
        res.problem("operating_point.prescribed", f"coordinate `{c}` is prescribed twice")
    loads = [_load(i, load, res) for i, load in enumerate(spec.operating_point.loads)]
    return prescribed, loads


def _load(i: int, load, res: _Resolver, check: bool = True) -> Channel:
    """A static load: direction × force [N] (or moment [N m] about θ)."""
    path = f"operating_point.loads.{i}"
    if check:
        ch = _channel(f"load{i + 1}", load.stage, load.direction, path, res, "load")
        direction = ch.direction
    else:
        direction = res.pose_direction(load.direction, f"{path}.direction")
    unit = "N*m" if load.direction in ("theta", "rx", "ry", "rz") else "N"
    force = res.number(load.force, f"{path}.force", unit)
    return Channel(f"load{i + 1}", load.stage, direction * force)


def _stages(spec: MechanismSpec, res: _Resolver) -> dict[str, Stage]:
    stages = {}
    for name, s in spec.stages.items():
        path = f"stages.{name}"
        if name == GROUND:
            res.problem(path, "`ground` is implicit and fixed; do not declare it")
        if "." in name:
            res.problem(path, f"stage name `{name}` may not contain a dot")
        mass = res.number(s.mass, f"{path}.mass", "kg", positive=True)
        inertia = None
        if s.inertia is not None:
            inertia = _inertia(s.inertia, f"{path}.inertia", res)
            if s.position is None:
                res.problem(
                    f"{path}.position",
                    f"stage `{name}` has an `inertia`, so it needs a `position`: its reference point and "
                    "centre of mass [m]",
                )
        position = None
        if s.position is not None:
            position = tuple(float(v) for v in res.point(s.position, f"{path}.position"))
        for axis in s.fixed:
            if axis not in res.space.axes:
                res.problem(f"{path}.fixed", _not_an_axis(axis, res.space))
        fixed = tuple(dict.fromkeys(a for a in s.fixed if a in res.space.axes))
        stages[name] = Stage(name, mass, fixed, position, s.label, inertia, res.space)
    return stages


def _not_an_axis(axis: str, space: Space) -> str:
    if space.pose == 3:
        return f"`{axis}` is a coordinate of a stage in space; this file is planar (add `space: 3d`)"
    return f"`{axis}` is the rotation of a planar file; a stage in space has rx, ry and rz"


def _inertia(value: Any, path: str, res: _Resolver):
    """A stage's inertia [kg m²]: one number in the plane; in space three principal
    values about axes parallel to x, y, z, or a symmetric positive-definite 3 × 3 matrix."""
    unit = "kg*m^2"
    if res.space.pose == 3:
        if not isinstance(value, (str, int, float)):
            res.problem(
                path, "a planar stage's inertia is one number [kg m^2] (three values are for `space: 3d`)"
            )
            return math.nan
        return res.number(value, path, unit, positive=True)
    if isinstance(value, (str, int, float)):
        res.problem(
            path,
            "in space a stage's inertia is three principal values [Ixx, Iyy, Izz] or a 3 x 3 matrix [kg m^2]",
        )
        return None
    rows = list(value)
    if len(rows) == 3 and all(isinstance(r, (str, int, float)) for r in rows):
        J = np.diag([res.number(v, f"{path}.{i}", unit, positive=True) for i, v in enumerate(rows)])
    elif len(rows) == 3 and all(not isinstance(r, (str, int, float)) and len(r) == 3 for r in rows):
        J = np.array(
            [[res.number(v, f"{path}.{i}.{j}", unit) for j, v in enumerate(r)] for i, r in enumerate(rows)]
        )
    else:
        res.problem(path, "give three principal values [Ixx, Iyy, Izz] or a 3 x 3 matrix [kg m^2]")
        return None
    if np.all(np.isfinite(J)) and (
        np.abs(J - J.T).max() > 1e-12 * np.abs(J).max() or np.linalg.eigvalsh(J).min() <= 0
    ):
        res.problem(path, "the inertia matrix must be symmetric and positive definite")
    return tuple(tuple(float(v) for v in row) for row in J)


def _graph(stages: Mapping[str, Stage], elements: list[Element]) -> nx.MultiGraph:
    import networkx as nx

    graph = nx.MultiGraph()
    graph.add_node(GROUND, stage=None)
    for stage in stages.values():
        graph.add_node(stage.name, stage=stage)
    for element in elements:
        graph.add_edge(element.a, element.b, key=element.name, element=element)
    return graph


def build(
    spec: MechanismSpec,
    overrides: Mapping[str, Any] | None = None,
    lines: Mapping[str, int] | None = None,
    file: str | None = None,
    allow_free: bool = False,
) -> MechanismData:
    """Evaluate a validated :class:`MechanismSpec` into :class:`MechanismData`.

    Parameters
    ----------
    spec
        The validated file.
    overrides
        Parameter values replacing the defaults (numbers [SI] or expressions).
    lines
        Field path → line map, for messages.
    file
        File name, for messages.
    allow_free
        Accept groups of stages with no path to ground (free-floating
        assemblies, whose rigid-body modes are at 0 Hz); by default they are
        an error.

    Raises
    ------
    SchemaError
        Listing every problem found.
    """
    res = _Resolver(lines or {}, file, spec.stages)
    res.space = space_of(spec.space)
    _resolve_parameters(spec, overrides or {}, res)
    stages = res.stages = _stages(spec, res)
    elements, sources, origins = _elements(spec, res)
    elements = _independent_rotation_ties(elements, stages)
    inputs = {
        n: _channel(n, c.stage, c.direction, f"inputs.{n}", res, "input") for n, c in spec.inputs.items()
    }
    outputs = {
        n: _channel(n, c.stage, c.direction, f"outputs.{n}", res, "output") for n, c in spec.outputs.items()
    }
    prescribed, loads = _operating_point(spec, inputs, res)
    for i, c in enumerate(spec.independent):
        _coordinate_channel(c, f"independent.{i}", res)
    damping = {
        "model": spec.damping.model,
        "ratio": res.number(spec.damping.ratio, "damping.ratio", ""),
        "alpha": res.number(spec.damping.alpha, "damping.alpha", "1/s"),
        "beta": res.number(spec.damping.beta, "damping.beta", "s"),
    }
    res.check_dimensions()
    res.raise_if_any()
    joined = {end for e in elements for end in (e.a, e.b)}
    for name in stages:
        if name not in joined:
            res.problem(f"stages.{name}", f"stage `{name}` is not connected to anything by an element")
    if not allow_free:
        _check_grounded(stages, elements, res)
    res.raise_if_any()
    return MechanismData(
        name=spec.name or (file and file.rsplit("/", 1)[-1].removesuffix(".yaml")) or "mechanism",
        parameters=dict(res.names),
        stages=stages,
        elements=elements,
        inputs=inputs,
        outputs=outputs,
        prescribed=prescribed,
        loads=loads,
        preferred_independent=list(spec.independent),
        geometric_stiffness=spec.geometric_stiffness,
        damping=damping,
        file=file,
        sources=sources,
        origins=origins,
        parameter_dimensions=res.dimensions,
        dimension_inputs=(tuple(res.definitions), tuple(res.uses)),
        space=res.space,
    )


def check_given_dimensions(data: MechanismData, given: Mapping[str, tuple[Dimension, str]]) -> None:
    """Check that parameters may take the dimensions ``given`` (name →
    dimension and where it comes from, such as "given by `--grid L=45mm:50mm:3`")
    against every use the file makes of them.

    Raises
    ------
    SchemaError
        Naming each field that would contradict them, the parameters and
        both dimensions.
    """
    definitions, uses = data.dimension_inputs
    analysis = analyse(with_given(definitions, given), uses)
    if analysis.problems:
        raise SchemaError(list(analysis.problems), file=data.file)


def _independent_rotation_ties(elements: list[Element], stages: Mapping[str, Stage]) -> list[Element]:
    """Keep the rotational ties (θ_b - θ_a = 0 of ideal parallelograms) that form
    a forest over the rotating stages, with every stage that does not rotate
    (and ground) as one node: a tie closing a loop is implied by the others, and
    keeping it would make the constraints redundant."""
    parent: dict[str, str] = {}

    def root(name: str) -> str:
        name = name if name in stages and stages[name].rotates else GROUND
        while parent.get(name, name) != name:
            name = parent[name]
        return name

    kept = []
    for e in elements:
        if e.ties_rotation:
            a, b = root(e.a), root(e.b)
            if a == b:
                e = e.untied()
            else:
                parent[a] = b
        kept.append(e)
    return kept


def _free_motions(group: set[str], stages: Mapping[str, Stage]) -> list[str]:
    """Rigid-body motions of a group without an element to ground that its
    bearings leave free: a translation along x or y no bearing of the group
    holds, and, when a stage of it rotates, the rotation of the group unless a
    bearing holds a rotation or translations of two of its stages are held."""
    held = {axis for n in group for axis in stages[n].fixed}
    space = next(iter(stages.values())).space
    free = [axis for axis in space.translations if axis not in held]
    rotates = any(stages[n].rotates for n in group)
    pinned = [n for n in group if set(stages[n].fixed) & set(space.translations)]
    if rotates and not set(space.rotations) <= held and len(pinned) < 2:
        free.append("rotation")
    return free


def _groups(stages: Mapping[str, Stage], elements: list[Element]) -> list[tuple[set[str], bool]]:
    """The groups of stages joined by elements (ground left out), each with
    whether an element joins it to ground (a union-find over the elements)."""
    parent = {name: name for name in stages}

    def root(name: str) -> str:
        while parent[name] != name:
            parent[name] = parent[parent[name]]
            name = parent[name]
        return name

    for e in elements:
        if GROUND not in (e.a, e.b):
            parent[root(e.a)] = root(e.b)
    grounded = {root(end) for e in elements if GROUND in (e.a, e.b) for end in (e.a, e.b) if end != GROUND}
    groups: dict[str, set[str]] = {}
    for name in stages:
        groups.setdefault(root(name), set()).add(name)
    return [(members, key in grounded) for key, members in groups.items()]


def _check_grounded(stages: Mapping[str, Stage], elements: list[Element], res: _Resolver) -> None:
    """Every group of stages needs a path to ground: an element to ground, or
    bearings that hold every rigid-body motion of the group."""
    for group, to_ground in _groups(stages, elements):
        if to_ground:
            continue
        free = _free_motions(group, stages)
        if not free:
            continue
        names = ", ".join(f"`{n}`" for n in sorted(group))
        first = sorted(group)[0]
        plural = len(group) > 1
        if any(stages[n].fixed for n in group):
            how, modes = (
                f"no element to ground, and no bearing holds {' or '.join(free)}",
                f" ({', '.join(free)})",
            )
        else:
            how, modes = "no element to ground and no bearing", ""
        res.problem(
            f"stages.{first}",
            f"stage{'s' if plural else ''} {names} {'have' if plural else 'has'} no path to ground ({how}): "
            f"the mechanism would float freely with 0 Hz rigid-body modes{modes}",
        )


def operating_values_many(
    spec: MechanismSpec,
    overrides: Mapping[str, Any],
    varying: Mapping[str, np.ndarray],
    file: str | None = None,
) -> tuple[np.ndarray, list[tuple[Channel, np.ndarray]]]:
    """:func:`operating_values` at many points at once: ``overrides`` fixed and
    the parameters in ``varying`` taking one value per point [SI].

    The file is checked (and every problem raised) at the first point, as
    :func:`operating_values` does; then the fields that depend on the varying
    parameters are evaluated over arrays of them.  Returns the prescribed
    displacements (points × prescriptions) [m, rad] and, per load, its channel
    with a unit direction and its force at each point [N or N m].
    """
    count = len(next(iter(varying.values())))
    first = {k: float(v[0]) for k, v in varying.items()}
    targets0, _ = operating_values(spec, {**overrides, **first}, file)  # checks, raises
    res = _Resolver({}, file, spec.stages)
    res.space = space_of(spec.space)
    _resolve_parameters(spec, {**overrides, **first}, res)
    values = _parameter_arrays(spec, overrides, varying, res.names, count)
    op = spec.operating_point
    targets = np.column_stack(
        [_field_array(p.value, values, targets0[i], count) for i, p in enumerate(op.prescribed)]
    ).reshape(count, len(op.prescribed))
    loads = []
    for i, load in enumerate(op.loads):
        path = f"operating_point.loads.{i}"
        direction = res.pose_direction(load.direction, f"{path}.direction")
        force0 = res.number(load.force, f"{path}.force")
        loads.append(
            (Channel(f"load{i + 1}", load.stage, direction), _field_array(load.force, values, force0, count))
        )
    return targets, loads


def _parameter_arrays(
    spec, overrides, varying, resolved: Mapping[str, float], count: int
) -> dict[str, np.ndarray]:
    """Every parameter's value at each point [SI]: the varying ones as given, those
    whose expressions use them evaluated over arrays, the others as resolved."""
    values = {n: np.full(count, v) for n, v in resolved.items()}
    values.update({n: np.asarray(v, float) for n, v in varying.items()})
    raw = {n: overrides.get(n, v) for n, v in spec.parameters.items() if n not in varying}
    pending = {n: v for n, v in raw.items() if isinstance(v, str) and _names(v)}
    moved = set(varying)
    while pending:
        ready = [n for n, v in pending.items() if not (_names(v) & set(pending))]
        if not ready:  # a cycle: the first point's check has reported it
            break
        for n in ready:
            if _names(pending[n]) & moved:
                values[n] = np.broadcast_to(evaluate_array(pending[n], values), (count,))
                moved.add(n)
            del pending[n]
    return values


def _field_array(value: Any, values: Mapping[str, np.ndarray], first: float, count: int) -> np.ndarray:
    """A field's value at each point: an expression over the parameters' arrays,
    or the (constant) value at the first point."""
    if isinstance(value, str) and _names(value):
        return np.broadcast_to(evaluate_array(value, values), (count,)).astype(float)
    return np.full(count, float(first))


def operating_values(
    spec: MechanismSpec, overrides: Mapping[str, Any], file: str | None = None
) -> tuple[np.ndarray, list[Channel]]:
    """Prescribed displacements [m] and static loads (direction × force [N])
    for parameter ``overrides``.

    Evaluates only the parameters and the ``operating_point`` fields, in
    the order :func:`build` puts them in ``MechanismData.prescribed`` and
    ``.loads``, so a study can move the operating point without rebuilding
    the mechanism.
    """
    res = _Resolver({}, file, spec.stages)
    res.space = space_of(spec.space)
    _resolve_parameters(spec, overrides, res)
    op = spec.operating_point
    targets = [
        res.number(
            p.value,
            f"operating_point.prescribed.{i}.value",
            coordinate_unit(p.coordinate),
        )
        for i, p in enumerate(op.prescribed)
    ]
    loads = [_load(i, load, res, check=False) for i, load in enumerate(op.loads)]
    res.check_dimensions()  # cached: the same analysis at every point of a sweep
    res.raise_if_any()
    return np.array(targets), loads
