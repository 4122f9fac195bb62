"""Random valid planar mechanisms, for property tests and benchmarks.

:func:`random_mechanism` draws a mechanism from a numpy ``Generator`` (or a
seed); :func:`mechanisms` is the same generator as a hypothesis strategy
(``pip install hypothesis``), so failing examples shrink.  Both return a
:class:`GeneratedMechanism`, whose :attr:`~GeneratedMechanism.text` is a
mechanism file: every use goes through the YAML loader.

What is generated
-----------------
Stages joined by parallelograms and DPFMs whose beams run along ±x or ±y, as
a chain, a tree, or a tree with closed loops; bearings, springs, masses,
stiffnesses, inputs, outputs, preferred independent coordinates and an
operating point of prescribed displacements and loads.  Numbers are written
as plain numbers, as quantities with units or as expressions over
``parameters``.

Why every mechanism is well-posed
---------------------------------
At q = 0 a flexure along axis a (its beam direction) ties the a-coordinates
of its two stages, and gives stiffness along the other axis.  Keep, per axis,
a union-find of the coordinates tied this way, with ``ground`` and every
coordinate fixed by a bearing in one class.  The constraint rows along axis
a are independent exactly when these ties form a forest, so an element (or a
bearing) is only added between two different classes: no redundant or
conflicting constraint can arise, and DOF = number of classes without ground
(:attr:`GeneratedMechanism.expected_dof`, an independent count of
coordinates − rank).

The mechanism is grown from ground: each new stage hangs off an existing one
by a module along ±x or ±y, which ties it to its parent along the module's
axis and joins it by stiffness along the other.  By induction every class is
joined to ground by a path of stiffnesses, so K is positive definite at
q = 0.  Loops, bearings and springs only add ties and stiffness.

The operating point prescribes at most one coordinate per class, and only in
classes free of ground (which move at first order), by |v| ≤
``reach`` · L_min in all; loads are at most ``reach`` · k_min · L_min / 4.
The transverse deflection of a flexure is a difference of displacements of
two classes, which (a maximum principle for the stiffness network) is at
most Σ|v| plus the load's share, so deflections stay below 10 % of L and the
axial forces stay far below what would soften K to zero.

Examples
--------
>>> from flexnet.checks.random_mechanisms import random_mechanism
>>> generated = random_mechanism(7)
>>> mech = generated.load()
>>> mech.dof == generated.expected_dof
True
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import yaml

from flexnet.model.elements import registry

if TYPE_CHECKING:
    from flexnet.model.mechanism import Mechanism

__all__ = [
    "GeneratedMechanism",
    "random_mechanism",
    "random_channels",
    "random_path",
    "random_trial",
    "mechanisms",
    "dpfm_chain",
    "TOPOLOGIES",
    "module_kinds",
    "coupling_kinds",
]

T = TypeVar("T")

#: Layouts: a chain (each stage hangs off the last), a tree (off any), a tree
#: with one to three extra modules closing loops.
TOPOLOGIES = ("chain", "tree", "loop")
_AXIS_OF = {"+x": "x", "-x": "x", "+y": "y", "-y": "y"}
_OTHER = {"x": "y", "y": "x"}


# ------------------------------------------------------------------ choices
class _NumpyChoices:
    """Draws from a numpy Generator."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def integer(self, low: int, high: int) -> int:
        """Uniform in [low, high] (both included)."""
        return int(self.rng.integers(low, high + 1))

    def real(self, low: float, high: float) -> float:
        return float(self.rng.uniform(low, high))

    def pick(self, options: Sequence[T]) -> T:
        return options[int(self.rng.integers(len(options)))]

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)


class _DrawChoices:
    """Draws from a hypothesis ``draw``; every choice shrinks toward the
    simplest option (low integers, the first option, no)."""

    def __init__(self, draw: Callable[[Any], Any]):
        from hypothesis import strategies as st

        self.draw = draw
        self.st = st

    def integer(self, low: int, high: int) -> int:
        return self.draw(self.st.integers(low, high))

    def real(self, low: float, high: float) -> float:
        return self.draw(self.st.floats(low, high, allow_nan=False, allow_infinity=False))

    def pick(self, options: Sequence[T]) -> T:
        return self.draw(self.st.sampled_from(list(options)))

    def chance(self, p: float) -> bool:
        return self.draw(self.st.integers(0, 99)) >= round(100 * (1 - p))


class _Ties:
    """Union-find of coordinates tied at first order, one per axis; the
    class of ``ground`` holds every coordinate fixed by a bearing."""

    def __init__(self):
        self.parent: dict[tuple[str, str], tuple[str, str]] = {}

    def find(self, node: tuple[str, str]) -> tuple[str, str]:
        self.parent.setdefault(node, node)
        while self.parent[node] != node:
            self.parent[node] = self.parent[self.parent[node]]
            node = self.parent[node]
        return node

    def tied(self, a: str, b: str, axis: str) -> bool:
        return self.find((a, axis)) == self.find((b, axis))

    def tie(self, a: str, b: str, axis: str) -> None:
        self.parent[self.find((a, axis))] = self.find((b, axis))

    def grounded(self, stage: str, axis: str) -> bool:
        return self.tied(stage, "ground", axis)


# ---------------------------------------------------------------- the result
@dataclass
class GeneratedMechanism:
    """A generated mechanism file and what the generator knows about it.

    Attributes
    ----------
    data
        The mechanism file as a mapping (write it with :attr:`text`).
    topology
        ``chain``, ``tree`` or ``loop``.
    expected_dof
        DOF counted from the tie forest (see the module docstring).
    classes
        Coordinates that move at first order (their class of ties has no
        ground) and whose class holds no prescribed displacement, each with
        a label of its class: one coordinate per class can be prescribed or
        held without making the mechanism ill-posed.
    grounded
        False for a free-floating mechanism (no ground, bearing or
        operating point): K then has two rigid-body null directions.
    """

    data: dict[str, Any]
    topology: str
    expected_dof: int
    classes: dict[str, int] = field(default_factory=dict)
    grounded: bool = True
    couplings: dict[str, tuple[str, str, str]] = field(default_factory=dict)

    @property
    def free(self) -> list[str]:
        """The coordinates of :attr:`classes`."""
        return list(self.classes)

    @property
    def text(self) -> str:
        """The mechanism file (YAML, no anchors)."""
        return yaml.dump(self.data, Dumper=_PlainDumper, sort_keys=False, allow_unicode=True)

    @property
    def coordinates(self) -> list[str]:
        """Every coordinate not fixed by a bearing, in declaration order."""
        return [
            f"{s}.{a}"
            for s, spec in self.data["stages"].items()
            for a in "xy"
            if a not in spec.get("fixed", [])
        ]

    def load(self, **parameters: Any):
        """The mechanism (:func:`flexnet.loads` of :attr:`text`)."""
        from flexnet.model.mechanism import loads

        return loads(self.text, name=self.data.get("name"), allow_free=not self.grounded, **parameters)

    def _copy(self, data: dict[str, Any], **changes: Any) -> GeneratedMechanism:
        fields = {
            "data": data,
            "topology": self.topology,
            "expected_dof": self.expected_dof,
            "classes": dict(self.classes),
            "grounded": self.grounded,
            "couplings": dict(self.couplings),
        }
        return GeneratedMechanism(**{**fields, **changes})

    def renamed(self, names: Mapping[str, str]) -> GeneratedMechanism:
        """The same mechanism with stages renamed (``old -> new``; missing ones kept)."""

        def stage(name: str) -> str:
            return names.get(name, name)

        def coordinate(text: str) -> str:
            s, dot, axis = text.rpartition(".")
            return f"{stage(s)}.{axis}" if dot and axis in ("x", "y") else text

        data = copy.deepcopy(self.data)
        data["stages"] = {stage(s): spec for s, spec in data["stages"].items()}
        for element in data["elements"]:
            for key in ("from", "to", "primary", "secondary", "reference"):
                if key in element:
                    element[key] = stage(element[key])
        for section in ("inputs", "outputs"):
            for channel in data.get(section, {}).values():
                channel["stage"] = stage(channel["stage"])
        op = data.get("operating_point", {})
        for p in op.get("prescribed", []):
            p["coordinate"] = coordinate(p["coordinate"])
            if "held_by" in p:
                p["held_by"] = coordinate(p["held_by"])
        for load in op.get("loads", []):
            load["stage"] = stage(load["stage"])
        if "independent" in data:
            data["independent"] = [coordinate(c) for c in data["independent"]]
        couplings = {n: (stage(a), stage(b), axis) for n, (a, b, axis) in self.couplings.items()}
        return self._copy(
            data, classes={coordinate(c): k for c, k in self.classes.items()}, couplings=couplings
        )

    def reordered(self, rng: np.random.Generator | int | None = None) -> GeneratedMechanism:
        """The same mechanism with stages and elements declared in a random order."""
        rng = np.random.default_rng(rng)
        data = copy.deepcopy(self.data)
        stages = list(data["stages"].items())
        data["stages"] = dict(stages[i] for i in rng.permutation(len(stages)))
        data["elements"] = [data["elements"][i] for i in rng.permutation(len(data["elements"]))]
        return self._copy(data)

    def with_independent(self, coordinates: Sequence[str]) -> GeneratedMechanism:
        """The same mechanism preferring ``coordinates`` as independent."""
        data = copy.deepcopy(self.data)
        data["independent"] = [str(c) for c in coordinates]
        return self._copy(data)

    def with_collocated(self, coordinate: str, name: str = "c") -> GeneratedMechanism:
        """Add input ``F<name>`` and output ``Y<name>`` on ``coordinate`` (one of
        :attr:`free`), and hold it at 0 in the operating point, so that
        :meth:`held` has the same operating point."""
        if coordinate not in self.free:
            raise ValueError(f"{coordinate} is not one of the free coordinates {self.free}")
        stage, _, axis = coordinate.rpartition(".")
        data = copy.deepcopy(self.data)
        direction = f"+{axis}"
        data.setdefault("inputs", {})[f"F{name}"] = {"stage": stage, "direction": direction}
        data.setdefault("outputs", {})[f"Y{name}"] = {"stage": stage, "direction": direction}
        data.setdefault("operating_point", {}).setdefault("prescribed", []).append(
            {"coordinate": coordinate, "value": 0.0}
        )
        return self._copy(data, classes=self._without_class_of(coordinate))

    def _without_class_of(self, coordinate: str) -> dict[str, int]:
        label = self.classes.get(coordinate)
        return {c: k for c, k in self.classes.items() if k != label}

    def held(self, coordinate: str) -> GeneratedMechanism:
        """The mechanism with a bearing on ``coordinate``; channels, loads,
        springs, prescriptions and preferences acting only along it are
        dropped (they would do nothing, which the loader refuses)."""
        stage, _, axis = coordinate.rpartition(".")
        data = copy.deepcopy(self.data)
        spec = data["stages"][stage]
        spec["fixed"] = sorted({*spec.get("fixed", []), axis})
        for section in ("inputs", "outputs"):
            data[section] = {
                n: c for n, c in data.get(section, {}).items() if not _along_axis(c, stage, axis)
            }

        def fixed(end: str, along: str) -> bool:
            return end == "ground" or along in data["stages"][end].get("fixed", [])

        idle = {n for n, (a, b, along) in self.couplings.items() if fixed(a, along) and fixed(b, along)}
        data["elements"] = [e for e in data["elements"] if e.get("name") not in idle]
        op = data.get("operating_point", {})
        if "prescribed" in op:
            op["prescribed"] = [p for p in op["prescribed"] if p["coordinate"] != coordinate]
        if "loads" in op:
            op["loads"] = [x for x in op["loads"] if not _along_axis(x, stage, axis)]
        if "independent" in data:
            data["independent"] = [c for c in data["independent"] if c != coordinate]
        classes = self._without_class_of(coordinate)
        couplings = {n: c for n, c in self.couplings.items() if n not in idle}
        return self._copy(data, expected_dof=self.expected_dof - 1, classes=classes, couplings=couplings)


def _along_axis(channel: Mapping[str, Any], stage: str, axis: str) -> bool:
    return channel["stage"] == stage and _AXIS_OF[channel["direction"]] == axis


class _PlainDumper(yaml.SafeDumper):
    """Never writes anchors and aliases (the loader refuses them)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


# ---------------------------------------------------------------- generation
def module_kinds() -> tuple[str, ...]:
    """The element types random mechanisms guide their stages with: every
    registered type whose sampler has the role ``module``."""
    return tuple(t.tag for t in registry.types() if t.sampler and t.sampler.role == "module")


def coupling_kinds() -> tuple[str, ...]:
    """The element types random mechanisms add stiffness with (sampler role ``coupling``)."""
    return tuple(t.tag for t in registry.types() if t.sampler and t.sampler.role == "coupling")


class _Grower:
    """The mechanism being grown: stages, element entries, ties, and the draws the
    element types' samplers (:class:`flexnet.model.elements.registry.Sampler`) use."""

    def __init__(self, choose):
        self.choose = choose
        self.ties = _Ties()
        self.length0 = choose.real(0.03, 0.08)  # base beam length [m]
        self.stiffness0 = choose.real(2e3, 2e4)  # base transverse stiffness [N/m]
        self.stages: dict[str, dict[str, Any]] = {}
        self.elements: list[dict[str, Any]] = []
        self.couplings: dict[str, tuple[str, str, str]] = {}
        self.lengths: list[float] = []
        self.stiffnesses: list[float] = []

    def number(self, value: float, unit: str) -> Any:
        """``value`` [SI] as a number or, sometimes, a quantity with units."""
        return _number(self.choose, value, unit)

    def new_stage(self, mass_range: tuple[float, float]) -> str:
        """Declare a stage of a random mass in ``mass_range`` [kg]; its name."""
        name = f"s{len(self.stages) + 1}"
        self.stages[name] = {"mass": _number(self.choose, self.choose.real(*mass_range), "kg")}
        return name

    def flexure_fields(self) -> dict[str, Any]:
        """A flexure's ``length`` [m] and ``stiffness`` [N/m] about the base values."""
        scale_l, scale_k = self.choose.real(0.8, 1.25), self.choose.real(0.7, 1.4)
        self.lengths.append(self.length0 * scale_l)
        self.stiffnesses.append(self.stiffness0 * scale_k)
        return {
            "length": _expression(self.choose, "L0", scale_l, self.length0, "m"),
            "stiffness": _expression(self.choose, "k0", scale_k, self.stiffness0, "N/m"),
        }

    def add_module(self, kinds: Sequence[str], a: str, b: str | None, direction: str) -> str:
        """A module from existing stage ``a`` to ``b`` (a new stage if None); returns b."""
        kind = registry.element_type(self.choose.pick(kinds))
        b = b or self.new_stage((0.05, 0.5))
        entry, tied = kind.sampler.draw(self, f"e{len(self.elements) + 1}", a, b, direction)
        self.elements.append(entry)
        for one, other in tied:
            self.ties.tie(one, other, _AXIS_OF[direction])
        return b

    def add_coupling(self, kinds: Sequence[str], ends: list[str]) -> None:
        """A coupling (a spring) from a random coordinate to another stage along its axis."""
        pairs = _coordinate_pairs(self.stages)
        if not pairs:
            return
        stage, axis = self.choose.pick(pairs)
        other = self.choose.pick([e for e in ends if e != stage] or ["ground"])
        kind = registry.element_type(kinds[0] if len(kinds) == 1 else self.choose.pick(kinds))
        name = f"e{len(self.elements) + 1}"
        entry, _ = kind.sampler.draw(self, name, stage, other, axis)
        self.elements.append(entry)
        self.couplings[name] = (stage, other, axis)

    def dof(self) -> int:
        return _count_dof(self.stages, self.ties)


def _grow(
    g: _Grower, kinds, topology: str, modules: tuple[int, int], grounded: bool
) -> tuple[str, list[str]]:
    """The chain, tree or looped tree of modules from ground (or a free root)."""
    root = "ground" if grounded else g.new_stage((0.05, 0.5))
    motion = [root]
    for _ in range(g.choose.integer(*modules)):
        parent = motion[-1] if topology == "chain" else g.choose.pick(motion)
        motion.append(g.add_module(kinds, parent, None, g.choose.pick(list(_AXIS_OF))))
    if topology == "loop":
        for _ in range(g.choose.integer(1, 3)):
            _close_loop(g.choose, motion, g.ties, lambda a, b, d: g.add_module(kinds, a, b, d), g.dof)
    return root, motion


def _channels(choose, data: dict[str, Any], channels: list[str]) -> None:
    data["inputs"] = {f"F{i + 1}": _channel(choose, c) for i, c in enumerate(_some(choose, channels, 2))}
    data["outputs"] = {f"Y{i + 1}": _channel(choose, c) for i, c in enumerate(_some(choose, channels, 2))}
    if choose.chance(0.5):
        data["independent"] = _some(choose, channels, 3)


def _generate(
    choose,
    modules: int | tuple[int, int],
    topology: str | None,
    kinds: Sequence[str],
    bearings: bool,
    springs: bool,
    operating_point: bool,
    grounded: bool,
    reach: float,
    couplings: Sequence[str] | None = None,
) -> GeneratedMechanism:
    span = (modules, modules) if isinstance(modules, int) else modules
    topology = topology or choose.pick(TOPOLOGIES)
    if topology not in TOPOLOGIES:
        raise ValueError(f"topology must be one of {TOPOLOGIES}, not {topology!r}")
    g = _Grower(choose)
    _, motion = _grow(g, kinds, topology, span, grounded)
    if bearings and grounded:
        for _ in range(choose.integer(0, 2)):
            _add_bearing(choose, g.stages, g.ties, g.dof)
    coupling = tuple(couplings) if couplings is not None else coupling_kinds()
    if springs and coupling:
        for _ in range(choose.integer(0, 2)):
            g.add_coupling(coupling, [s for s in motion if grounded or s != "ground"])
    free = _free_coordinates(g.stages, g.ties)
    label = {root: k for k, root in enumerate(dict.fromkeys(_class(g.ties, c) for c in free))}
    parameters = {"L0": g.length0, "k0": g.stiffness0}
    data: dict[str, Any] = {"name": f"random_{topology}", "parameters": parameters, "stages": g.stages}
    data["elements"] = g.elements
    _channels(choose, data, free or _coordinates(g.stages))
    prescribed: set = set()
    if operating_point and grounded and free:
        force = reach * min(g.stiffnesses) * min(g.lengths)
        op = _operating_point(choose, free, g.stages, g.ties, reach * min(g.lengths), force)
        data["operating_point"] = op
        prescribed = {_class(g.ties, p["coordinate"]) for p in op["prescribed"]}
    classes = {c: label[_class(g.ties, c)] for c in free if _class(g.ties, c) not in prescribed}
    return GeneratedMechanism(data, topology, g.dof(), classes, grounded, g.couplings)


def _class(ties: _Ties, coordinate: str) -> tuple[str, str]:
    stage, _, axis = coordinate.rpartition(".")
    return ties.find((stage, axis))


def _number(choose, value: float, unit: str) -> Any:
    """``value`` [SI] as a number or, sometimes, as a quantity with units."""
    if choose.chance(0.2):
        scaled = {"kg": (1e3, "g"), "m": (1e3, "mm"), "N/m": (1e-3, "kN/m"), "N": (1.0, "N")}[unit]
        return f"{value * scaled[0]!r} {scaled[1]}"
    return value


def _expression(choose, parameter: str, factor: float, base: float, unit: str) -> Any:
    """``factor * parameter`` as an expression, a plain number or a quantity."""
    form = choose.integer(0, 2)
    if form == 0:
        return f"{factor!r}*{parameter}"
    return _number(choose, factor * base, unit)


def _count_dof(stages: Mapping[str, Mapping[str, Any]], ties: _Ties) -> int:
    classes = {ties.find((s, a)) for s, a in _coordinate_pairs(stages)}
    return sum(1 for c in classes if c not in (ties.find(("ground", "x")), ties.find(("ground", "y"))))


def _coordinate_pairs(stages: Mapping[str, Mapping[str, Any]]) -> list[tuple[str, str]]:
    return [(s, a) for s, spec in stages.items() for a in "xy" if a not in spec.get("fixed", [])]


def _coordinates(stages: Mapping[str, Mapping[str, Any]]) -> list[str]:
    return [f"{s}.{a}" for s, a in _coordinate_pairs(stages)]


def _close_loop(choose, motion: list[str], ties: _Ties, add_module, dof) -> None:
    """A module between two existing stages of different classes (a closed loop).

    Merging the two classes removes one DOF (a DPFM's secondary adds one
    back), so a loop is closed only while two or more DOF remain."""
    if dof() <= 1:
        return
    for _ in range(8):
        a, b = choose.pick(motion), choose.pick(motion)
        direction = choose.pick(list(_AXIS_OF))
        if a != b and not ties.tied(a, b, _AXIS_OF[direction]):
            add_module(a, b, direction)
            return


def _add_bearing(choose, stages, ties: _Ties, dof) -> None:
    candidates = [(s, a) for s, a in _coordinate_pairs(stages) if not ties.grounded(s, a)]
    if not candidates or dof() <= 1:
        return
    stage, axis = choose.pick(candidates)
    stages[stage].setdefault("fixed", []).append(axis)
    ties.tie(stage, "ground", axis)


def _free_coordinates(stages, ties: _Ties) -> list[str]:
    return [f"{s}.{a}" for s, a in _coordinate_pairs(stages) if not ties.grounded(s, a)]


def _some(choose, options: Sequence[T], most: int) -> list[T]:
    """Up to ``most`` distinct options (at least one)."""
    chosen: list[T] = []
    for _ in range(choose.integer(1, most)):
        option = choose.pick(options)
        if option not in chosen:
            chosen.append(option)
    return chosen


def _channel(choose, coordinate: str) -> dict[str, Any]:
    stage, _, axis = coordinate.rpartition(".")
    return {"stage": stage, "direction": choose.pick([f"+{axis}", f"-{axis}"])}


def _operating_point(
    choose, free: list[str], stages, ties: _Ties, reach: float, force: float
) -> dict[str, Any]:
    """Prescriptions in distinct ungrounded classes with Σ|v| ≤ reach, and at most
    one load of at most force/4."""
    prescribed: list[dict[str, Any]] = []
    classes: set = set()
    budget = reach
    for _ in range(choose.integer(0, 2)):
        coordinate = choose.pick(free)
        key = _class(ties, coordinate)
        if key in classes:
            continue
        classes.add(key)
        value = choose.real(-1.0, 1.0) * budget / 2
        budget -= abs(value)
        prescribed.append({"coordinate": coordinate, "value": _number(choose, value, "m")})
    op: dict[str, Any] = {"prescribed": prescribed}
    if choose.chance(0.5):
        coordinate = choose.pick(_coordinates(stages))
        stage, _, axis = coordinate.rpartition(".")
        op["loads"] = [
            {
                "stage": stage,
                "direction": f"+{axis}",
                "force": _number(choose, choose.real(-1, 1) * force / 4, "N"),
            }
        ]
    return op


# ------------------------------------------------------------------ public
def random_mechanism(
    rng: np.random.Generator | int | None = None,
    *,
    modules: int | tuple[int, int] = (1, 6),
    topology: str | None = None,
    kinds: Sequence[str] | None = None,
    bearings: bool = True,
    springs: bool = True,
    couplings: Sequence[str] | None = None,
    operating_point: bool = True,
    grounded: bool = True,
    reach: float = 0.04,
) -> GeneratedMechanism:
    """A random well-posed planar mechanism (see the module docstring).

    Parameters
    ----------
    rng
        A numpy Generator or a seed.
    modules
        Number of modules (parallelograms or DPFMs) in the chain or tree, or
        a range ``(low, high)``; loops add one to three more.
    topology
        ``chain``, ``tree``, ``loop`` or None (any).
    kinds
        Element types that guide the stages (default :func:`module_kinds`:
        every registered type whose sampler is a module, ``parallelogram`` and
        ``dpfm`` as shipped).
    bearings, springs, operating_point
        Whether to add bearings, couplings (springs), and prescriptions and loads.
    couplings
        Element types that add stiffness (default :func:`coupling_kinds`:
        ``spring`` as shipped).
    grounded
        False for a free-floating mechanism: no ground, no bearings, no
        operating point.
    reach
        Σ|prescribed displacement| as a fraction of the shortest beam; keeps
        every deflection below ~1.5 × reach of L.

    Returns
    -------
    GeneratedMechanism
    """
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    kinds = module_kinds() if kinds is None else tuple(kinds)
    return _generate(
        _NumpyChoices(rng),
        modules,
        topology,
        kinds,
        bearings,
        springs,
        operating_point,
        grounded,
        reach,
        couplings,
    )


def mechanisms(
    *,
    modules: int | tuple[int, int] = (1, 6),
    topology: str | None = None,
    kinds: Sequence[str] | None = None,
    bearings: bool = True,
    springs: bool = True,
    couplings: Sequence[str] | None = None,
    operating_point: bool = True,
    grounded: bool = True,
    reach: float = 0.04,
):
    """A hypothesis strategy of :class:`GeneratedMechanism` (arguments as
    :func:`random_mechanism`)."""
    from hypothesis import strategies as st

    kinds = module_kinds() if kinds is None else tuple(kinds)

    @st.composite
    def strategy(draw):
        return _generate(
            _DrawChoices(draw),
            modules,
            topology,
            kinds,
            bearings,
            springs,
            operating_point,
            grounded,
            reach,
            couplings,
        )

    return strategy()


def dpfm_chain(modules: int, seed: int = 0) -> str:
    """The file of a chain of ``modules`` DPFMs (4 coordinates each) with
    random directions, masses and stiffnesses, whose last free coordinate is
    prescribed to 2 % of the base beam length: the benchmark mechanism of
    ``benchmarks/bench_scale.py``.

    Examples
    --------
    >>> import flexnet
    >>> flexnet.loads(dpfm_chain(200)).dof
    400
    """
    generated = random_mechanism(
        seed,
        modules=modules,
        topology="chain",
        kinds=("dpfm",),
        bearings=False,
        springs=False,
        operating_point=False,
    )
    value = 0.02 * generated.data["parameters"]["L0"]
    generated.data["operating_point"] = {"prescribed": [{"coordinate": generated.free[-1], "value": value}]}
    return generated.text


def random_channels(seeds: Iterable[int]):
    """(model, input, output, zeros) for every declared channel of the random
    mechanisms of ``seeds`` whose zeros are defined and none indeterminate
    (:func:`flexnet.analysis.zeros`; a channel without zeros is skipped)."""
    from flexnet.analysis.channel_zeros import zeros
    from flexnet.errors import ModelError

    for seed in seeds:
        mech = random_mechanism(seed).load()
        model = mech.linearize()
        for i in mech.data.inputs:
            for o in mech.data.outputs:
                try:
                    z = zeros(model, i, o)
                except ModelError:
                    continue
                if not z.classes["indeterminate"]:
                    yield model, i, o, z


def random_path(seed: int) -> tuple[Mechanism, tuple[str, str], dict]:
    """The path of seed ``seed`` for the CNMP-onset study (:func:`flexnet.studies.onset.run_study`):
    a random mechanism with path parameters ``top`` (the prescribed
    displacements are (0.2 + 0.8·top) times the generated ones) and ``tm``
    (relative change of one stage's mass), a random channel, and the path's
    end values ``{"top": A, "tm": B}`` (t = 1)."""
    rng = np.random.default_rng(seed)
    generated = random_mechanism(rng)
    mech = generated.load()
    data = copy.deepcopy(generated.data)
    data["parameters"].update({"top": 1.0, "tm": 0.0})
    for spec, prescribed in zip(data.get("operating_point", {}).get("prescribed", []), mech.data.prescribed):
        spec["value"] = f"(0.2+0.8*top)*{prescribed.value!r}"
    stage = str(rng.choice(list(data["stages"])))
    data["stages"][stage]["mass"] = f"{mech.stages[stage].mass!r}*(1+tm)"
    channel = (str(rng.choice(list(data["inputs"]))), str(rng.choice(list(data["outputs"]))))
    ends = {"top": float(rng.uniform(1.0, 2.5)), "tm": float(rng.uniform(-0.5, 1.0))}
    return type(generated)(data, generated.topology, generated.expected_dof).load(), channel, ends


def random_trial(seed: int, points: int = 61):
    """The CNMP-onset trial (:func:`flexnet.studies.onset.trial_along`) of the
    random path of ``seed`` (None when its channel has no zeros or the path
    leaves the model)."""
    from flexnet.studies.onset import trial_along

    mech, channel, ends = random_path(seed)
    return trial_along(mech, channel, ends, points, seed)


def __getattr__(name: str):
    if name == "KINDS":  # the flexure modules, now from the element registry
        return module_kinds()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
