"""Design-statics commands: ``statics``, ``range``, ``stiffness``, ``buckling``."""

from __future__ import annotations

import math

from flexnet.cli.common import UsageError, command, emit, note
from flexnet.cli.options import (
    add_common,
    add_points,
    check_given,
    flag_number,
    load_from_args,
    parse_distribution,
    parse_ranges,
    random_samples,
)
from flexnet.model.quantities import is_rotation

__all__: list[str] = []


# ------------------------------------------------------------- shared
def _strength_flag(text: str | None) -> float | None:
    """``--strength 300MPa`` [Pa]: a pressure with units, or a bare number in Pa."""
    if text is None:
        return None
    from flexnet.format.units import Dimension

    value, dimension = flag_number(text, "--strength", text)
    if dimension is not None and dimension != Dimension.of("Pa"):
        raise UsageError(
            f"--strength must be a stress (a pressure, Pa), got {dimension.describe()} in `{text}`"
        )
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"--strength must be a positive stress, got `{text}`")
    return value


def _mpa(value: float | None) -> str:
    return "not known" if value is None or not math.isfinite(value) else f"{value / 1e6:.6g}"


def _element_lines(stresses, force_scale: float) -> list[str]:
    """One line per element: axial force [N] (roundoff against ``force_scale`` shown
    as 0), largest stress, strength [MPa], safety factor."""
    from flexnet.viz.display import without_roundoff

    lines = ["elements (axial force [N], largest stress [MPa], strength [MPa], safety factor [-]):"]
    forces = without_roundoff([s.axial_force_n for s in stresses.values()], force_scale)
    for s, force in zip(stresses.values(), forces):
        axial = f"{force:+.6g}" if math.isfinite(force) else "-"
        factor = f"{s.safety_factor:.4g}" if s.safety_factor is not None else "-"
        strength = _mpa(s.strength_pa) if s.strength_pa else "-"
        stress = _mpa(s.max_stress_pa) if s.stressed else "-"
        lines.append(f"  {s.name:<10} {s.kind:<13} {axial:>13} {stress:>12} {strength:>8} {factor:>8}")
    return lines


# ------------------------------------------------------------- statics
@command("statics", "static state: displacements, holding forces, axial forces and stresses (or over a grid)")
def _statics(parser):
    add_common(parser)
    add_points(
        parser, "grid axis (repeatable, first axis first): loads, prescribed displacements, geometry", 100
    )
    parser.add_argument("--strength", metavar="STRESS", help="allowed stress for every element (300MPa)")
    parser.add_argument(
        "--plot", metavar="PNG", help="load-deflection and stress curves (one-parameter grid)"
    )
    parser.add_argument(
        "--out",
        metavar="RESULT",
        help="save the grid result (.json); an interrupted run leaves a partial one",
    )
    parser.add_argument("--resume", action="store_true", help="finish the partial result in --out")
    return _run_statics


def _statics_flags(args, grid, randoms) -> None:
    if grid and randoms:
        raise UsageError("use either --grid or --random, not both")
    if args.samples < 1:
        raise UsageError(f"--samples must be at least 1, got {args.samples}")
    if (args.out or args.resume) and not (grid or randoms):
        raise UsageError("--out and --resume are for a grid or samples (give --grid or --random)")
    if args.out and not args.out.endswith(".json"):
        raise UsageError(f"--out must end in .json, got `{args.out}`")
    if args.resume and not args.out:
        raise UsageError("--resume needs --out RESULT (the file of the interrupted run)")
    if args.plot and len(grid) != 1:
        raise UsageError("--plot needs a grid of one parameter (--grid NAME=START:STOP:N)")


def _run_statics(args) -> None:
    grid = parse_ranges(args.grid, "--grid")
    randoms = [parse_distribution(item) for item in args.random]
    _statics_flags(args, grid, randoms)
    strength = _strength_flag(args.strength)
    mech = load_from_args(args)
    if not grid and not randoms:
        return _one_state(args, mech, strength)
    check_given(args, mech, [*grid.values(), *randoms], "--grid/--random")
    return _many_states(args, mech, grid, randoms, strength)


def _one_state(args, mech, strength) -> None:
    from flexnet.cli.structure import coordinate_lines, holding_line
    from flexnet.model.stresses import element_stresses, smallest_safety_factor

    op = mech.operating_point()
    for w in op.warnings:
        note(args, f"warning: {w}")
    stresses = element_stresses(mech.assembly, op, strength)
    data = {
        "coordinates": list(op.coordinates),
        "displacements": op.displacements,
        "holding_forces": op.holding_forces,
        "elements": {
            s.name: {
                "axial_force_n": s.axial_force_n,
                "max_stress_pa": s.max_stress_pa,
                "strength_pa": s.strength_pa,
                "safety_factor": s.safety_factor,
            }
            for s in stresses.values()
        },
        "units": {c: mech.units.coordinate(c) for c in op.coordinates},
        "holding_units": {c: mech.units.holding(c) for c in op.holding_forces},
        "warnings": op.warnings,
    }

    def text() -> str:
        lines = [f"{mech.name}: static state at the operating point"]
        lines += coordinate_lines(op)
        forces = [*op.holding_forces.values(), *op.axial_forces.values()]
        force_scale = max(map(abs, forces), default=0.0)
        if op.holding_forces:
            lines.append(holding_line(op, mech.units, force_scale))
        lines += _element_lines(stresses, force_scale)
        smallest = smallest_safety_factor(stresses)
        if smallest:
            lines.append(f"smallest safety factor: {smallest[0]:.4g} ({smallest[1]})")
        if not any(s.known for s in stresses.values() if s.stressed):
            lines.append("no element's stress is known: give the beams' section (`beam:` or `model: beams`)")
        return "\n".join(lines)

    emit(args, data, text)


def _many_states(args, mech, grid, randoms, strength) -> None:
    from flexnet.studies.statics import StaticsInterrupted, static_sweep

    options = dict(checkpoint=args.out, resume=args.resume, progress=None if args.verbose else False)
    try:
        if grid:
            result = static_sweep(mech, grid={n: g.values for n, g in grid.items()}, **options)
        else:
            result = static_sweep(mech, samples=random_samples(randoms, args.samples, args.seed), **options)
    except StaticsInterrupted as stop:
        where = f"partial result in {stop.saved}; finish it with --resume" if stop.saved else "nothing saved"
        note(args, f"interrupted after {stop.done} of {stop.total} points: {where}")
        raise
    for remark in result.notes:
        note(args, remark)
    if args.out:
        result.save(args.out)
    if args.plot:
        _statics_plot(mech, result, args.plot, strength)
    units = {n: u for n in result.axes if (u := mech.units.parameter(n)) is not None}
    data = {
        **result.to_json(),
        "out": args.out,
        "plot": args.plot,
        "axis_units": units,
        "units": {c: mech.units.coordinate(c) for c in result.coordinates},
        "holding_units": {c: mech.units.holding(c) for c in result.prescribed},
    }
    emit(args, data, lambda: _grid_text(mech, result, args, units))


def _grid_text(mech, result, args, units: dict[str, str]) -> str:
    import numpy as np

    points = int(np.prod(result.shape))
    lines = [f"{mech.name}: {points} static states in {result.elapsed_s:.2f} s"]
    for name, values in result.axes.items():
        if name != "sample":
            unit = f" [{units[name] or '-'}]" if name in units else ""
            lines.append(f"  {name}{unit}: {values[0]:g} .. {values[-1]:g} ({values.size} values)")
    stress = result.data["max_stress_pa"]
    if np.any(np.isfinite(stress)):
        flat = np.nanargmax(np.where(np.isfinite(stress), stress, -np.inf))
        index = np.unravel_index(flat, stress.shape)
        where = ", ".join(f"{k}={v[i]:g}" for (k, v), i in zip(result.axes.items(), index[:-1]))
        lines.append(
            f"largest stress: {stress[index] / 1e6:.6g} MPa in {result.elements[index[-1]]} at {where}"
        )
    if len(result.axes) == 1 and result.shape[0] <= TABLE_ROWS:
        lines += _path_table(mech, result, units)
    lines += _strength_lines(mech, result, args)
    lines += [f"wrote {path}" for path in (args.out, args.plot) if path]
    return "\n".join(lines)


#: A one-axis sweep of at most this many points is printed point by point.
TABLE_ROWS = 41
#: A stress below this fraction of the sweep's largest is roundoff, printed as 0
#: (the unstressed rest state gives 1e-17 to 1e-11 of a working stress).
ROUNDOFF = 1e-9


def _path_table(mech, result, units: dict[str, str]) -> list[str]:
    """One row per point of a one-axis sweep: the axis value, every holding force
    [N or N m] and the largest stress [MPa] with its element."""
    import numpy as np

    ((name, values),) = result.axes.items()
    held = [f"held {c} [{mech.units.holding(c)}]" for c in result.prescribed]
    head = [f"{name} [{units.get(name) or '-'}]", *held, "largest stress [MPa]", "element"]
    rows = []
    scale = np.nanmax(np.abs(result.data["max_stress_pa"]), initial=0.0)
    for i, value in enumerate(values):
        forces = [f"{f:+.6g}" for f in result.data["holding_forces"][i]]
        stress = np.where(
            np.abs(result.data["max_stress_pa"][i]) < ROUNDOFF * scale, 0.0, result.data["max_stress_pa"][i]
        )
        known = np.isfinite(stress)
        if known.any():
            k = int(np.nanargmax(np.where(known, stress, -np.inf)))
            largest = [f"{stress[k] / 1e6:.6g}", result.elements[k]]
        else:
            largest = ["not known", "-"]
        rows.append([f"{value:g}", *forces, *largest])
    widths = [max(len(r[j]) for r in [head, *rows]) for j in range(len(head))]
    return ["  " + "  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in [head, *rows]]


def _strength_lines(mech, result, args) -> list[str]:
    """Where the stress reaches each element's strength (``--strength`` or the file's)."""
    import numpy as np

    given = _strength_flag(args.strength)
    strengths = np.array([given or _element_strength(mech, e) or np.nan for e in result.elements])
    if not np.isfinite(strengths).any():
        return ["strength not given (--strength, or `strength` in the file): no safety factors"]
    factor = strengths / result.data["max_stress_pa"]
    smallest = np.nanmin(np.where(np.isfinite(factor), factor, np.nan), axis=-1)
    over = int(np.sum(smallest < 1))
    total = smallest.size
    return [
        f"smallest safety factor: {np.nanmin(smallest):.4g}; the strength is exceeded at {over} of {total} points"
    ]


def _element_strength(mech, name: str) -> float | None:
    """The strength [Pa] the file gives the element called ``name``."""
    return next((e.strength for e in mech.assembly.elements if e.name == name), None)


def _statics_plot(mech, result, path: str, strength) -> None:
    """Load–deflection and stress curves along the one grid axis."""
    import numpy as np

    from flexnet.viz.display import coordinate_scale
    from flexnet.viz.figures import parameter_label, save
    from flexnet.viz.statics_figures import load_deflection_figure

    ((name, values),) = result.axes.items()
    moving = [
        c
        for i, c in enumerate(result.prescribed)
        if np.ptp(np.nan_to_num(result.data["holding_forces"][:, i])) > 0
    ]
    if moving:  # displacement control: the holding force over the prescribed displacement
        driven = moving[0]
        factor, unit = coordinate_scale(driven)
        x, x_label = result.displacement(driven) * factor, f"{driven} [{unit}]"
        loads = {c: result.data["holding_forces"][:, result.prescribed.index(c)] for c in moving}
        load_label = f"holding force [{mech.units.holding(driven)}]"
    else:  # load control: the displacements of the loaded stages over the load
        label, scale = parameter_label(name, mech.units.parameter(name))
        x, x_label = values * scale, label
        stages = {ch.stage for ch in mech.data.loads}
        shown = [c for c in result.coordinates if c.rpartition(".")[0] in stages and not is_rotation(c)]
        loads = {c: result.displacement(c) * 1e3 for c in shown}
        load_label = "displacement [mm]"
    stresses = {e: result.stress(e) for e in result.elements}
    strengths = {e.name: strength or e.strength for e in mech.assembly.elements}
    save(load_deflection_figure(x, x_label, loads, load_label, stresses, strengths, mech.name), path)


# ------------------------------------------------------------- range
@command("range", "range of motion of a coordinate: where the first element reaches its strength, each way")
def _range(parser):
    add_common(parser)
    parser.add_argument(
        "--coordinate", required=True, metavar="S.c", help="the coordinate driven (S.x, S.y, S.theta)"
    )
    parser.add_argument(
        "--strength", metavar="STRESS", help="allowed stress for every element (300MPa); default: the file's"
    )

    def run(args):
        from flexnet.analysis.range_of_motion import range_of_motion

        strength = _strength_flag(args.strength)
        mech = load_from_args(args)
        result = range_of_motion(mech, args.coordinate, strength)
        for remark in result.notes:
            note(args, remark)
        data = {"coordinate": result.coordinate, **result.record(), "notes": result.notes}
        emit(args, data, lambda: _range_text(mech, result))

    return run


def _range_text(mech, result) -> str:
    from flexnet.viz.display import coordinate_scale

    factor, unit = coordinate_scale(result.coordinate)
    lines = [f"{mech.name}: range of motion of {result.coordinate}"]
    for label, limit in (("positive", result.positive), ("negative", result.negative)):
        if limit.displacement is None:
            lines.append(f"  {label}: no limit found ({limit.note})")
        elif limit.limit == "buckling":
            lines.append(f"  {label}: {limit.displacement * factor:+.6g} {unit}: {limit.note}")
        else:
            lines.append(
                f"  {label}: {limit.displacement * factor:+.6g} {unit}, where {limit.element} reaches "
                f"{_mpa(limit.stress_pa)} MPa (strength {_mpa(limit.strength_pa)} MPa)"
            )
    return "\n".join(lines)


# ------------------------------------------------------------- stiffness
@command("stiffness", "tangent stiffness and compliance of a stage at the operating point")
def _stiffness(parser):
    add_common(parser)
    parser.add_argument("--stage", required=True, metavar="S", help="the stage")

    def run(args):
        from flexnet.analysis.stiffness import stage_stiffness

        mech = load_from_args(args)
        if args.stage not in mech.stages:
            raise UsageError(f"--stage: no stage `{args.stage}` (stages: {', '.join(mech.stages)})")
        result = stage_stiffness(mech.linearize(), args.stage)
        for remark in result.notes:
            note(args, remark)
        n = len(result.coordinates)
        data = {
            "stage": result.stage,
            "coordinates": result.coordinates,
            "stiffness": result.stiffness,
            "compliance": result.compliance,
            "rigid_directions": result.rigid_directions,
            "units": {
                "stiffness": [[result.unit(i, j) for j in range(n)] for i in range(n)],
                "compliance": [[result.compliance_unit(i, j) for j in range(n)] for i in range(n)],
            },
            "stable": result.stable,
            "notes": result.notes,
        }
        emit(args, data, lambda: _stiffness_text(mech, result))

    return run


def _stiffness_text(mech, result) -> str:
    from flexnet.cli.structure import matrix_text

    rotates = any(is_rotation(c) for c in result.coordinates)
    k_unit = "N/m; N and N m/rad with theta" if rotates else "N/m"
    c_unit = "m/N; rad/N and rad/(N m) with theta" if rotates else "m/N"
    lines = [f"{mech.name}: stage {result.stage} at the operating point (loads and holding forces constant)"]
    if result.stiffness is not None:
        lines.append(matrix_text("stiffness", result.stiffness, result.coordinates, k_unit))
    lines.append(matrix_text("compliance", result.compliance, result.coordinates, c_unit))
    lines.append("stiffness of each coordinate with the others free (1/compliance diagonal):")
    for i, (c, k) in enumerate(result.diagonal_stiffness.items()):
        lines.append(f"  {c:<10} {k:.6g} {result.unit(i, i)}" if math.isfinite(k) else f"  {c:<10} rigid")
    return "\n".join(lines)


# ------------------------------------------------------------- buckling
@command("buckling", "load factor at which the file's loads buckle the mechanism, its kind and mode")
def _buckling(parser):
    add_common(parser)
    parser.add_argument(
        "--max-factor", type=float, default=1000.0, metavar="F", help="largest load factor searched (1000)"
    )

    def run(args):
        from flexnet.analysis.buckling import buckling

        if not args.max_factor > 0:
            raise UsageError(f"--max-factor must be positive, got {args.max_factor:g}")
        mech = load_from_args(args)
        result = buckling(mech, max_factor=args.max_factor)
        for remark in result.notes:
            note(args, remark)
        data = {
            "load_factor": result.load_factor,
            "kind": result.kind,
            "mode": result.mode,
            "linear_estimate": result.linear_estimate,
            "load_work": result.load_work,
            "critical_loads": _critical_loads(mech, result.load_factor),
            "evaluations": result.evaluations,
            "notes": result.notes,
        }
        emit(args, data, lambda: _buckling_text(mech, result))

    return run


def _critical_loads(mech, factor: float | None) -> list[dict] | None:
    """Each load of the file at the critical factor: its force [N] (x, y) and moment [N m]."""
    if factor is None:
        return None
    out = []
    for ch in mech.data.loads:
        fx, fy, moment = (float(v) + 0.0 for v in ch.direction * factor)  # + 0.0: no -0.0
        out.append({"stage": ch.stage, "force_n": [fx, fy], "moment_n_m": moment})
    return out


def _buckling_text(mech, result) -> str:
    lines = [f"{mech.name}: buckling under the file's operating_point.loads (prescribed displacements held)"]
    if result.load_factor is None:
        lines.append("  no buckling found")
    else:
        lines.append(f"  load factor {result.load_factor:.6g} ({result.kind})")
        if result.mode:
            shape = ", ".join(f"{c} {v:+.3g}" for c, v in result.mode.items() if abs(v) > 1e-6)
            lines.append(f"  mode (largest entry 1; translations and rotations as they are): {shape}")
    if result.linear_estimate is not None:
        lines.append(f"  linearized estimate at the operating point: {result.linear_estimate:.6g}")
    return "\n".join(lines)
