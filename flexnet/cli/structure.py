"""Structure commands: ``info``, ``matrices``, ``check``, ``schema``."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

from flexnet.cli.common import command, emit, note
from flexnet.cli.options import add_common, load_from_args, parse_assignments
from flexnet.errors import SchemaError


def _stage_rows(mech):
    rows = {}
    for name, s in mech.stages.items():
        rows[name] = {"mass_kg": s.mass, "fixed": list(s.fixed), "position_m": s.position}
        if s.inertia is not None:
            rows[name]["inertia_kg_m2"] = s.inertia
    return rows


def _element_rows(mech):
    return [{"name": e.name, "type": e.kind, "from": e.a, "to": e.b, **e.summary()} for e in mech.elements]


#: The SI unit suffix of a summary key (``length_m``) → how ``info`` prints it: (factor, unit).
_UNITS = {
    "m": (1e3, "mm"),
    "kg": (1e3, "g"),
    "pa": (1e-9, "GPa"),
    "n_per_m": (1.0, "N/m"),
    "n_m_per_rad": (1.0, "N m/rad"),
    "kg_per_m3": (1.0, "kg/m^3"),
}
#: Short labels of common quantities (others print under their own name).
_LABELS = {
    "length": "L",
    "stiffness": "k",
    "transverse_stiffness": "k",
    "beam_mass": "beams",
    "thickness": "T",
    "height": "H",
    "modulus": "E",
    "density": "rho",
    "axial_stiffness": "EA/L",
}


def _quantity(key: str) -> tuple[str, float, str] | None:
    """``length_m`` → ("L", 1e3, "mm"): label, factor and unit of a summary key, or
    None for a key without an SI unit suffix."""
    for suffix in sorted(_UNITS, key=len, reverse=True):
        if key.endswith(f"_{suffix}"):
            name = key[: -len(suffix) - 1]
            return (_LABELS.get(name, name), *_UNITS[suffix])
    return None


def _element_text(row: dict) -> str:
    """One line of ``info`` per element: where it acts, then every scalar quantity of its summary."""
    where = row.get("direction", row.get("axis"))
    if "start_m" in row:
        where = f"from ({row['start_m'][0] * 1e3:.4g}, {row['start_m'][1] * 1e3:.4g}) mm"
    shown = []
    for key, value in row.items():
        quantity = _quantity(key)
        if quantity is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
            label, factor, unit = quantity
            shown.append(f"{label} {value * factor:.6g} {unit}")
    return f"  {row['name']:<8} {row['type']:<13} {row['from']} -> {row['to']} {where} {' '.join(shown)}"


def _inertia_text(inertia) -> str:
    """One number in the plane; in space the matrix's diagonal, or all of it."""
    if isinstance(inertia, float):
        return f"{inertia:.4g}"
    rows = [[float(v) for v in row] for row in inertia]
    if all(rows[i][j] == 0 for i in range(3) for j in range(3) if i != j):
        return "diag(" + ", ".join(f"{rows[i][i]:.4g}" for i in range(3)) + ")"
    return "[" + "; ".join(" ".join(f"{v:.4g}" for v in row) for row in rows) + "]"


def _info_text(mech) -> str:
    lines = [f"{mech.name}: {len(mech.stages)} stages, {len(mech.elements)} elements"]
    lines.append("stages (mass [kg], inertia [kg m^2], fixed):")
    for name, s in mech.stages.items():
        fixed = f"  fixed {','.join(s.fixed)}" if s.fixed else ""
        inertia = f"  J {_inertia_text(s.inertia)}" if s.inertia is not None else ""
        lines.append(f"  {name:<8} {s.mass:.6g}{inertia}{fixed}")
    lines.append("elements:")
    lines.extend(_element_text(row) for row in _element_rows(mech))
    lines.append(
        f"coordinates ({len(mech.coordinates)}{_coordinate_units(mech.coordinates)}): {' '.join(mech.coordinates)}"
    )
    lines.append(f"constraints: {mech.n_constraints} (rank {mech.elimination.rank})")
    lines.append(f"DOF: {mech.dof}")
    lines.append(f"independent: {' '.join(mech.independent)}")
    lines += _channel_lines(mech)
    lines.extend(f"note: {n}" for n in mech.notes)
    return "\n".join(lines)


def _coordinate_units(coordinates) -> str:
    """``; x, y [m], theta [rad]`` when rotations are among ``coordinates`` (else nothing)."""
    from flexnet.model.quantities import ROTATION, TRANSLATION, is_rotation

    return f"; x, y [{TRANSLATION}], theta [{ROTATION}]" if any(map(is_rotation, coordinates)) else ""


def _channel_lines(mech) -> list[str]:
    """The inputs and outputs, each with its unit (``M [N m]``, ``theta [rad]``)."""
    units = mech.units
    lines = []
    if mech.data.inputs:
        lines.append("inputs: " + ", ".join(f"{n} [{units.input(n)}]" for n in mech.data.inputs))
    if mech.data.outputs:
        lines.append("outputs: " + ", ".join(f"{n} [{units.output(n)}]" for n in mech.data.outputs))
    return lines


@command("info", "stages, elements, coordinates, constraints, DOF and independent coordinates")
def _info(parser):
    add_common(parser)

    def run(args):
        mech = load_from_args(args)
        data = {
            "name": mech.name,
            "stages": _stage_rows(mech),
            "elements": _element_rows(mech),
            "coordinates": mech.coordinates,
            "constraints": mech.n_constraints,
            "rank": mech.elimination.rank,
            "dof": mech.dof,
            "independent": mech.independent,
            "notes": mech.notes,
        }
        emit(args, data, lambda: _info_text(mech))

    return run


def _number(value: float) -> str:
    return "0" if value == 0 else f"{value:.6g}"


def matrix_text(name: str, matrix, labels: Sequence[str], unit: str) -> str:
    """A labelled matrix in aligned, fixed-width columns, roundoff shown as 0."""
    from flexnet.viz.display import without_roundoff

    cells = [[_number(v) for v in row] for row in without_roundoff(matrix)]
    width = 2 + max(len(text) for text in [*labels, *(c for row in cells for c in row)])
    head = " " * width + "".join(f"{label:>{width}}" for label in labels)
    rows = [f"{label:<{width}}" + "".join(f"{c:>{width}}" for c in row) for label, row in zip(labels, cells)]
    return "\n".join([f"{name} [{unit}]", head, *rows])


def _vector_text(values) -> str:
    from flexnet.viz.display import without_roundoff

    return " ".join(_number(v) for v in without_roundoff(values))


def coordinate_lines(op) -> list[str]:
    """The operating point by coordinate: displacements [mm]; with rotations among
    them, rotations [mrad], each value followed by its unit."""
    from flexnet.model.quantities import is_rotation
    from flexnet.viz.display import coordinate_scale, without_roundoff

    values = without_roundoff(list(op.displacements.values()))
    if not any(map(is_rotation, op.displacements)):
        return ["operating point (displacement [mm]):"] + [
            f"  {c:<8} {v * 1e3:+.6f}" for c, v in zip(op.displacements, values)
        ]
    lines = ["operating point (displacement [mm], rotation [mrad]):"]
    for c, v in zip(op.displacements, values):
        factor, unit = coordinate_scale(c)
        lines.append(f"  {c:<8} {v * factor:+.6f} {unit}")
    return lines


def holding_line(op, units, force_scale: float) -> str:
    """The holding forces [N] (and moments [N m], each with its unit, when a moment holds one)."""
    from flexnet.viz.display import without_roundoff

    held = without_roundoff(list(op.holding_forces.values()), force_scale)
    if not units.held_by_moments & set(op.holding_forces):
        return "holding forces [N]: " + ", ".join(
            f"{c} {_number(f)}" for c, f in zip(op.holding_forces, held)
        )
    return "holding forces [N] and moments [N m]: " + ", ".join(
        f"{c} {_number(f)} {units.holding(c)}" for c, f in zip(op.holding_forces, held)
    )


def _operating_point_lines(op, units) -> list[str]:
    from flexnet.viz.display import without_roundoff

    forces = [*op.holding_forces.values(), *op.axial_forces.values()]
    force_scale = max((abs(f) for f in forces), default=0.0)
    deflections = without_roundoff(list(op.deflections.values()))
    axial = without_roundoff(list(op.axial_forces.values()), force_scale)
    lines = coordinate_lines(op)
    if op.holding_forces:
        lines.append(holding_line(op, units, force_scale))
    lines.append("flexures (transverse deflection [mm], axial force [N]):")
    lines += [
        f"  {n:<8} {t * 1e3:+.6f}  {_number(f):>12}" for n, t, f in zip(op.deflections, deflections, axial)
    ]
    return lines


def _matrices_text(mech, model) -> str:
    from flexnet.viz.display import ROUNDOFF, matrix_unit

    op, units, over = model.operating_point, model.units, ", ".join(model.independent)
    lines = [f"{mech.name}: {model.dof} DOF about the operating point"]
    lines += _operating_point_lines(op, units)
    lines.extend(f"warning: {w}" for w in op.warnings)
    lines.append(
        f"(entries below {ROUNDOFF:g} of the largest in their matrix, vector or list are shown as 0)"
    )
    lines.append(matrix_text("M", model.M, model.independent, matrix_unit("M", model.independent)))
    lines.append(matrix_text("K", model.K, model.independent, matrix_unit("K", model.independent)))
    for name, q in model.inputs.items():
        lines.append(
            f"input {name} (generalized force per {units.input(name)} over {over}): {_vector_text(q)}"
        )
    for name, c in model.outputs.items():
        lines.append(f"output {name} ({units.output(name)} per unit of {over}): {_vector_text(c)}")
    return "\n".join(lines)


def _matrices_units(model) -> dict:
    """The ``units`` of ``flexnet matrices --json``: one unit per key, or, where
    translations and rotations mix, one per entry (a coordinate → unit map for
    the operating point and the holding forces, a matrix of units for M and K)."""
    from flexnet.model.quantities import coordinate_unit, is_rotation, mass_unit, stiffness_unit

    op, units, independent = model.operating_point, model.units, model.independent
    mixed = any(map(is_rotation, op.displacements))

    def entries(unit):
        return [[unit(a, b) for b in independent] for a in independent]

    moments = bool(units.held_by_moments & set(op.holding_forces))
    turning = any(map(is_rotation, independent))
    return {
        "M": entries(mass_unit) if turning else "kg",
        "K": entries(stiffness_unit) if turning else "N/m",
        "operating_point": {c: coordinate_unit(c) for c in op.displacements} if mixed else "m",
        "holding_forces": {c: units.holding(c) for c in op.holding_forces} if moments else "N",
        "axial_forces": "N",
    }


@command("matrices", "operating point and the linearized M, K, inputs and outputs")
def _matrices(parser):
    add_common(parser)
    parser.add_argument(
        "--no-geometric-stiffness",
        action="store_true",
        help="leave out the load-stiffening term (the paper's linearize-at-the-onset model)",
    )

    def run(args):
        mech = load_from_args(args)
        model = mech.linearize(geometric_stiffness=False if args.no_geometric_stiffness else None)
        op = model.operating_point
        for w in op.warnings:
            note(args, f"warning: {w}")
        data = {
            "dof": model.dof,
            "coordinates": model.coordinates,
            "independent": model.independent,
            "M": model.M,
            "K": model.K,
            "inputs": model.inputs,
            "outputs": model.outputs,
            "operating_point": op.displacements,
            "holding_forces": op.holding_forces,
            "deflections": op.deflections,
            "axial_forces": op.axial_forces,
            "units": _matrices_units(model),
        }
        emit(args, data, lambda: _matrices_text(mech, model))

    return run


@command("check", "validate a mechanism file and list every problem")
def _check(parser):
    add_common(parser)

    def run(args):
        from flexnet.model.mechanism import check

        mech, found = check(args.file, **parse_assignments(args.set))
        if found:
            exc = SchemaError(found, file=args.file)
            problems = exc.describe_all()
            if args.json:
                emit(args, {"valid": False, "problems": [vars(p) for p in exc.problems]}, str)
            else:
                print("\n".join(problems), file=sys.stderr)
                print(
                    f"flexnet: {len(problems)} problem{'s' if len(problems) > 1 else ''} in {args.file}",
                    file=sys.stderr,
                )
            return 2
        warnings = mech.operating_point().warnings  # an unreachable operating point is an error too
        emit(
            args,
            {"valid": True, "dof": mech.dof, "notes": mech.notes, "warnings": warnings},
            lambda: f"{args.file}: valid; {len(mech.coordinates)} coordinates, {mech.dof} DOF",
        )
        for w in warnings:
            note(args, f"warning: {w}")

    return run


@command("schema", "print the JSON Schema of the mechanism file format")
def _schema(parser):
    def run(args):
        from flexnet.model.mechanism import file_schema

        json.dump(file_schema(), sys.stdout, indent=2)
        sys.stdout.write("\n")

    return run


__all__ = ["matrix_text", "parse_assignments", "coordinate_lines", "holding_line"]
