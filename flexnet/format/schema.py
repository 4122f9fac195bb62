"""The mechanism file format: pydantic models of the YAML.

This module is the single definition of what a mechanism file may contain.
Numeric fields accept a number, an arithmetic expression over ``parameters``
or a quantity with units (see :mod:`flexnet.format.expressions`); they are checked
for syntax here and evaluated when the mechanism is built
(:mod:`flexnet.model.graph`), where the dimension of every number is checked
against the field's (:mod:`flexnet.format.dimensions`).  Unknown keys are errors.

Directions (``direction`` of flexures, inputs, outputs and loads, ``axis``
of springs) are an axis name, ``+x``, ``-x``, ``+y`` or ``-y`` (``x`` and
``y`` mean ``+x`` and ``+y``; any other name, such as ``z`` or ``xy``, is an
error), or a vector ``[dx, dy]`` that is normalized and need not be
axis-aligned.  Inputs, outputs, loads and springs also accept ``theta``: a
moment [N m] and a rotation [rad] (counterclockwise positive) of a stage
that rotates, or a torsional spring [N m/rad].  A vector that is zero or not finite is an error, and so is a
direction that lies only along coordinates a bearing fixes (an input that
would do nothing, an output that would always read zero, a spring that would
never stretch).

A minimal file::

    parameters: {L: 0.0475, k: 8826}
    stages:
      stage: {mass: 0.2}
    elements:
      - {type: parallelogram, from: ground, to: stage, direction: +y, length: L, stiffness: k}
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Collection, Mapping, Sequence
from typing import Annotated, Any, Literal, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    create_model,
    model_validator,
)

from flexnet.errors import Problem, SchemaError
from flexnet.format.expressions import ExpressionError, match_quantity, parse
from flexnet.format.source import line_of

__all__ = [
    "MechanismSpec",
    "Spec",
    "StageSpec",
    "ChannelSpec",
    "PrescribedSpec",
    "LoadSpec",
    "OperatingPointSpec",
    "DampingSpec",
    "validate",
    "validate_ignoring_unknown_keys",
    "json_schema",
    "mechanism_model",
    "GROUND",
    "Number",
    "Name",
    "Direction",
    "PoseDirection",
]

#: Name of the implicit fixed stage.
GROUND = "ground"


def _check_expression(value: str) -> str:
    if not match_quantity(value):
        try:
            parse(value)
        except ExpressionError as exc:
            raise ValueError(str(exc)) from None
    return value


def _as_name(value: Any) -> Any:
    """Stage names may be written as bare integers in YAML (``1``)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return value


Expression = Annotated[str, AfterValidator(_check_expression)]
#: A number [SI], an expression over parameters, or a quantity with units.
Number = Union[float, Expression]
Name = Annotated[str, BeforeValidator(_as_name), Field(min_length=1)]
_AXIS_NAMES = ("+x", "-x", "+y", "-y", "x", "y", "+z", "-z", "z")
#: ``+x``, ``-x``, ``+y``, ``-y`` (``x``, ``y`` mean ``+x``, ``+y``) or a vector ``[dx, dy]``
#: (normalized; see the module docstring); in space also ``±z`` and ``[dx, dy, dz]``.
Direction = Union[Literal[_AXIS_NAMES], tuple[Number, Number], tuple[Number, Number, Number]]
#: A :data:`Direction`, or ``theta`` (a moment or a rotation, counterclockwise positive);
#: in space ``rx``, ``ry``, ``rz`` (about the global axes).
PoseDirection = Union[
    Literal[(*_AXIS_NAMES, "theta", "rx", "ry", "rz")], tuple[Number, Number], tuple[Number, Number, Number]
]
#: A stage's inertia: one number in the plane; three principal values or a 3 × 3 matrix in space.
Inertia = Union[Number, tuple[Number, Number, Number], tuple[tuple[Number, Number, Number], ...]]


class Spec(BaseModel):
    """Base of every model of the file: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class StageSpec(Spec):
    """A rigid stage: it translates in the plane, and rotates when it has an ``inertia``."""

    mass: Number = Field(description="Mass [kg].")
    inertia: Inertia | None = Field(
        default=None,
        description="Moment of inertia about `position` [kg m^2]; gives the stage a rotation "
        "coordinate NAME.theta [rad]. Without it the rotation is held. In space (`space: 3d`): three "
        "principal values about axes parallel to x, y, z, or a 3 x 3 matrix, giving NAME.rx, .ry, .rz.",
    )
    fixed: list[Literal["x", "y", "theta", "z", "rx", "ry", "rz"]] = Field(
        default_factory=list, description="Coordinates held by a bearing or support."
    )
    position: tuple[Number, Number] | tuple[Number, Number, Number] | None = Field(
        default=None,
        description="Position at rest [m]: the reference point and centre of mass of a stage with "
        "`inertia` (required then); otherwise used for drawing and for placing beams.",
    )
    label: str | None = Field(default=None, description="Text for drawings and reports.")


class ChannelSpec(Spec):
    """A force input or a displacement output on a stage, along ``direction``
    (``theta``: a moment [N m] or a rotation [rad])."""

    stage: Name = Field(description="Stage the force acts on / whose displacement is measured.")
    direction: PoseDirection = Field(description="Direction of the force or of the measured displacement.")


class PrescribedSpec(Spec):
    """A prescribed displacement of one coordinate (``STAGE.x``, ``STAGE.y`` or ``STAGE.theta``)."""

    coordinate: str = Field(description="`STAGE.x`, `STAGE.y` or `STAGE.theta`.")
    value: Number = Field(description="Displacement [m], or rotation [rad] for STAGE.theta.")
    held_by: str | None = Field(
        default=None,
        description="Input name or coordinate whose force holds it (default: the coordinate itself).",
    )


class LoadSpec(Spec):
    """A constant static force (or, with ``direction: theta``, moment) on a stage."""

    stage: Name = Field(description="Stage the force acts on.")
    direction: PoseDirection = Field(description="Direction of the force.")
    force: Number = Field(description="Force [N], or moment [N m] with `direction: theta`.")


class OperatingPointSpec(Spec):
    """The static state to linearize about: prescribed displacements and constant loads."""

    prescribed: list[PrescribedSpec] = Field(
        default_factory=list, description="Prescribed displacements, each held by a force."
    )
    loads: list[LoadSpec] = Field(default_factory=list, description="Constant forces.")


class DampingSpec(Spec):
    """Damping for frequency responses: modal ratio or Rayleigh ``D = alpha M + beta K``."""

    model: Literal["modal", "rayleigh"] = Field(
        default="modal", description="`modal` (every mode has ratio `ratio`) or `rayleigh`."
    )
    ratio: Number = Field(default=1e-3, description="Modal damping ratio [-].")
    alpha: Number = Field(default=0.0, description="Rayleigh mass coefficient [1/s].")
    beta: Number = Field(default=0.0, description="Rayleigh stiffness coefficient [s].")


class MechanismSpec(Spec):
    """A flexure mechanism, planar or in space: stages (nodes) joined by elements (edges)."""

    space: Literal["2d", "3d"] = Field(
        default="2d",
        description="`2d`: a planar mechanism (poses x, y, theta); `3d`: in space (poses x, y, z, rx, ry, rz).",
    )
    name: str | None = Field(
        default=None, description="Name of the mechanism (titles of outputs and figures)."
    )
    description: str | None = Field(default=None, description="One line describing the mechanism.")
    parameters: dict[Name, Number] = Field(
        default_factory=dict,
        description="Named numbers; later ones may use earlier ones. Each has the dimension of its "
        "value: a quantity (`47.5 mm`) its unit's; an expression over parameters the one it computes; "
        "a bare number, or an expression of numbers only, is SI in the unit of the fields that use it "
        "(`Y1o: 0.05` in `value: Y1o*L` is a fraction). Every use is checked.",
    )
    stages: dict[Name, StageSpec] = Field(
        description="The rigid stages, by name. `ground` is implicit and fixed."
    )
    elements: list[Any] = Field(
        description="Flexures and springs joining the stages (the edges of the graph)."
    )
    inputs: dict[Name, ChannelSpec] = Field(default_factory=dict, description="Named force inputs.")
    outputs: dict[Name, ChannelSpec] = Field(default_factory=dict, description="Named displacement outputs.")
    operating_point: OperatingPointSpec = Field(
        default_factory=OperatingPointSpec, description="Static state to linearize about."
    )
    independent: list[str] = Field(default_factory=list, description="Coordinates preferred as independent.")
    geometric_stiffness: bool = Field(
        default=True, description="Include the load-stiffening term sum(lambda * Hessian(g))."
    )
    damping: DampingSpec = Field(
        default_factory=DampingSpec, description="Damping used by frequency responses."
    )

    @model_validator(mode="before")
    @classmethod
    def _stage_keys_as_text(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key in ("stages", "parameters", "inputs", "outputs"):
                if isinstance(data.get(key), dict):
                    data = {**data, key: {_as_name(k): v for k, v in data[key].items()}}
        return data


ElementModels = Mapping[str, type[BaseModel]]


@functools.lru_cache(maxsize=16)
def _mechanism_model(specs: tuple[type[BaseModel], ...]) -> type[MechanismSpec]:
    entry: Any = specs[0] if len(specs) == 1 else Annotated[Union[specs], Field(discriminator="type")]  # noqa: UP007
    description = MechanismSpec.model_fields["elements"].description
    return create_model(
        "MechanismSpec",
        __base__=MechanismSpec,
        __doc__=MechanismSpec.__doc__,
        elements=(list[entry], Field(description=description)),
    )


def mechanism_model(element_models: ElementModels) -> type[MechanismSpec]:
    """The model of a whole file whose ``elements`` entries are the given types.

    ``element_models`` maps each element ``type`` to the pydantic model of its
    entry (:func:`flexnet.model.elements.registry.spec_models`); an entry is
    validated against the model its ``type`` names.
    """
    return _mechanism_model(tuple(element_models.values()))


def _path(loc: tuple[Any, ...], tags: Collection[str]) -> str:
    parts: list[str] = []
    for i, item in enumerate(loc):
        if i >= 2 and loc[i - 2] == "elements" and item in tags:
            continue  # discriminator tag pydantic inserts
        if isinstance(item, str) and item.startswith(("function-", "tagged-union")):
            continue
        if item in ("float", "str", "constrained-str", "tuple[...]") or str(item).startswith(
            ("literal[", "function-after", "tuple[")
        ):
            continue
        parts.append("from" if item == "from_" else str(item))
    return ".".join(parts)


def _listing(tags: Sequence[str]) -> str:
    """``a, b, c or d``."""
    return tags[0] if len(tags) == 1 else f"{', '.join(tags[:-1])} or {tags[-1]}"


def _message(error: dict[str, Any], tags: Sequence[str]) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key (check the spelling; see `flexnet schema`)"
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        return f"unknown element type {error.get('input', {}).get('type')!r}; expected one of {sorted(tags)}"
    if kind == "union_tag_not_found":
        return f"element needs a `type` ({_listing(tags)})"
    msg = error["msg"]
    return msg.removeprefix("Value error, ")


def validate(
    data: dict[str, Any],
    element_models: ElementModels,
    lines: dict[str, int] | None = None,
    file: str | None = None,
) -> MechanismSpec:
    """Validate parsed YAML against the schema (its element entries against ``element_models``).

    Raises
    ------
    SchemaError
        Listing every problem with its field path and line.
    """
    tags = list(element_models)
    try:
        return mechanism_model(element_models).model_validate(data)
    except ValidationError as exc:
        problems = []
        seen = set()
        for error in exc.errors():
            path = _path(error["loc"], tags)
            message = _message(error, tags)
            if (path, message) in seen:
                continue
            seen.add((path, message))
            problems.append(Problem(path, message, line_of(lines or {}, path)))
        # A Number that is neither float nor str yields two messages; keep the clearest.
        raise SchemaError(_merge_union_messages(problems), file=file) from None


def validate_ignoring_unknown_keys(
    data: dict[str, Any],
    problems: list[Problem],
    element_models: ElementModels,
    lines: dict[str, int] | None = None,
    file: str | None = None,
) -> MechanismSpec | None:
    """Validate again with the unknown keys among ``problems`` removed, so that
    ``flexnet check`` can go on to report the value problems of the rest of
    the file; None if other problems remain.  ``data`` is not changed."""
    unknown = [p.path for p in problems if p.message.startswith("unknown key")]
    if len(unknown) != len(problems):
        return None
    trimmed = copy.deepcopy(data)
    for path in unknown:
        *parents, key = path.split(".")
        node: Any = trimmed
        for part in parents:
            if isinstance(node, list) and part.isdigit() and int(part) < len(node):
                node = node[int(part)]
            elif isinstance(node, dict) and part in node:
                node = node[part]
            elif isinstance(node, dict) and part.isdigit() and int(part) in node:
                node = node[int(part)]  # a stage written as a bare number
            else:
                return None
        if not isinstance(node, dict) or key not in node:
            return None
        del node[key]
    try:
        return validate(trimmed, element_models, lines, file)
    except SchemaError:
        return None


def _merge_union_messages(problems: list[Problem]) -> list[Problem]:
    """A union field (number-or-expression, axis-or-vector) fails once per
    alternative; report one message per field, the most specific one."""
    by_path: dict[str, list[Problem]] = {}
    for p in problems:
        by_path.setdefault(p.path, []).append(p)
    merged = []
    for path, group in by_path.items():
        specific = [p for p in group if not p.message.startswith("Input should be")]
        if len(group) == 1 or len(specific) == 1:
            merged.append(specific[0] if specific else group[0])
            continue
        if specific:
            merged.extend(specific)
            continue
        text = " ".join(p.message for p in group)
        if "tuple" in text and "'+x'" in text:
            message = "expected +x, -x, +y, -y or a vector [dx, dy]"
        elif "number" in text:
            message = "expected a number, an expression or a quantity with units"
        else:
            message = "; ".join(p.message for p in group)
        merged.append(Problem(path, message, group[0].line))
    return merged


def json_schema(element_models: ElementModels) -> dict[str, Any]:
    """JSON Schema of the mechanism file format with the given element types (for editors)."""
    schema = mechanism_model(element_models).model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "flexnet mechanism"
    return schema
