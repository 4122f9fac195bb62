"""MkDocs hooks: the mechanism-file reference is built from flexnet's schema at build time.

``docs/yaml-reference.md`` is prose with one marker, ``<!-- flexnet:schema -->``,
which :func:`on_page_markdown` replaces by a table of every key of the
format, from the JSON Schema of the same pydantic models that validate files
(:func:`flexnet.model.mechanism.file_schema`); the page cannot disagree with the
loader.  The Python API pages come from the docstrings (mkdocstrings).
"""

from __future__ import annotations

from typing import Any

MARKER = "<!-- flexnet:schema -->"

#: The sections of the reference that are not element entries, in this order
#: (element entries follow the stages, in the order of the element registry).
_DEF_ORDER = ["StageSpec", "ChannelSpec", "OperatingPointSpec", "PrescribedSpec", "LoadSpec", "DampingSpec"]

#: Where the top-level definitions are used in a file (for the section headings).
_DEF_PLACE = {
    "StageSpec": "`stages.NAME`",
    "ChannelSpec": "`inputs.NAME` and `outputs.NAME`",
    "OperatingPointSpec": "`operating_point`",
    "PrescribedSpec": "an item of `operating_point.prescribed`",
    "LoadSpec": "an item of `operating_point.loads`",
    "DampingSpec": "`damping`",
}


def _element_places(defs: dict[str, Any]) -> dict[str, str]:
    """Each element entry's definition → where it goes, from the registry."""
    from flexnet.model.elements import registry

    return {t.spec.__name__: f"an item of `elements` with `type: {t.tag}`" for t in registry.types()}


def _nested_places(defs: dict[str, Any]) -> dict[str, str]:
    """Definitions used as a field of another (a parallelogram's `beam`): where."""
    users: dict[str, list[str]] = {}
    for owner, definition in defs.items():
        for key, prop in definition.get("properties", {}).items():
            for ref in _refs(prop):
                users.setdefault(ref, []).append(f"`{key}` of [{owner}](#{_anchor(owner)})")
    return {name: ", ".join(places) for name, places in users.items()}


def _refs(fragment: Any) -> list[str]:
    if isinstance(fragment, dict):
        here = [fragment["$ref"].rsplit("/", 1)[-1]] if "$ref" in fragment else []
        return here + [r for v in fragment.values() for r in _refs(v)]
    if isinstance(fragment, list):
        return [r for v in fragment for r in _refs(v)]
    return []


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
        description = prop.get("description", "")
        req = "yes" if key in required else ""
        rows.append(
            f"| `{key}` | {_cell(_type_of(prop))} | {req} | {_default_of(prop)} | {_cell(description)} |"
        )
    return rows


def schema_tables(schema: dict[str, Any]) -> str:
    """The Markdown tables of every definition of ``schema``: the top level first,
    the stages, the element entries, what they nest, then the rest."""
    defs = schema.get("$defs", {})
    places = {**_nested_places(defs), **_DEF_PLACE, **_element_places(defs)}
    elements = list(_element_places(defs))
    nested = sorted(d for d in defs if d not in _DEF_ORDER and d not in elements)
    order = [_DEF_ORDER[0], *elements, *nested, *_DEF_ORDER[1:]]
    out = ["## Top level", "", *_fields_table("MechanismSpec", schema), ""]
    for name in (d for d in order if d in defs):
        s = defs[name]
        out += [f"## {name}", ""]
        if name in places:
            out += [f"Used as {places[name]}.", ""]
        if s.get("description"):
            out += [" ".join(s["description"].split()), ""]
        out += [*_fields_table(name, s), ""]
    return "\n".join(out)


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Fill the schema marker of the YAML reference."""
    if MARKER not in markdown:
        return markdown
    from flexnet.model.mechanism import file_schema

    return markdown.replace(MARKER, schema_tables(file_schema()))
