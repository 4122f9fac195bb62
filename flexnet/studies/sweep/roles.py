"""Parameter roles: which parameters a sweep may vary without a new operating
point (mass-only), without rebuilding the mechanism (operating-point-only),
or only with both (structural); and grid flattening."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from flexnet.format.expressions import ExpressionError, names_in
from flexnet.model.mechanism import Mechanism

__all__ = ["mass_only_parameters", "operating_only_parameters", "grid_points"]

_NOT_NUMERIC = {
    "type",
    "name",
    "from",
    "to",
    "primary",
    "secondary",
    "reference",
    "stage",
    "coordinate",
    "held_by",
    "fixed",
    "label",
    "model",
    "description",
    "independent",
    "count",
}


def _numeric_leaves(tree: Any, path: str = ""):
    """(path, value) of every string leaf that may hold an expression."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            if key in _NOT_NUMERIC or (key in ("direction", "axis") and isinstance(value, str)):
                continue
            yield from _numeric_leaves(value, f"{path}.{key}" if path else str(key))
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            yield from _numeric_leaves(value, f"{path}.{i}")
    elif isinstance(tree, str):
        yield path, tree


def _names(value: str) -> set[str]:
    try:
        return names_in(value)
    except ExpressionError:
        return set()


#: Fields the mass matrix is linear in (and nothing else uses): a sweep over
#: parameters only they use re-assembles M from basis matrices.
_MASS_FIELDS = {"stages": ("mass", "inertia"), "elements": ("beam_mass", "density")}


def _is_mass_field(path: str) -> bool:
    """``stages.NAME.mass``, ``stages.NAME.inertia`` (and its entries ``.inertia.0``,
    ``.inertia.0.1`` in space), ``elements.K.beam_mass`` and ``elements.K.density``."""
    section, *rest = path.split(".")
    return section in _MASS_FIELDS and len(rest) >= 2 and rest[1] in _MASS_FIELDS[section]


def _parameter_roles(mech: Mechanism) -> dict[str, set[str]]:
    """For each parameter, which kinds of field depend on it (directly or
    through other parameters): ``mass`` (the fields M is linear in: stage
    masses and inertias, the beams' ``beam_mass`` and ``density``),
    ``operating`` (the ``operating_point`` section) or ``structure``
    (everything else)."""
    spec = mech.spec.model_dump(by_alias=True)
    params = spec.pop("parameters", {})
    uses = {p: _names(v) if isinstance(v, str) else set() for p, v in params.items()}
    roles: dict[str, set[str]] = {p: set() for p in params}
    for path, value in _numeric_leaves(spec):
        if _is_mass_field(path):
            role = "mass"
        elif path.startswith("operating_point."):
            role = "operating"
        else:
            role = "structure"
        stack = list(_names(value))
        seen: set[str] = set()
        while stack:
            name = stack.pop()
            if name in seen or name not in roles:
                continue
            seen.add(name)
            roles[name].add(role)
            stack.extend(uses.get(name, ()))
    return roles


def mass_only_parameters(mech: Mechanism) -> set[str]:
    """Parameters that only mass fields depend on (directly or through other parameters)."""
    return {p for p, r in _parameter_roles(mech).items() if r <= {"mass"}}


def operating_only_parameters(mech: Mechanism) -> set[str]:
    """Parameters that only the operating point (prescribed displacements, loads) depends on."""
    return {p for p, r in _parameter_roles(mech).items() if r == {"operating"}}


def grid_points(grid: Mapping[str, Iterable[float]]) -> dict[str, np.ndarray]:
    """Flatten a grid (first axis first, 'ij' order) into per-parameter point arrays."""
    axes = [np.asarray(list(v), float) for v in grid.values()]
    mesh = np.meshgrid(*axes, indexing="ij") if axes else []
    return {name: m.ravel() for name, m in zip(grid, mesh)}
