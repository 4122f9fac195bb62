"""From a validated file to the mechanism graph.

Evaluates parameters and every numeric field (SI units), checks that the
values are physical and the names refer to declared stages, expands DPFMs
into two parallelograms, and builds a :class:`networkx.MultiGraph` whose
nodes are stages (plus ``ground``) and whose edges carry the
:mod:`flexnet.elements` objects under the attribute ``element``.
All problems are collected and raised together as one :class:`SchemaError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np

from .elements import Element, Parallelogram, Spring
from .errors import Problem, SchemaError
from .expressions import MAX_MAGNITUDE, ExpressionError, evaluate, names_in
from .schema import GROUND, DPFMSpec, MechanismSpec, ParallelogramSpec, SpringSpec
from .source import line_of

__all__ = ["Stage", "Channel", "Prescription", "MechanismData", "build", "AXES", "coordinate_name"]

AXES = ("x", "y")
_NAMED_DIRECTIONS = {
    "+x": (1.0, 0.0),
    "x": (1.0, 0.0),
    "-x": (-1.0, 0.0),
    "+y": (0.0, 1.0),
    "y": (0.0, 1.0),
    "-y": (0.0, -1.0),
}


def coordinate_name(stage: str, axis: str) -> str:
    """``STAGE.x`` / ``STAGE.y``."""
    return f"{stage}.{axis}"


@dataclass(frozen=True)
class Stage:
    """A rigid stage: mass [kg], fixed coordinates, drawing position [m]."""

    name: str
    mass: float
    fixed: tuple[str, ...] = ()
    position: tuple[float, float] | None = None
    label: str | None = None


@dataclass(frozen=True)
class Channel:
    """A force input or displacement output: stage and unit direction."""

    name: str
    stage: str
    direction: np.ndarray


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
    graph: nx.MultiGraph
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

    def where(self, element: str) -> str:
        """``name (elements.3, line 41)`` for messages."""
        place = self.sources.get(element)
        return f"{element} ({place})" if place else element


class _Resolver:
    """Evaluates fields with their paths, collecting every problem."""

    def __init__(self, lines: Mapping[str, int], file: str | None):
        self.lines = lines
        self.file = file
        self.names: dict[str, float] = {}
        self.problems: list[Problem] = []
        #: Parameters that could not be evaluated; fields using them are not
        #: reported again (the parameter's own problem says it all).
        self.failed: set[str] = set()

    def problem(self, path: str, message: str) -> None:
        self.problems.append(Problem(path, message, line_of(dict(self.lines), path)))

    def number(self, value: Any, path: str, unit: str | None = None, positive: bool = False) -> float:
        try:
            result = evaluate(value, self.names, unit)
        except ExpressionError as exc:
            if not _names(value) & self.failed:
                self.problem(path, str(exc))
            return math.nan
        if positive and not result > 0:
            self.problem(path, f"must be positive, got {result:g}")
        return result

    def direction(self, value: Any, path: str) -> np.ndarray:
        if isinstance(value, str):
            return np.array(_NAMED_DIRECTIONS[value])
        vec = np.array([self.number(v, f"{path}.{i}") for i, v in enumerate(value)])
        norm = float(np.hypot(*vec))
        if not np.all(np.isfinite(vec)):
            return np.array([1.0, 0.0])
        if norm == 0:
            self.problem(path, "the direction vector is zero")
            return np.array([1.0, 0.0])
        return vec / norm

    def stage(self, name: str, path: str, stages: Mapping[str, Any], allow_ground: bool = True) -> str:
        if name == GROUND and allow_ground:
            return name
        if name not in stages:
            known = ", ".join(sorted(stages)) or "none"
            self.problem(path, f"stage `{name}` is not declared under `stages` (declared: {known})")
        return name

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
            value = res.number(pending.pop(n), f"parameters.{n}")
            if math.isfinite(value):
                res.names[n] = value
            else:
                res.failed.add(n)


def _report_unresolved(pending: Mapping[str, Any], known: set[str], res: _Resolver) -> None:
    """Report parameters using undeclared names, and cycles of definitions;
    parameters that merely depend on those are not reported again."""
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


def _stiffness(spec: ParallelogramSpec | DPFMSpec, length: float, path: str, res: _Resolver):
    """Transverse stiffness [N/m]: given, or count·12·E'·I/L³ from the beam."""
    if spec.stiffness is not None:
        return res.number(spec.stiffness, f"{path}.stiffness", "N/m", positive=True), None
    beam = spec.beam
    b = f"{path}.beam"
    thickness = res.number(beam.thickness, f"{b}.thickness", "m", positive=True)
    height = res.number(beam.height, f"{b}.height", "m", positive=True)
    modulus = res.number(beam.E, f"{b}.E", "Pa", positive=True)
    nu = res.number(beam.nu, f"{b}.nu", "")
    if math.isfinite(nu) and not (-1.0 < nu < 0.5):
        res.problem(f"{b}.nu", f"Poisson's ratio must lie in (-1, 0.5), got {nu:g}")
    if not (
        all(v > 0 and math.isfinite(v) for v in (thickness, height, modulus, length)) and -1.0 < nu < 0.5
    ):
        return math.nan, None  # already reported
    bending = modulus / (1 - nu**2) if beam.modulus == "plate" else modulus
    inertia = height * thickness**3 / 12
    stiffness = beam.count * 12 * bending * inertia / length**3
    if not 0 < stiffness <= MAX_MAGNITUDE:
        res.problem(b, f"the beams give a transverse stiffness of {stiffness:.3g} N/m, which is not physical")
    return stiffness, (bending, inertia, beam.count)


def _parallelogram(name, a, b, direction, length, stiffness, section) -> Parallelogram:
    return Parallelogram(name, a, b, direction=direction, length=length, stiffness=stiffness, section=section)


def _elements(spec: MechanismSpec, res: _Resolver) -> tuple[list[Element], dict[str, str]]:
    """The elements, and where each comes from in the file (``elements.3, line 41``)."""
    elements: list[Element] = []
    names: dict[str, str] = {}
    for i, e in enumerate(spec.elements):
        path = f"elements.{i}"
        default = {ParallelogramSpec: "p", DPFMSpec: "dpfm", SpringSpec: "k"}[type(e)] + str(i + 1)
        name = e.name or default
        if name in names:
            res.problem(f"{path}.name", f"duplicate element name `{name}` (also {names[name]})")
        names[name] = path
        if isinstance(e, SpringSpec):
            a = res.stage(e.from_, f"{path}.from", spec.stages)
            b = res.stage(e.to, f"{path}.to", spec.stages)
            axis = res.direction(e.axis, f"{path}.axis")
            k = res.number(e.stiffness, f"{path}.stiffness", "N/m", positive=True)
            ends = [x for x in (a, b) if x == GROUND or x in spec.stages]
            if len(ends) == 2 and all(_only_fixed(axis, x, spec) for x in ends):
                res.problem(
                    f"{path}.axis", f"spring `{name}` acts only along fixed coordinates; it would do nothing"
                )
            elements.append(Spring(name, a, b, axis=axis, stiffness=k))
            continue
        length = res.number(e.length, f"{path}.length", "m", positive=True)
        k, section = _stiffness(e, length, path, res)
        d = res.direction(e.direction, f"{path}.direction")
        if isinstance(e, ParallelogramSpec):
            a = res.stage(e.from_, f"{path}.from", spec.stages)
            b = res.stage(e.to, f"{path}.to", spec.stages)
            elements.append(_parallelogram(name, a, b, d, length, k, section))
        else:
            p = res.stage(e.primary, f"{path}.primary", spec.stages)
            s = res.stage(e.secondary, f"{path}.secondary", spec.stages, allow_ground=False)
            r = res.stage(e.reference, f"{path}.reference", spec.stages)
            elements.append(_parallelogram(f"{name}.ps", p, s, d, length, k, section))
            elements.append(_parallelogram(f"{name}.sr", s, r, -d, length, k, section))
        if elements[-1].a == elements[-1].b:
            res.problem(path, f"element `{name}` joins stage `{elements[-1].a}` to itself")
    sources = {}
    for e in elements:  # a DPFM's two parallelograms come from its entry
        path = names.get(e.name) or names[e.name.rpartition(".")[0]]
        line = line_of(dict(res.lines), path)
        sources[e.name] = f"{path}, line {line}" if line is not None else path
    return elements, sources


def _channel(
    name: str, stage: str, direction: Any, path: str, spec: MechanismSpec, res: _Resolver, what: str
) -> Channel:
    res.stage(stage, f"{path}.stage", spec.stages, allow_ground=False)
    channel = Channel(name, stage, res.direction(direction, f"{path}.direction"))
    if stage in spec.stages and _only_fixed(channel.direction, stage, spec):
        fixed = ", ".join(coordinate_name(stage, a) for a in spec.stages[stage].fixed)
        effect = "read zero" if what == "output" else "do nothing"
        res.problem(
            f"{path}.direction",
            f"{what} `{name}` acts along {fixed}, which a bearing fixes (`stages.{stage}.fixed`); it would {effect}",
        )
    return channel


def _only_fixed(direction: np.ndarray, stage: str, spec: MechanismSpec) -> bool:
    """True when ``direction`` has no component along a free coordinate of ``stage``."""
    if not np.all(np.isfinite(direction)):
        return False
    fixed = AXES if stage == GROUND else spec.stages[stage].fixed
    return all(direction[k] == 0 for k, axis in enumerate(AXES) if axis not in fixed)


def _coordinate_channel(text: str, path: str, spec: MechanismSpec, res: _Resolver) -> Channel | None:
    stage, _, axis = text.rpartition(".")
    if axis not in AXES or not stage:
        res.problem(path, f"`{text}` is not a coordinate; write STAGE.x or STAGE.y")
        return None
    if stage not in spec.stages:
        res.problem(path, f"stage `{stage}` is not declared under `stages`")
        return None
    if axis in spec.stages[stage].fixed:
        res.problem(path, f"coordinate `{text}` is fixed by a bearing")
        return None
    return Channel(text, stage, np.array(_NAMED_DIRECTIONS[axis]))


def _operating_point(spec, inputs, res):
    prescribed = []
    for i, p in enumerate(spec.operating_point.prescribed):
        path = f"operating_point.prescribed.{i}"
        target = _coordinate_channel(p.coordinate, f"{path}.coordinate", spec, res)
        value = res.number(p.value, f"{path}.value", "m")
        if target is None:
            continue
        if p.held_by is None:
            holder = target
        elif p.held_by in inputs:
            holder = inputs[p.held_by]
        else:
            if p.held_by.rpartition(".")[2] not in AXES:
                declared = ", ".join(inputs) or "none"
                res.problem(
                    f"{path}.held_by",
                    f"`{p.held_by}` is neither an input (declared: {declared}) nor a coordinate STAGE.x / STAGE.y",
                )
                continue
            holder = _coordinate_channel(p.held_by, f"{path}.held_by", spec, res)
            if holder is None:
                continue
        prescribed.append(Prescription(p.coordinate, value, holder))
    seen = [p.coordinate for p in prescribed]
    for c in {c for c in seen if seen.count(c) > 1}:
        res.problem("operating_point.prescribed", f"coordinate `{c}` is prescribed twice")
    loads = []
    for i, load in enumerate(spec.operating_point.loads):
        path = f"operating_point.loads.{i}"
        ch = _channel(f"load{i + 1}", load.stage, load.direction, path, spec, res, "load")
        force = res.number(load.force, f"{path}.force", "N")
        loads.append(Channel(ch.name, ch.stage, ch.direction * force))
    return prescribed, loads


def _stages(spec: MechanismSpec, res: _Resolver) -> dict[str, Stage]:
    stages = {}
    for name, s in spec.stages.items():
        path = f"stages.{name}"
        if name == GROUND:
            res.problem(path, "`ground` is implicit and fixed; do not declare it")
        if "." in name:
            res.problem(path, f"stage name `{name}` may not contain a dot")
        mass = res.number(s.mass, f"{path}.mass", "kg", positive=True)
        position = None
        if s.position is not None:
            position = tuple(res.number(v, f"{path}.position.{j}", "m") for j, v in enumerate(s.position))
        stages[name] = Stage(name, mass, tuple(dict.fromkeys(s.fixed)), position, s.label)
    return stages


def _graph(stages: Mapping[str, Stage], elements: list[Element]) -> nx.MultiGraph:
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

    Raises
    ------
    SchemaError
        Listing every problem found.
    """
    res = _Resolver(lines or {}, file)
    _resolve_parameters(spec, overrides or {}, res)
    stages = _stages(spec, res)
    elements, sources = _elements(spec, res)
    inputs = {
        n: _channel(n, c.stage, c.direction, f"inputs.{n}", spec, res, "input")
        for n, c in spec.inputs.items()
    }
    outputs = {
        n: _channel(n, c.stage, c.direction, f"outputs.{n}", spec, res, "output")
        for n, c in spec.outputs.items()
    }
    prescribed, loads = _operating_point(spec, inputs, res)
    for i, c in enumerate(spec.independent):
        _coordinate_channel(c, f"independent.{i}", spec, res)
    damping = {
        "model": spec.damping.model,
        "ratio": res.number(spec.damping.ratio, "damping.ratio", ""),
        "alpha": res.number(spec.damping.alpha, "damping.alpha"),
        "beta": res.number(spec.damping.beta, "damping.beta"),
    }
    res.raise_if_any()
    graph = _graph(stages, elements)
    for name in stages:
        if graph.degree(name) == 0:
            res.problem(f"stages.{name}", f"stage `{name}` is not connected to anything by an element")
    res.raise_if_any()
    return MechanismData(
        name=spec.name or (file and file.rsplit("/", 1)[-1].removesuffix(".yaml")) or "mechanism",
        parameters=dict(res.names),
        stages=stages,
        elements=elements,
        graph=graph,
        inputs=inputs,
        outputs=outputs,
        prescribed=prescribed,
        loads=loads,
        preferred_independent=list(spec.independent),
        geometric_stiffness=spec.geometric_stiffness,
        damping=damping,
        file=file,
        sources=sources,
    )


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
    res = _Resolver({}, file)
    _resolve_parameters(spec, overrides, res)
    op = spec.operating_point
    targets = [
        res.number(p.value, f"operating_point.prescribed.{i}.value", "m") for i, p in enumerate(op.prescribed)
    ]
    loads = []
    for i, load in enumerate(op.loads):
        path = f"operating_point.loads.{i}"
        force = res.number(load.force, f"{path}.force", "N")
        loads.append(
            Channel(f"load{i + 1}", load.stage, res.direction(load.direction, f"{path}.direction") * force)
        )
    res.raise_if_any()
    return np.array(targets), loads
