"""Study commands: ``sweep``, ``veering``, ``tolerance``, ``design-asymmetry``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from flexnet.cli.common import UsageError, command, emit, note
from flexnet.cli.options import (
    BARE_IS_SI,
    Range,
    add_channel,
    add_common,
    add_points,
    add_samples,
    channel_set,
    check_given,
    load_from_args,
    parse_distribution,
    parse_range,
    parse_ranges,
    random_samples,
)

if TYPE_CHECKING:
    from flexnet import studies


# ------------------------------------------------------------- sweep
@command("sweep", "batched parameter sweep of a channel: CNMP zero counts and D over a grid or samples")
def _sweep(parser):
    add_common(parser)
    add_channel(parser)
    add_points(parser, "grid axis (repeatable; first axis first)", 1000)
    parser.add_argument(
        "--out",
        metavar="RESULT",
        help="save the result (.nc, .json or .csv); an interrupted sweep leaves a partial result there",
    )
    parser.add_argument(
        "--resume", action="store_true", help="finish the partial result in --out of an interrupted sweep"
    )
    parser.add_argument("--plot", metavar="PNG", help="CNMP map (2-D grid) or D along a 1-D grid")
    parser.add_argument(
        "--limit-peak",
        type=float,
        metavar="MS",
        help="also map the largest band [Hz] right-half-plane zeros allow with ||S||inf <= MS",
    )
    parser.add_argument(
        "--epsilon",
        type=float,
        default=0.5,
        metavar="E",
        help="with --limit-peak: |S| <= E on the band (0.5)",
    )
    parser.add_argument(
        "--limit-plot", metavar="PNG", help="with --limit-peak: map of the band limit (2-D grid)"
    )
    _add_backend(parser)

    return _run_sweep


def _add_backend(parser) -> None:
    """``--backend`` and ``--scheduler``: where the batched chunks run (sweep, tolerance)."""
    parser.add_argument("--backend", choices=["local", "dask"], default="local", help="where chunks run")
    parser.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address (with --backend dask)")


def _sweep_flags(args, grid, randoms) -> None:
    """Refuse flags that do not go together (exit 2, one message)."""
    if grid and randoms:
        raise UsageError("use either --grid or --random, not both")
    if not grid and not randoms:
        raise UsageError("give at least one --grid or --random")
    if args.samples < 1:
        raise UsageError(f"--samples must be at least 1, got {args.samples}")
    if args.out and not args.out.endswith((".nc", ".json", ".csv")):
        raise UsageError(f"--out must end in .nc, .json or .csv, got `{args.out}`")
    if args.plot and (randoms or len(grid) > 2):
        raise UsageError("--plot needs a grid of one or two parameters")
    if args.scheduler and args.backend != "dask":
        raise UsageError("--scheduler needs --backend dask")
    if args.resume and not args.out:
        raise UsageError("--resume needs --out RESULT (the file of the interrupted sweep)")


def _swept(args, mech, inputs, outputs, grid, randoms, options):
    """(result, CNMP map or None) of the sweep; an interruption is noted and re-raised."""
    from flexnet import studies
    from flexnet.studies.sweep import SweepInterrupted, sweep

    try:
        if grid:
            cmap = studies.cnmp_map(mech, inputs, outputs, {n: g.values for n, g in grid.items()}, **options)
            return cmap.result, cmap
        samples = random_samples(randoms, args.samples, args.seed)
        return sweep(mech, inputs, outputs, samples=samples, **options), None
    except SweepInterrupted as stop:
        where = f"partial result in {stop.saved}; finish it with --resume" if stop.saved else "nothing saved"
        note(args, f"interrupted after {stop.done} of {stop.total} points: {where}")
        raise


def _parameter_units(mech, names) -> dict[str, str]:
    """The SI unit of each parameter of ``names`` whose dimension the file fixes
    (``rad`` for one that prescribes a rotation, ``""`` for a dimensionless one)."""
    return {n: unit for n in names if (unit := mech.units.parameter(n)) is not None}


def _bracketed(units: dict[str, str], name: str) -> str:
    """`` [rad]``, `` [kg*m^2]`` or `` [-]`` after a parameter of known unit, else nothing."""
    return f" [{units[name] or '-'}]" if name in units else ""


def _sweep_figures(args, result, cmap, limit, units) -> None:
    if args.plot:
        _sweep_plot(cmap, args.plot, units)
    if args.limit_plot:
        from flexnet.viz.control_figures import band_limit_map_figure
        from flexnet.viz.figures import save

        band = result.data["band_limit_hz"]
        save(band_limit_map_figure(result.axes, band, *limit, units=units), args.limit_plot)


def _run_sweep(args) -> None:
    import numpy as np

    grid = parse_ranges(args.grid, "--grid")
    randoms = [parse_distribution(item) for item in args.random]
    _sweep_flags(args, grid, randoms)
    inputs, outputs = channel_set(args)
    _require_extras(args)
    limit = _limit_option(args, grid)
    mech = load_from_args(args)
    check_given(args, mech, [*grid.values(), *randoms], "--grid/--random")
    options = dict(
        backend=args.backend,
        scheduler=args.scheduler,
        progress=None if args.verbose else False,
        limit=limit,
        checkpoint=args.out,
        resume=args.resume,
    )
    result, cmap = _swept(args, mech, inputs, outputs, grid, randoms, options)
    for remark in result.notes:
        note(args, remark)
    if args.out:
        result.save(args.out)
    units = _parameter_units(mech, [*grid, *(r.name for r in randoms)])
    _sweep_figures(args, result, cmap, limit, units)
    data = result.to_json()
    data["cnmp_points"] = int(np.count_nonzero(result.data["cnmp"]))
    data["out"], data["plot"] = args.out, args.plot
    if units:  # SI units of the swept parameters ("" dimensionless)
        data["axis_units"] = units
    emit(args, data, lambda: _sweep_text(result, args, units))


def _limit_option(args, grid) -> tuple[float, float] | None:
    """(MS, ε) of --limit-peak/--epsilon, checked; None without --limit-peak."""
    from flexnet.cli import control

    if args.limit_plot and (args.limit_peak is None or len(grid) != 2):
        raise UsageError("--limit-plot needs --limit-peak and a grid of two parameters")
    if args.limit_peak is None:
        return None
    return control.check_peak(args.limit_peak, "--limit-peak"), control.check_epsilon(args.epsilon)


def _require_extras(args) -> None:
    """Missing optional packages end the command before any work (exit 2)."""
    from flexnet.errors import require

    if args.out and args.out.endswith(".nc"):
        require("xarray", "saving a sweep as .nc")
        require("h5netcdf", "saving a sweep as .nc")
    if args.backend == "dask":
        require("dask.distributed", "--backend dask")


def _sweep_plot(cmap, path, units) -> None:
    from flexnet.viz.figures import cnmp_line_figure, cnmp_map_figure, save

    figure = cnmp_map_figure if len(cmap.axes) == 2 else cnmp_line_figure
    save(figure(cmap, units=units), path)


def _sweep_text(result, args, units) -> str:
    import numpy as np

    cnmp = int(np.count_nonzero(result.data["cnmp"]))
    lines = [
        f"{result.mechanism}: {args.input} -> {args.output}, {result.points} points in {result.elapsed_s:.2f} s",
        f"points with CNMP zeros: {cnmp} ({100 * cnmp / result.points:.1f} %)",
    ]
    for name, values in result.axes.items():
        if name != "sample":
            lines.append(
                f"  {name}{_bracketed(units, name)}: {values[0]:g} .. {values[-1]:g} ({values.size} values)"
            )
    band = result.data.get("band_limit_hz")
    if band is not None:
        limited = np.isfinite(band)
        smallest = f", smallest band {np.nanmin(band):.4g} Hz" if limited.any() else ""
        lines.append(
            f"points whose band right-half-plane zeros limit (||S||inf <= {args.limit_peak:g}): "
            f"{int(limited.sum())}{smallest}"
        )
    if args.out:
        lines.append(f"wrote {args.out}")
    if args.plot:
        lines.append(f"wrote {args.plot}")
    return "\n".join(lines)


# ------------------------------------------------------------- veering
def _parse_modes(text: str) -> tuple[int, int]:
    parts = text.split(",")
    try:
        pair = tuple(int(p) for p in parts)
    except ValueError:
        pair = ()
    if len(pair) != 2 or pair[0] == pair[1] or min(pair) < 1:
        raise UsageError(f"--modes expects two different mode numbers I,J (1-based), got `{text}`")
    return pair  # type: ignore[return-value]


@command(
    "veering", "eigenvalue loci of a mode pair along a parameter path (MAC tracking): veering or crossing"
)
def _veering(parser):
    add_common(parser)
    parser.add_argument(
        "--path", required=True, metavar="NAME=START:STOP:N", help=f"the parameter path; {BARE_IS_SI}"
    )
    parser.add_argument("--modes", default="3,4", metavar="I,J", help="1-based mode pair (default 3,4)")
    parser.add_argument("--plot", metavar="PNG", help="write the loci and shape components")

    def run(args):
        from flexnet import studies

        path = parse_range(args.path, "--path")
        name, values = path.name, path.values
        pair = _parse_modes(args.modes)
        if values.size < 3:
            raise UsageError("--path needs N >= 3 values")
        mech = load_from_args(args)
        check_given(args, mech, [path], "--path")
        if max(pair) > mech.dof:
            raise UsageError(f"--modes: {mech.name} has {mech.dof} modes, got `{args.modes}`")
        v = studies.veering(mech, name, values, pair)
        for remark in v.notes:
            note(args, remark)
        unit = mech.units.parameter(name)
        if args.plot:
            from flexnet.viz.figures import save, veering_figure

            save(veering_figure(v, unit=unit), args.plot)
        data = {
            "parameter": v.parameter,
            "values": v.values,
            "modes": list(v.modes),
            "frequencies_hz": v.frequencies_hz[:, [m - 1 for m in v.modes]],
            "sorted_frequencies_hz": v.sorted_frequencies_hz[:, [m - 1 for m in v.modes]],
            "sorted_index": v.sorted_index[:, [m - 1 for m in v.modes]] + 1,
            "gap_hz": v.gap_hz,
            "independent": v.independent,
            "components": v.components.transpose(2, 0, 1),
            "kind": v.kind,
            "swapped": v.swapped,
            "minimum": {
                "parameter": v.minimum_parameter,
                "gap_hz": v.minimum_gap_hz,
                "frequency_hz": v.minimum_frequency_hz,
                "xatol": v.xatol,
            },
            "plot": args.plot,
            "notes": v.notes,
            "units": _veering_units(v, unit),
        }
        emit(args, data, lambda: _veering_text(v, unit))

    return run


def _veering_units(v, unit: str | None) -> dict:
    """The ``units`` of ``flexnet veering --json``: the path's unit when it prescribes a
    rotation, each coordinate's when rotations are among them."""
    from flexnet.model.quantities import coordinate_unit, is_rotation

    units = {
        "frequencies_hz": "Hz, one row per path value, columns follow the tracked modes",
        "sorted_index": "1-based sorted position of each tracked mode",
        "components": "unit-norm shapes: [mode][path value][independent coordinate]",
    }
    if unit is not None:
        units["values"] = unit
    if any(map(is_rotation, v.independent)):
        units["components"] += " (entries in m and rad as they are, by coordinate in `coordinate_units`)"
        units["coordinate_units"] = {c: coordinate_unit(c) for c in v.independent}
    return units


def _veering_text(v, unit: str | None = None) -> str:
    i, j = v.modes
    named = v.parameter if unit is None else f"{v.parameter} [{unit}]"
    return "\n".join(
        [
            f"modes {i} and {j} along {named} = {v.values[0]:g} .. {v.values[-1]:g} ({v.values.size} values)",
            f"{v.kind}: closest approach at {named} = {v.minimum_parameter:.6g} (±{v.xatol:g}), "
            f"{v.minimum_frequency_hz:.3f} Hz, gap {v.minimum_gap_hz:.4g} Hz",
            f"tracked modes swap sorted order: {'yes' if v.swapped else 'no'}",
        ]
    )


# ------------------------------------------------------------- tolerance
def _add_tolerance(parser, samples_default: int, grid: bool = False) -> None:
    """The tolerance flags; with ``grid`` ``--operating`` may be given twice."""
    add_channel(parser)
    twice = " (twice: P(CNMP) over the grid of both, first flag first)" if grid else ""
    parser.add_argument(
        "--operating",
        required=True,
        action="append" if grid else "store",
        metavar="NAME=START:STOP:N",
        help=f"operating-point parameter and its range{twice}; {BARE_IS_SI}",
    )
    parser.add_argument(
        "--mass-sigma",
        type=float,
        required=True,
        metavar="S",
        help="relative standard deviation of every stage mass (e.g. 0.02)",
    )
    parser.add_argument(
        "--stiffness-sigma",
        type=float,
        default=0.0,
        metavar="S",
        help="relative standard deviation of every parallelogram stiffness "
        "(default 0; solves the operating point per sample)",
    )
    parser.add_argument(
        "--distribution",
        choices=["normal", "uniform"],
        default="normal",
        help="deviation distribution (uniform spans ±√3 S: same standard deviation)",
    )
    parser.add_argument("--confidence", type=float, default=0.95, help="level of the Wilson interval")
    add_samples(parser, samples_default)


def _tolerance_options(args):
    """The tolerance flags as :class:`flexnet.studies.ToleranceOptions`."""
    from flexnet import studies

    return studies.ToleranceOptions(
        mass_sigma=args.mass_sigma,
        stiffness_sigma=args.stiffness_sigma,
        distribution=args.distribution,
        samples=args.samples,
        seed=args.seed,
        confidence=args.confidence,
    )


def _check_sampling(args) -> None:
    """The tolerance and sampling flags, checked (exit 2, one message)."""
    if args.mass_sigma < 0 or args.stiffness_sigma < 0:
        raise UsageError("--mass-sigma and --stiffness-sigma must be non-negative")
    if not 0 < args.confidence < 1:
        raise UsageError(f"--confidence must be between 0 and 1, got {args.confidence}")
    if args.samples < 1:
        raise UsageError(f"--samples must be at least 1, got {args.samples}")


def _check_tolerance(args) -> Range:
    operating = parse_range(args.operating, "--operating")
    _check_sampling(args)
    return operating


def _tolerance_ranges(args) -> list[Range]:
    """The one or two ``--operating`` ranges of ``flexnet tolerance``, in the order given."""
    if len(args.operating) > 2:
        raise UsageError(
            f"--operating: give it once, or twice for a grid of two parameters; got it {len(args.operating)} times"
        )
    ranges = list(parse_ranges(args.operating, "--operating").values())
    _check_sampling(args)
    if args.scheduler and args.backend != "dask":
        raise UsageError("--scheduler needs --backend dask")
    if args.stiffness_sigma and args.backend == "dask":
        raise UsageError(
            "--backend dask batches mass deviations only; --stiffness-sigma is solved per sample in-process"
        )
    return ranges


def _check_operating_point(mech, ranges: list[Range]) -> None:
    """Every ``--operating`` parameter of a grid moves only the operating point."""
    from flexnet.studies.sweep import operating_only_parameters

    allowed = operating_only_parameters(mech)
    for r in ranges:
        if r.name not in allowed:
            raise UsageError(
                f"--operating: `{r.name}` is not an operating-point parameter of {mech.name} "
                f"(parameters only its operating_point section uses: {', '.join(sorted(allowed)) or 'none'})"
            )


def tolerance_record(t: studies.Tolerance, unit: str | None = None) -> dict:
    """The JSON of ``flexnet tolerance``; ``units`` only for an operating parameter of
    known ``unit`` (one that prescribes a rotation: rad)."""
    units = {} if unit is None else {"units": {"operating_values": unit}}
    return {
        "operating_param": t.operating_param,
        "operating_values": t.operating_values,
        **_sampled_record(t),
        **units,
    }


def _sampled_record(t) -> dict:
    """The keys a one-parameter and a grid tolerance result share."""
    return {
        "probability": t.probability,
        "lower": t.lower,
        "upper": t.upper,
        "counts": t.counts,
        "samples": t.samples,
        "confidence": t.confidence,
        "mass_sigma": t.mass_sigma,
        "stiffness_sigma": t.stiffness_sigma,
        "distribution": t.distribution,
        "seed": t.seed,
        "elapsed_s": t.elapsed_s,
        "notes": t.notes,
    }


def tolerance_grid_record(t: studies.ToleranceGrid, units: list[str | None]) -> dict:
    """The JSON of ``flexnet tolerance`` with two ``--operating``: ``probability``,
    ``lower``, ``upper`` and ``counts`` nested in the order of ``operating_params``
    (outer = first); ``units`` when the unit of any parameter is known (None: not)."""
    known = {"units": {"operating_values": units}} if any(u is not None for u in units) else {}
    return {
        "operating_params": t.operating_params,
        "operating_values": t.operating_values,
        **_sampled_record(t),
        **known,
    }


def _sigma_label(args) -> str:
    return f"σ_m = {100 * args.mass_sigma:g} %" + (
        f", σ_k = {100 * args.stiffness_sigma:g} %" if args.stiffness_sigma else ""
    )


@command(
    "tolerance",
    "P(CNMP) versus one operating-point parameter, or over a grid of two, under random mass/stiffness deviations",
)
def _tolerance(parser):
    add_common(parser)
    _add_tolerance(parser, 2000, grid=True)
    _add_backend(parser)
    parser.add_argument(
        "--plot",
        metavar="PNG",
        help="write P(CNMP) with its confidence band (one --operating) or its map (two)",
    )
    return _run_tolerance


def _run_tolerance(args) -> None:
    from flexnet import studies

    ranges = _tolerance_ranges(args)
    if args.backend == "dask":
        from flexnet.errors import require

        require("dask.distributed", "--backend dask")
    mech = load_from_args(args)
    check_given(args, mech, ranges, "--operating")
    units = [mech.units.parameter(r.name) for r in ranges]
    if len(ranges) == 1 and args.backend == "local":  # today's study, point by point
        (r,) = ranges
        t = studies.tolerance(mech, args.input, args.output, r.name, r.values, _tolerance_options(args))
        return _emit_tolerance_line(args, t, units[0])
    _check_operating_point(mech, ranges)
    grid = studies.tolerance_grid(
        mech,
        args.input,
        args.output,
        {r.name: r.values for r in ranges},
        _tolerance_options(args),
        backend=args.backend,
        scheduler=args.scheduler,
        progress=None if getattr(args, "verbose", False) else False,
    )
    if len(ranges) == 1:
        return _emit_tolerance_line(args, grid.line(), units[0])
    if args.plot:
        from flexnet.viz.figures import save, tolerance_map_figure

        named = dict(zip((r.name for r in ranges), units))
        title = f"{mech.name}: P(CNMP) of {args.input} → {args.output}, {_sigma_label(args)}"
        save(tolerance_map_figure([("", grid)], title=title, units=named), args.plot)
    record = {**tolerance_grid_record(grid, units), "plot": args.plot}
    emit(args, record, lambda: _tolerance_grid_text(grid, units))


def _emit_tolerance_line(args, t, unit: str | None) -> None:
    if args.plot:
        from flexnet.viz.figures import save, tolerance_figure

        save(tolerance_figure([(_sigma_label(args), t)], unit=unit), args.plot)
    emit(args, {**tolerance_record(t, unit), "plot": args.plot}, lambda: _tolerance_text(t, unit))


def _tolerance_text(t, unit: str | None = None) -> str:
    named = t.operating_param if unit is None else f"{t.operating_param} [{unit}]"
    lines = [
        f"P(CNMP) with {100 * t.confidence:.0f} % Wilson interval, {t.samples} samples per point",
        f"{named:>12}  {'P':>8}  {'lower':>8}  {'upper':>8}",
    ]
    for x, p, lo, hi in zip(t.operating_values, t.probability, t.lower, t.upper):
        lines.append(f"{x:>12.6g}  {p:>8.4f}  {lo:>8.4f}  {hi:>8.4f}")
    return "\n".join(lines)


def _tolerance_grid_text(t, units: list[str | None]) -> str:
    """P(CNMP) [%] as a table: one row per value of the first parameter, one column per
    value of the second, and where it is largest with its interval."""
    import numpy as np

    (a, b), (x, y) = t.operating_params, t.operating_values
    named = [n if u is None else f"{n} [{u or '-'}]" for n, u in zip((a, b), units)]
    k = np.unravel_index(int(np.argmax(t.probability)), t.shape)
    width = max(8, *(len(f"{v:.6g}") + 1 for v in y))
    lines = [
        f"P(CNMP) [%], {t.samples} samples per point; rows {named[0]}, columns {named[1]}",
        f"{'':>10}" + "".join(f"{v:>{width}.6g}" for v in y),
    ]
    for v, row in zip(x, t.probability):
        lines.append(f"{v:>10.6g}" + "".join(f"{100 * p:>{width}.2f}" for p in row))
    lines.append(
        f"largest P(CNMP) = {t.probability[k]:.4f} ({100 * t.confidence:.0f} % Wilson interval "
        f"{t.lower[k]:.4f}–{t.upper[k]:.4f}) at {a} = {x[k[0]]:g}, {b} = {y[k[1]]:g}"
    )
    return "\n".join(lines)


# ------------------------------------------------------------- design
@command(
    "design-asymmetry",
    "intentional mass offset keeping P(CNMP) below a target over an operating range",
)
def _design(parser):
    add_common(parser)
    _add_tolerance(parser, 1000)
    parser.add_argument(
        "--offset",
        action="append",
        default=[],
        required=True,
        metavar="NAME=START:STOP:N",
        help="offset parameter and candidate values (repeatable), e.g. dm23=-0.2:0:41; "
        "START and STOP may carry units, bare numbers are SI",
    )
    parser.add_argument(
        "--target", type=float, default=0.01, help="largest acceptable P(CNMP) (default 0.01)"
    )

    def run(args):
        from flexnet import studies

        operating = _check_tolerance(args)
        name, values = operating.name, operating.values
        given = parse_ranges(args.offset, "--offset")
        offsets = {k: g.values for k, g in given.items()}
        if not 0 < args.target < 1:
            raise UsageError(f"--target must be between 0 and 1, got {args.target}")
        mech = load_from_args(args)
        check_given(args, mech, [operating, *given.values()], "--operating/--offset")
        options = _tolerance_options(args)
        d = studies.design_asymmetry(
            mech, args.input, args.output, offsets, name, values, options, args.target
        )
        for remark in d.notes:
            note(args, remark)
        data = {
            "offsets": d.offsets,
            "worst_upper": d.worst_upper,
            "feasible": d.feasible,
            "target": d.target,
            "chosen": d.chosen,
            "boundary": d.boundary,
            "margin": d.margin,
            "check": tolerance_record(d.check, mech.units.parameter(name)) if d.check else None,
            "elapsed_s": d.elapsed_s,
            "notes": d.notes,
        }
        emit(args, data, lambda: _design_text(d, mech.units.parameter(name)))

    return run


def _design_text(d, unit: str | None = None) -> str:
    import numpy as np

    if d.chosen is None:
        return f"no candidate keeps P(CNMP) below {d.target:g}: widen the --offset range"
    chosen = ", ".join(f"{k} = {v:.6g}" for k, v in d.chosen.items())
    lines = [f"chosen offset: {chosen}  (P(CNMP) < {d.target:g} over the operating range)"]
    if d.boundary:
        lines.append("feasibility boundary: " + ", ".join(f"{k} = {v:.6g}" for k, v in d.boundary.items()))
    if d.margin is not None:
        lines.append(f"margin to the boundary: {d.margin:.4g}")
    worst = int(np.argmax(d.check.upper))
    lines.append(
        f"check (fresh seed): worst P(CNMP) = {d.check.probability[worst]:.4f}, "
        f"{100 * d.check.confidence:.0f} % upper bound {d.check.upper[worst]:.4f} "
        f"at {d.check.operating_param} = {d.check.operating_values[worst]:g}{f' {unit}' if unit else ''}"
        + (" (every point alike: no sample with CNMP zeros)" if not np.any(d.check.counts) else "")
    )
    return "\n".join(lines)
