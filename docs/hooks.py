"""MkDocs hooks: the mechanism-file reference is built from flexnet's schema at build time.

``docs/yaml-reference.md`` is prose with one marker, ``<!-- flexnet:schema -->``,
which :func:`on_page_markdown` replaces by a table of every key of the
format, from the JSON Schema of the same pydantic models that validate files
(:func:`flexnet.format.schema.json_schema`); the page cannot disagree with the
loader.  The Python API pages come from the docstrings (mkdocstrings).
"""

from __future__ import annotations

from typing import Any

MARKER = "<!-- flexnet:schema -->"

#: Order of the sections of the YAML reference; definitions not listed come last.
_DEF_ORDER = [
    "StageSpec",
    "ParallelogramSpec",
    "DPFMSpec",
    "SpringSpec",
    "BeamSpec",
    "ChannelSpec",
    "OperatingPointSpec",
    "PrescribedSpec",
    "LoadSpec",
    "DampingSpec",
]

#: Where each definition is used in a file (for the section headings).
_DEF_PLACE = {
    "StageSpec": "`stages.NAME`",
    "ParallelogramSpec": "an item of `elements` with `type: parallelogram`",
    "DPFMSpec": "an item of `elements` with `type: dpfm`",
    "SpringSpec": "an item of `elements` with `type: spring`",
    "BeamSpec": "`beam` of a parallelogram or DPFM",
    "ChannelSpec": "`inputs.NAME` and `outputs.NAME`",
    "OperatingPointSpec": "`operating_point`",
    "PrescribedSpec": "an item of `operating_point.prescribed`",
    "LoadSpec": "an item of `operating_point.loads`",
    "DampingSpec": "`damping`",
}

#: Descriptions shown for fields whose schema entry has none.
_FALLBACK = {
    ("MechanismSpec", "name"): "Name of the mechanism (titles of outputs and figures).",
    ("MechanismSpec", "description"): "One line describing the mechanism.",
    ("MechanismSpec", "stages"): "The rigid stages, by name. `ground` is implicit and fixed.",
    ("MechanismSpec", "elements"): "Flexures and springs joining the stages (the edges of the graph).",
    ("MechanismSpec", "inputs"): "Named force inputs.",
    ("MechanismSpec", "outputs"): "Named displacement outputs.",
    ("MechanismSpec", "operating_point"): "Static state to linearize about.",
    ("MechanismSpec", "damping"): "Damping used by frequency responses.",
    ("ParallelogramSpec", "type"): "Element type tag.",
    ("ParallelogramSpec", "name"): "Element name (default: generated).",
    ("DPFMSpec", "type"): "Element type tag.",
    ("DPFMSpec", "name"): "Module name; its parallelograms are `NAME.ps` and `NAME.sr`.",
    ("DPFMSpec", "primary"): "The stage the module guides.",
    ("DPFMSpec", "reference"): "The stage (or `ground`) the module is mounted on.",
    ("SpringSpec", "type"): "Element type tag.",
    ("SpringSpec", "name"): "Element name (default: generated).",
    ("SpringSpec", "from"): "Stage the spring acts on.",
    ("SpringSpec", "to"): "Other end of the spring.",
    ("ChannelSpec", "stage"): "Stage the force acts on / whose displacement is measured.",
    ("ChannelSpec", "direction"): "Direction of the force or of the measured displacement.",
    ("PrescribedSpec", "coordinate"): "`STAGE.x` or `STAGE.y`.",
    ("LoadSpec", "stage"): "Stage the force acts on.",
    ("LoadSpec", "direction"): "Direction of the force.",
    ("OperatingPointSpec", "prescribed"): "Prescribed displacements, each held by a force.",
    ("OperatingPointSpec", "loads"): "Constant forces.",
    ("DampingSpec", "model"): "`modal` (every mode has ratio `ratio`) or `rayleigh`.",
}


def _anchor(name: str) -> str:
    return name.lower()


def _is_quantity(s: dict) -> bool:
    kinds = sorted(a.get("type", "?") for a in s.get("anyOf", []) if a.get("type") != "null")
    return kinds == ["number", "string"]


def _is_direction(s: dict) -> bool:
    return any("+x" in a.get("enum", []) for a in s.get("anyOf", []))


def _type_of(s: dict) -> str:
    """A short, readable type for a JSON-schema fragment."""
    if "$ref" in s:
        name = s["$ref"].rsplit("/", 1)[-1]
        return f"[{name}](#{_anchor(name)})"
    if _is_direction(s):
        return "[direction](#directions)"
    if _is_quantity(s):
        return "[number](#numbers)"
    if "anyOf" in s:
        parts = [a for a in s["anyOf"] if a.get("type") != "null"]
        return " or ".join(_type_of(a) for a in parts)
    if "oneOf" in s:
        return "one of " + ", ".join(_type_of(a) for a in s["oneOf"])
    if "const" in s:
        return f"`{s['const']}`"
    if "enum" in s:
        return " | ".join(f"`{v}`" for v in s["enum"])
    kind = s.get("type")
    if kind == "array":
        if "prefixItems" in s:
            return "[" + ", ".join(_type_of(a) for a in s["prefixItems"]) + "]"
        return "list of " + _type_of(s.get("items", {}))
    if kind == "object":
        if isinstance(s.get("additionalProperties"), dict):
            return "map NAME → " + _type_of(s["additionalProperties"])
        return "object"
    if kind == "integer":
        low = s.get("minimum", s.get("exclusiveMinimum"))
        return "integer" + (f" ≥ {low}" if low is not None else "")
    return kind or "any"


def _default_of(s: dict) -> str:
    if "default" not in s:
        return ""
    value = s["default"]
    if value is None:
        return "none"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if value == [] or value == {}:
        return "empty"
    return f"`{value}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _fields_table(model: str, s: dict) -> list[str]:
    required = set(s.get("required", []))
    rows = ["| key | type | required | default | meaning |", "|---|---|---|---|---|"]
    for key, prop in s.get("properties", {}).items():
        description = prop.get("description") or _FALLBACK.get((model, key), "")
        req = "yes" if key in required else ""
        rows.append(
            f"| `{key}` | {_cell(_type_of(prop))} | {req} | {_default_of(prop)} | {_cell(description)} |"
        )
    return rows


def schema_tables(schema: dict[str, Any]) -> str:
    """The Markdown tables of every definition of ``schema``: the top level first."""
    defs = schema.get("$defs", {})
    order = [d for d in _DEF_ORDER if d in defs] + sorted(d for d in defs if d not in _DEF_ORDER)
    out = ["## Top level", "", *_fields_table("MechanismSpec", schema), ""]
    for name in order:
        s = defs[name]
        out += [f"## {name}", ""]
        if name in _DEF_PLACE:
            out += [f"Used as {_DEF_PLACE[name]}.", ""]
        if s.get("description"):
            out += [" ".join(s["description"].split()), ""]
        out += [*_fields_table(name, s), ""]
    return "\n".join(out)


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Fill the schema marker of the YAML reference."""
    if MARKER not in markdown:
        return markdown
    from flexnet.format.schema import json_schema

    return markdown.replace(MARKER, schema_tables(json_schema()))
