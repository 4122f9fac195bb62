"""Structure commands: ``info``, ``matrices``, ``check``, ``schema``."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

from ..cli import add_common, command, emit, load_from_args, note, parse_assignments
from ..errors import SchemaError


def _stage_rows(mech):
    return {
        name: {"mass_kg": s.mass, "fixed": list(s.fixed), "position_m": s.position}
        for name, s in mech.stages.items()
    }


def _element_rows(mech):
    rows = []
    for e in mech.elements:
        row = {"name": e.name, "type": type(e).__name__.lower(), "from": e.a, "to": e.b}
        for attr in ("direction", "axis"):
            if hasattr(e, attr):
                row[attr] = [float(v) for v in getattr(e, attr)]
        for attr, key in (("length", "length_m"), ("stiffness", "stiffness_n_per_m")):
            if hasattr(e, attr):
                row[key] = float(getattr(e, attr))
        rows.append(row)
    return rows


def _info_text(mech) -> str:
    lines = [f"{mech.name}: {len(mech.stages)} stages, {len(mech.elements)} elements"]
    lines.append("stages (mass [kg], fixed):")
    for name, s in mech.stages.items():
        fixed = f"  fixed {','.join(s.fixed)}" if s.fixed else ""
        lines.append(f"  {name:<8} {s.mass:.6g}{fixed}")
    lines.append("elements:")
    for row in _element_rows(mech):
        extra = f" dir {row.get('direction', row.get('axis'))}"
        if "length_m" in row:
            extra += f" L {row['length_m'] * 1e3:.4g} mm"
        lines.append(
            f"  {row['name']:<8} {row['type']:<13} {row['from']} -> {row['to']}{extra} k {row['stiffness_n_per_m']:.6g} N/m"
        )
    lines.append(f"coordinates ({len(mech.coordinates)}): {' '.join(mech.coordinates)}")
    lines.append(f"constraints: {mech.n_constraints} (rank {mech.elimination.rank})")
    lines.append(f"DOF: {mech.dof}")
    lines.append(f"independent: {' '.join(mech.independent)}")
    lines.extend(f"note: {n}" for n in mech.notes)
    return "\n".join(lines)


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
    from ..display import without_roundoff

    cells = [[_number(v) for v in row] for row in without_roundoff(matrix)]
    width = 2 + max(len(text) for text in [*labels, *(c for row in cells for c in row)])
    head = " " * width + "".join(f"{label:>{width}}" for label in labels)
    rows = [f"{label:<{width}}" + "".join(f"{c:>{width}}" for c in row) for label, row in zip(labels, cells)]
    return "\n".join([f"{name} [{unit}]", head, *rows])


def _vector_text(values) -> str:
    from ..display import without_roundoff

    return " ".join(_number(v) for v in without_roundoff(values))


def _operating_point_lines(op) -> list[str]:
    from ..display import without_roundoff

    forces = [*op.holding_forces.values(), *op.axial_forces.values()]
    force_scale = max((abs(f) for f in forces), default=0.0)
    displacements = without_roundoff(list(op.displacements.values()))
    deflections = without_roundoff(list(op.deflections.values()))
    axial = without_roundoff(list(op.axial_forces.values()), force_scale)
    lines = ["operating point (displacement [mm]):"]
    lines += [f"  {c:<8} {v * 1e3:+.6f}" for c, v in zip(op.displacements, displacements)]
    if op.holding_forces:
        held = without_roundoff(list(op.holding_forces.values()), force_scale)
        lines.append(
            "holding forces [N]: " + ", ".join(f"{c} {_number(f)}" for c, f in zip(op.holding_forces, held))
        )
    lines.append("flexures (transverse deflection [mm], axial force [N]):")
    lines += [
        f"  {n:<8} {t * 1e3:+.6f}  {_number(f):>12}" for n, t, f in zip(op.deflections, deflections, axial)
    ]
    return lines


def _matrices_text(mech, model) -> str:
    from ..display import ROUNDOFF

    op = model.operating_point
    lines = [f"{mech.name}: {model.dof} DOF about the operating point"]
    lines += _operating_point_lines(op)
    lines.extend(f"warning: {w}" for w in op.warnings)
    lines.append(
        f"(entries below {ROUNDOFF:g} of the largest in their matrix, vector or list are shown as 0)"
    )
    lines.append(matrix_text("M", model.M, model.independent, "kg"))
    lines.append(matrix_text("K", model.K, model.independent, "N/m"))
    for name, q in model.inputs.items():
        lines.append(
            f"input {name} (generalized force per N over {', '.join(model.independent)}): {_vector_text(q)}"
        )
    for name, c in model.outputs.items():
        lines.append(f"output {name} (m per unit of {', '.join(model.independent)}): {_vector_text(c)}")
    return "\n".join(lines)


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
            "units": {
                "M": "kg",
                "K": "N/m",
                "operating_point": "m",
                "holding_forces": "N",
                "axial_forces": "N",
            },
        }
        emit(args, data, lambda: _matrices_text(mech, model))

    return run


@command("check", "validate a mechanism file and list every problem")
def _check(parser):
    add_common(parser)

    def run(args):
        from ..mechanism import check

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
        from ..schema import json_schema

        json.dump(json_schema(), sys.stdout, indent=2)
        sys.stdout.write("\n")

    return run


__all__ = ["matrix_text", "parse_assignments"]
