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
from typing import Annotated, Any, Literal, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)

from flexnet.errors import Problem, SchemaError
from flexnet.format.expressions import ExpressionError, match_quantity, parse
from flexnet.format.source import line_of

__all__ = [
    "MechanismSpec",
    "StageSpec",
    "ParallelogramSpec",
    "DPFMSpec",
    "SpringSpec",
    "BeamElementSpec",
    "BeamSpec",
    "ChannelSpec",
    "PrescribedSpec",
    "LoadSpec",
    "OperatingPointSpec",
    "DampingSpec",
    "validate",
    "validate_ignoring_unknown_keys",
    "json_schema",
    "GROUND",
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
#: ``+x``, ``-x``, ``+y``, ``-y`` (``x``, ``y`` mean ``+x``, ``+y``) or a vector ``[dx, dy]``
#: (normalized; see the module docstring).
Direction = Union[Literal["+x", "-x", "+y", "-y", "x", "y"], tuple[Number, Number]]
#: A :data:`Direction`, or ``theta`` (a moment or a rotation, counterclockwise positive).
PoseDirection = Union[Literal["+x", "-x", "+y", "-y", "x", "y", "theta"], tuple[Number, Number]]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class StageSpec(_Spec):
    """A rigid stage: it translates in the plane, and rotates when it has an ``inertia``."""

    mass: Number = Field(description="Mass [kg].")
    inertia: Number | None = Field(
        default=None,
        description="Moment of inertia about `position` [kg m^2]; gives the stage a rotation "
        "coordinate NAME.theta [rad]. Without it the rotation is held.",
    )
    fixed: list[Literal["x", "y", "theta"]] = Field(
        default_factory=list, description="Coordinates held by a bearing or support."
    )
    position: tuple[Number, Number] | None = Field(
        default=None,
        description="Position at rest [m]: the reference point and centre of mass of a stage with "
        "`inertia` (required then); otherwise used for drawing and for placing beams.",
    )
    label: str | None = Field(default=None, description="Text for drawings and reports.")


class BeamSpec(_Spec):
    """Beam geometry and material; the parallelogram's transverse stiffness is
    ``count * 12 * E' * I / L**3`` with ``I = height * thickness**3 / 12`` and
    the plate modulus ``E' = E / (1 - nu**2)`` (``modulus: plain`` uses E)."""

    thickness: Number = Field(description="In-plane beam thickness T [m].")
    height: Number = Field(description="Out-of-plane beam height H [m].")
    E: Number = Field(description="Young's modulus [Pa].")
    nu: Number = Field(default=0.0, description="Poisson's ratio [-].")
    modulus: Literal["plate", "plain"] = Field(
        default="plate", description="Bending modulus: plate E/(1-nu^2) (wide beams) or plain E."
    )
    count: int = Field(default=2, ge=1, le=1000, description="Number of parallel beams.")


class _Section(_Spec):
    thickness: Number | None = Field(default=None, description="In-plane beam thickness T [m].")
    height: Number | None = Field(default=None, description="Out-of-plane beam height H [m].")
    modulus: Number | None = Field(
        default=None, description="Young's modulus E [Pa], for bending and stretching."
    )
    density: Number = Field(default=0.0, description="Beam density [kg/m^3] (0: massless beams).")


_IDEAL_ONLY = ("stiffness", "beam", "beam_mass")
_BEAMS_ONLY = ("separation", "thickness", "height", "modulus", "density", "segments", "at")


class _Flexure(_Section):
    length: Number = Field(description="Beam length L [m].")
    model: Literal["ideal", "beams"] = Field(
        default="ideal",
        description="`ideal`: the paper's parallelogram (3/5 arc-length law, rotation held); "
        "`beams`: two real beams (flexnet.model.elements.beam) at `separation`.",
    )
    stiffness: Number | None = Field(
        default=None, description="Transverse stiffness of the whole parallelogram [N/m] (ideal)."
    )
    beam: BeamSpec | None = Field(default=None, description="Beam geometry, instead of stiffness (ideal).")
    beam_mass: Number = Field(
        default=0.0, description="Mass of one parallelogram's beams [kg] (ideal; 0: massless)."
    )
    separation: Number | None = Field(default=None, description="Distance between the two beams [m] (beams).")
    at: tuple[Number, Number] | None = Field(
        default=None,
        description="Centre of the beams' `to` ends at rest [m] (beams; parallelogram only); default: the "
        "`to` stage's position, or with `to` ground the `from` ends centred on the `from` stage's position.",
    )
    segments: int = Field(default=8, ge=1, le=64, description="Sub-elements per beam (beams).")

    @model_validator(mode="after")
    def _fields_of_the_model(self):
        given = self.model_fields_set
        if self.model == "ideal":
            wrong = [f for f in _BEAMS_ONLY if f in given]
            if wrong:
                raise ValueError(
                    f"`{wrong[0]}` belongs to `model: beams`; an ideal parallelogram takes "
                    "`stiffness` or `beam` (and `beam_mass`)"
                )
            if (self.stiffness is None) == (self.beam is None):
                raise ValueError("give exactly one of `stiffness` or `beam`")
        else:
            wrong = [f for f in _IDEAL_ONLY if f in given]
            if wrong:
                raise ValueError(
                    f"`{wrong[0]}` belongs to `model: ideal`; `model: beams` takes "
                    "`separation`, `thickness`, `height`, `modulus` and optional `density`"
                )
            missing = [
                f for f in ("separation", "thickness", "height", "modulus") if getattr(self, f) is None
            ]
            if missing:
                raise ValueError(f"`model: beams` needs `{missing[0]}`")
        return self


class ParallelogramSpec(_Flexure):
    """A parallelogram flexure joining stage ``from`` to stage ``to``."""

    type: Literal["parallelogram"]
    name: Name | None = None
    from_: Name = Field(alias="from", description="Stage at the near end of the beams.")
    to: Name = Field(description="Stage at the far end of the beams.")
    direction: Direction = Field(description="Unit direction of the beams from `from` to `to`.")


class DPFMSpec(_Flexure):
    """A double parallelogram flexure module primary → secondary → reference (``at``
    is for single parallelograms).

    Expands to parallelograms ``NAME.ps`` (primary→secondary along
    ``direction``) and ``NAME.sr`` (secondary→reference along its opposite).
    """

    type: Literal["dpfm"]
    name: Name | None = None

    @model_validator(mode="after")
    def _no_at(self):
        if self.at is not None:
            raise ValueError(
                "`at` places one parallelogram's beams; write the DPFM as two parallelograms to use it"
            )
        return self

    primary: Name
    secondary: Name = Field(description="The secondary stage (declared under `stages`).")
    reference: Name
    direction: Direction = Field(description="Unit direction of the primary→secondary beams.")


class SpringSpec(_Spec):
    """A linear spring along ``axis`` between stage ``from`` and stage ``to`` (default ground);
    ``axis: theta`` makes it torsional, between the stages' rotations."""

    type: Literal["spring"]
    name: Name | None = None
    from_: Name = Field(alias="from")
    to: Name = GROUND
    axis: PoseDirection = Field(description="Direction along which the spring acts, or `theta`.")
    stiffness: Number = Field(description="Stiffness [N/m], or [N m/rad] with `axis: theta`.")


class BeamElementSpec(_Section):
    """A slender beam clamped at ``start`` on stage ``from`` and at ``end`` on stage ``to``
    (large deflection, stretching; see flexnet.model.elements.beam)."""

    type: Literal["beam"]
    name: Name | None = None
    from_: Name = Field(alias="from", description="Stage the beam is clamped to at `start`.")
    to: Name = Field(description="Stage the beam is clamped to at `end`.")
    start: tuple[Number, Number] = Field(description="Attachment point on `from`, global, at rest [m].")
    end: tuple[Number, Number] = Field(description="Attachment point on `to`, global, at rest [m].")
    thickness: Number = Field(description="In-plane beam thickness T [m].")
    height: Number = Field(description="Out-of-plane beam height H [m].")
    modulus: Number = Field(description="Young's modulus E [Pa], for bending and stretching.")
    segments: int = Field(default=8, ge=1, le=64, description="Corotational sub-elements.")


ElementSpec = Annotated[
    Union[ParallelogramSpec, DPFMSpec, SpringSpec, BeamElementSpec], Field(discriminator="type")
]


class ChannelSpec(_Spec):
    """A force input or a displacement output on a stage, along ``direction``
    (``theta``: a moment [N m] or a rotation [rad])."""

    stage: Name
    direction: PoseDirection


class PrescribedSpec(_Spec):
    """A prescribed displacement of one coordinate (``STAGE.x``, ``STAGE.y`` or ``STAGE.theta``)."""

    coordinate: str
    value: Number = Field(description="Displacement [m], or rotation [rad] for STAGE.theta.")
    held_by: str | None = Field(
        default=None,
        description="Input name or coordinate whose force holds it (default: the coordinate itself).",
    )


class LoadSpec(_Spec):
    """A constant static force (or, with ``direction: theta``, moment) on a stage."""

    stage: Name
    direction: PoseDirection
    force: Number = Field(description="Force [N], or moment [N m] with `direction: theta`.")


class OperatingPointSpec(_Spec):
    prescribed: list[PrescribedSpec] = Field(default_factory=list)
    loads: list[LoadSpec] = Field(default_factory=list)


class DampingSpec(_Spec):
    """Damping for frequency responses: modal ratio or Rayleigh ``D = alpha M + beta K``."""

    model: Literal["modal", "rayleigh"] = "modal"
    ratio: Number = Field(default=1e-3, description="Modal damping ratio [-].")
    alpha: Number = Field(default=0.0, description="Rayleigh mass coefficient [1/s].")
    beta: Number = Field(default=0.0, description="Rayleigh stiffness coefficient [s].")


class MechanismSpec(_Spec):
    """A planar flexure mechanism: stages (nodes) joined by elements (edges)."""

    name: str | None = None
    description: str | None = None
    parameters: dict[Name, Number] = Field(
        default_factory=dict,
        description="Named numbers; later ones may use earlier ones. Each has the dimension of its "
        "value: a quantity (`47.5 mm`) its unit's; an expression over parameters the one it computes; "
        "a bare number, or an expression of numbers only, is SI in the unit of the fields that use it "
        "(`Y1o: 0.05` in `value: Y1o*L` is a fraction). Every use is checked.",
    )
    stages: dict[Name, StageSpec]
    elements: list[ElementSpec]
    inputs: dict[Name, ChannelSpec] = Field(default_factory=dict)
    outputs: dict[Name, ChannelSpec] = Field(default_factory=dict)
    operating_point: OperatingPointSpec = Field(default_factory=OperatingPointSpec)
    independent: list[str] = Field(default_factory=list, description="Coordinates preferred as independent.")
    geometric_stiffness: bool = Field(
        default=True, description="Include the load-stiffening term sum(lambda * Hessian(g))."
    )
    damping: DampingSpec = Field(default_factory=DampingSpec)

    @model_validator(mode="before")
    @classmethod
    def _stage_keys_as_text(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key in ("stages", "parameters", "inputs", "outputs"):
                if isinstance(data.get(key), dict):
                    data = {**data, key: {_as_name(k): v for k, v in data[key].items()}}
        return data


_TAGS = {"parallelogram", "dpfm", "spring", "beam"}


def _path(loc: tuple[Any, ...]) -> str:
    parts: list[str] = []
    for i, item in enumerate(loc):
        if i >= 2 and loc[i - 2] == "elements" and item in _TAGS:
            continue  # discriminator tag pydantic inserts
        if isinstance(item, str) and item.startswith(("function-", "tagged-union")):
            continue
        if item in ("float", "str", "constrained-str", "tuple[...]") or str(item).startswith(
            ("literal[", "function-after", "tuple[")
        ):
            continue
        parts.append("from" if item == "from_" else str(item))
    return ".".join(parts)


def _message(error: dict[str, Any]) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key (check the spelling; see `flexnet schema`)"
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        return f"unknown element type {error.get('input', {}).get('type')!r}; expected one of {sorted(_TAGS)}"
    if kind == "union_tag_not_found":
        return "element needs a `type` (parallelogram, dpfm, spring or beam)"
    msg = error["msg"]
    return msg.removeprefix("Value error, ")


def validate(
    data: dict[str, Any], lines: dict[str, int] | None = None, file: str | None = None
) -> MechanismSpec:
    """Validate parsed YAML against the schema.

    Raises
    ------
    SchemaError
        Listing every problem with its field path and line.
    """
    try:
        return MechanismSpec.model_validate(data)
    except ValidationError as exc:
        problems = []
        seen = set()
        for error in exc.errors():
            path = _path(error["loc"])
            message = _message(error)
            if (path, message) in seen:
                continue
            seen.add((path, message))
            problems.append(Problem(path, message, line_of(lines or {}, path)))
        # A Number that is neither float nor str yields two messages; keep the clearest.
        raise SchemaError(_merge_union_messages(problems), file=file) from None


def validate_ignoring_unknown_keys(
    data: dict[str, Any],
    problems: list[Problem],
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
        return validate(trimmed, lines, file)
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


def json_schema() -> dict[str, Any]:
    """JSON Schema of the mechanism file format (for editors)."""
    schema = MechanismSpec.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "flexnet mechanism"
    return schema
