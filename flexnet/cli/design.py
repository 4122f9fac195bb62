"""Design commands: ``sensitivity`` (exact derivatives of a channel's frequencies,
zeros, D and band with respect to file parameters), ``identify`` (parameters and
damping fitted to measured responses, or mass deviations found from observed
phase drops), ``optimize`` (gradient-based design)."""

from __future__ import annotations

import re

from flexnet.cli.common import UsageError, command, emit
from flexnet.cli.options import add_channel, add_common, load_from_args

__all__ = ["parameter_list", "sensitivity_record"]


def parameter_list(text: str, flag: str, mech) -> list[str]:
    """``p1,p2,…`` → names, each a parameter of ``mech``'s file, none twice."""
    names = [n.strip() for n in text.split(",")]
    if not text.strip() or any(not n for n in names):
        raise UsageError(f"{flag} expects comma-separated parameter names, got `{text}`")
    unknown = [n for n in names if n not in mech.parameters]
    if unknown:
        raise UsageError(
            f"{flag}: no parameter {', '.join(f'`{n}`' for n in unknown)} "
            f"(the file's parameters: {', '.join(mech.parameters)})"
        )
    if len(set(names)) != len(names):
        raise UsageError(f"{flag} names a parameter twice: `{text}`")
    return names


def _one_channel(args, command: str) -> None:
    """--input and --output name one channel (not a MIMO set)."""
    for flag, name in (("--input", args.input), ("--output", args.output)):
        if "," in name:
            raise UsageError(f"{flag}: {command} takes one channel, got `{name}`")


def _pairs(values) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def sensitivity_record(s, units) -> dict:
    """The JSON of ``flexnet sensitivity``: derivatives under the quantities' names
    (rows: modes or zeros; columns: ``parameters``), the values they are taken at
    under ``at``."""
    per = {p: units.parameter(p) for p in s.parameters}
    return {
        "input": s.input,
        "output": s.output,
        "parameters": s.parameters,
        "values": dict(zip(s.parameters, s.values)),
        "frequencies_hz": s.d_frequencies_hz.tolist(),
        "zeros_hz": [_pairs(row) for row in s.d_zeros_hz],
        "discriminant": None if s.d_discriminant is None else s.d_discriminant.tolist(),
        "band_hz": None if s.d_band_hz is None else s.d_band_hz.tolist(),
        "residues": None if s.d_residues is None else s.d_residues.tolist(),
        "at": {
            "frequencies_hz": s.frequencies_hz.tolist(),
            "zeros_hz": _pairs(s.zeros_hz),
            "discriminant": s.discriminant,
            "band_hz": s.band_hz,
            "peak": s.peak,
            "epsilon": s.epsilon,
            "residues": s.residues.tolist(),
        },
        "repeated_modes": s.repeated,
        "notes": s.notes,
        "units": {
            "parameters": per,
            "frequencies_hz": "Hz per unit of the parameter",
            "zeros_hz": "Hz per unit of the parameter, [re, im]",
            "discriminant": "scaled D (dimensionless) per unit of the parameter",
            "band_hz": "Hz per unit of the parameter",
            "residues": "m/(N s^2) per unit of the parameter (channel units for rotations)",
        },
    }


def _unit(units, p: str) -> str:
    u = units.parameter(p)
    return "1" if not u else u


def _sensitivity_text(name: str, s, units) -> str:
    heads = [f"d/d{p} [per {_unit(units, p)}]" for p in s.parameters]
    width = max(16, *(len(h) + 2 for h in heads))
    values = "  ".join(
        f"{p} = {v:.6g} {units.parameter(p) or ''}".rstrip() for p, v in zip(s.parameters, s.values)
    )
    lines = [f"{name}: sensitivities of {s.input} -> {s.output} at {values}", ""]
    lines.append("mode  f [Hz]        " + "".join(h.rjust(width) for h in heads))
    for i, (f, row) in enumerate(zip(s.frequencies_hz, s.d_frequencies_hz), 1):
        lines.append(f"{i:>4}  {f:<12.6g}  " + "".join(f"{x:>{width}.6g}" for x in row))
    upper = [k for k, z in enumerate(s.zeros_hz) if z.imag >= 0]
    if upper:
        lines += ["", "zero s/2pi [Hz]         " + "".join(h.rjust(width + 4) for h in heads)]
        for k in upper:
            z = s.zeros_hz[k]
            cells = "".join(f"{x.real:.4g}{x.imag:+.4g}j".rjust(width + 4) for x in s.d_zeros_hz[k])
            lines.append(f"{z.real:.5g}{z.imag:+.7g}j".ljust(24) + cells)
    if s.d_discriminant is not None:
        lines += [
            "",
            f"D = {s.discriminant:.6g}: "
            + ", ".join(f"dD/d{p} = {x:.6g}" for p, x in zip(s.parameters, s.d_discriminant)),
        ]
    if s.d_band_hz is not None:
        lines.append(
            f"band {s.band_hz:.6g} Hz (peak {s.peak:g}, epsilon {s.epsilon:g}): "
            + ", ".join(f"df1/d{p} = {x:.6g}" for p, x in zip(s.parameters, s.d_band_hz))
        )
    lines += [f"note: {n}" for n in s.notes]
    return "\n".join(lines)


@command("sensitivity", "exact derivatives of frequencies, zeros, D and band with respect to parameters")
def _sensitivity(parser):
    add_common(parser)
    add_channel(parser)
    parser.add_argument(
        "--wrt", required=True, metavar="P1,P2", help="file parameters to differentiate with respect to"
    )
    parser.add_argument(
        "--peak", type=float, metavar="MS", help="also the Freudenberg-Looze band this peak ||S||inf allows"
    )
    parser.add_argument(
        "--epsilon", type=float, default=0.5, metavar="E", help="|S| <= E on the band (default 0.5)"
    )

    def run(args):
        from flexnet.analysis.sensitivity import channel_sensitivity
        from flexnet.cli.control import check_epsilon, check_peak

        check_epsilon(args.epsilon)
        if args.peak is not None:
            check_peak(args.peak, "--peak")
        _one_channel(args, "sensitivity")
        mech = load_from_args(args)
        wrt = parameter_list(args.wrt, "--wrt", mech)
        s = channel_sensitivity(mech, args.input, args.output, wrt, args.peak, args.epsilon)
        emit(args, sensitivity_record(s, mech.units), lambda: _sensitivity_text(mech.name, s, mech.units))

    return run


# ------------------------------------------------------------- identify
def fit_list(text: str, flag: str, mech) -> tuple[list[str], list]:
    """``p1,p2=LO:HI,…`` → names and the :class:`~flexnet.cli.options.Range` of those
    with a search box (LO and HI bare [SI] or with units)."""
    import numpy as np

    from flexnet.cli.options import Range, _pair

    names, boxes = [], []
    for item in text.split(","):
        name, sep, box = item.partition("=")
        name = name.strip()
        if sep:
            parts = box.split(":")
            if len(parts) != 2:
                raise UsageError(f"{flag} expects NAME or NAME=LO:HI, got `{item}`")
            lo, hi, dimension = _pair(parts[0], parts[1], flag, item)
            if not lo < hi:
                raise UsageError(f"{flag}: LO must be below HI in `{item}`")
            boxes.append(Range(name, np.array([lo, hi]), dimension, f"{flag} {item.strip()}"))
        names.append(name)
    parameter_list(",".join(names), flag, mech)
    return names, boxes


def _measurement_spec(text: str) -> tuple[str, dict]:
    """``data.csv@NAME=VALUE@…`` → the path and its operating-point overrides."""
    from flexnet.cli.options import parse_assignments

    path, *points = text.split("@")
    if not path.strip():
        raise UsageError(f"--frf expects FILE.csv or FILE.csv@NAME=VALUE, got `{text}`")
    return path.strip(), parse_assignments(points, "--frf")


def _measurements(args, mech) -> list:
    from flexnet.format.frf import read_frf
    from flexnet.studies.identify import Measurement

    unit = mech.units.channel(args.input, args.output)
    out = []
    for item in args.frf:
        path, operating = _measurement_spec(item)
        unknown = [n for n in operating if n not in mech.parameters]
        if unknown:
            raise UsageError(f"--frf {item}: no parameter `{unknown[0]}` in {mech.data.file}")
        data = read_frf(path)
        if data.unit != unit:
            raise UsageError(
                f"--frf {path}: the data are in {data.unit}, the channel {args.input} -> {args.output} in {unit}"
            )
        label = path + "".join(f" @ {k}={v}" for k, v in operating.items())
        out.append(Measurement(data.frequency_hz, data.response, operating, label))
    return out


def identify_record(result, units) -> dict:
    """The JSON of ``flexnet identify`` (``--frf``)."""
    return {
        "parameters": result.parameters,
        "start": result.start,
        "std": result.std,
        "correlation": {"names": result.names, "matrix": result.correlation.tolist()},
        "damping": {"model": "modal", "ratios": result.damping, "std": result.damping_std},
        "residual_rms": result.residual_rms,
        "rank": result.rank,
        "unknowns": len(result.names),
        "condition": result.condition,
        "determined": result.determined,
        "converged": result.converged,
        "message": result.message,
        "evaluations": result.evaluations,
        "measurements": [m.label for m in result.measurements],
        "notes": result.notes,
        "units": {
            "parameters": {p: units.parameter(p) for p in result.parameters},
            "residual_rms": "-",
            "damping": "-",
        },
    }


def _identify_text(name: str, result, units) -> str:
    lines = [
        f"{name}: fitted to {len(result.measurements)} measurement(s), RMS misfit {result.residual_rms:.3g}",
        "",
    ]
    lines.append(f"{'parameter':<14}{'start':>14}{'fitted':>14}{'std':>12}  determined")
    for p, v in result.parameters.items():
        unit = units.parameter(p) or ""
        lines.append(
            f"{p:<14}{result.start[p]:>14.6g}{v:>14.6g}{result.std[p]:>12.3g}  {'yes' if result.determined[p] else 'NO'}  {unit}"
        )
    for zname, z, s in zip(result.names[len(result.parameters) :], result.damping, result.damping_std):
        lines.append(
            f"{zname:<14}{'':>14}{z:>14.6g}{s:>12.3g}  {'yes' if result.determined[zname] else 'NO'}"
        )
    lines += ["", f"rank {result.rank} of {len(result.names)}, condition {result.condition:.3g}"]
    lines.append("correlation: " + ", ".join(
        f"{a}/{b} {result.correlation[i, j]:+.3f}"
        for i, a in enumerate(result.names) for j, b in enumerate(result.names) if j > i
    ))  # fmt: skip
    if not result.converged:
        lines.append(f"note: the fit stopped before converging: {result.message}")
    lines += [f"note: {n}" for n in result.notes]
    return "\n".join(lines)


def _identify_plot(result, path: str, unit: str) -> None:
    from flexnet.viz.figures import save
    from flexnet.viz.identify_figures import FitCurve, fit_figure

    curves = [
        FitCurve(m.label, m.frequency_hz, m.response, g, unit)
        for m, g in zip(result.measurements, result.fitted)
    ]
    save(fit_figure(curves, title="measured and fitted"), path)


@command("identify", "fit file parameters and modal damping to measured frequency responses")
def _identify(parser):
    add_common(parser)
    add_channel(parser)
    parser.add_argument(
        "--frf", action="append", default=[], metavar="DATA.csv[@NAME=VALUE]",
        help="measured response (columns frequency_hz and real,imag or magnitude,phase_deg; m/N unless "
        "the header says, e.g. real [um/N]); @NAME=VALUE: the operating point it was taken at (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--fit", required=True, metavar="P1,P2=LO:HI",
        help="parameters to fit; with LO:HI for every one, the misfit is screened over the box first",
    )  # fmt: skip
    parser.add_argument(
        "--damping", choices=["one", "per-mode"], default="one", help="one modal ratio, or one per mode"
    )
    parser.add_argument(
        "--starts", type=int, default=64, metavar="N", help="screened starts in the box (default 64)"
    )
    parser.add_argument("--plot", metavar="PNG", help="measured against fitted Bode plot and residual")
    parser.add_argument(
        "--phase-drops", metavar="NAME=VALUE:DEG,…",
        help="instead of --frf: observed phase drops at operating points (Ymso=0:0,Ymso=0.0316:360); "
        "finds the smallest deviations of the --fit mass parameters that reproduce them",
    )  # fmt: skip
    parser.add_argument(
        "--rays", type=int, default=400, metavar="N", help="--phase-drops: random rays searched"
    )
    parser.add_argument(
        "--max-deviation",
        type=float,
        default=0.3,
        metavar="D",
        help="--phase-drops: largest |deviation| searched",
    )
    parser.add_argument("--seed", type=int, default=0, help="--phase-drops: seed of the rays")

    def run(args):
        from flexnet.cli.options import check_given
        from flexnet.studies.identify import identify

        _one_channel(args, "identify")
        if bool(args.frf) == bool(args.phase_drops):
            raise UsageError("identify needs either --frf DATA.csv (repeatable) or --phase-drops")
        if args.starts < 0:
            raise UsageError(f"--starts must be non-negative, got {args.starts}")
        mech = load_from_args(args)
        names, boxes = fit_list(args.fit, "--fit", mech)
        check_given(args, mech, boxes, "--fit")
        if args.phase_drops:
            return _run_phase_drops(args, mech, names)
        bounds = {b.name: (float(b.values[0]), float(b.values[1])) for b in boxes}
        result = identify(
            mech, args.input, args.output, names, _measurements(args, mech),
            per_mode_damping=args.damping == "per-mode", bounds=bounds, starts=args.starts,
        )  # fmt: skip
        if args.plot:
            _identify_plot(result, args.plot, mech.units.channel(args.input, args.output))
        emit(args, identify_record(result, mech.units), lambda: _identify_text(mech.name, result, mech.units))

    return run


def parse_observations(text: str, flag: str) -> list:
    """``NAME=VALUE:DROP,…`` → :class:`~flexnet.studies.phase_drops.Observation` (VALUE
    bare [SI] or with units, DROP in degrees)."""
    from flexnet.cli.options import flag_number
    from flexnet.studies.phase_drops import Observation

    out = []
    for item in text.split(","):
        name, sep, rest = item.partition("=")
        value, colon, drop = rest.rpartition(":")
        if not sep or not colon or not name.strip() or not value.strip():
            raise UsageError(f"{flag} expects NAME=VALUE:DROP_DEG,…, got `{item}`")
        number, dimension = flag_number(value.strip(), flag, item)
        try:
            degrees = float(drop)
        except ValueError:
            raise UsageError(
                f"{flag}: the drop must be a number of degrees, got `{drop}` in `{item}`"
            ) from None
        if degrees < 0 or abs(degrees / 180 - round(degrees / 180)) > 1e-9:
            raise UsageError(
                f"{flag}: a phase drop is a non-negative multiple of 180 deg, got `{drop}` in `{item}`"
            )
        given = value.strip() if dimension is not None else number
        out.append(Observation({name.strip(): given}, degrees))
    return out


def phase_drop_record(result) -> dict:
    """The JSON of ``flexnet identify --phase-drops``."""

    def pattern(p):
        return {"deviations": p.deviations, "norm": p.norm, "drops_deg": p.drops_deg}

    return {
        "parameters": result.parameters,
        "observations": [{"operating": o.operating, "drop_deg": o.drop_deg} for o in result.observations],
        "best": pattern(result.best) if result.best else None,
        "patterns": [pattern(p) for p in result.patterns],
        "distinct_patterns": len(result.patterns),
        "rays": result.rays,
        "reproducing_rays": result.reproducing_rays,
        "max_deviation": result.max_deviation,
        "notes": result.notes,
        "units": {
            "deviations": "fraction of each parameter's value (the parameter itself where it is 0)",
            "drops_deg": "deg",
        },
    }


def _phase_drop_text(name: str, result) -> str:
    obs = ", ".join(
        f"{next(iter(o.operating.items()))[0]}={next(iter(o.operating.values()))}: {o.drop_deg:g} deg"
        for o in result.observations
    )
    lines = [f"{name}: smallest deviations reproducing {obs}", ""]
    if not result.patterns:
        return "\n".join(lines + [f"note: {n}" for n in result.notes])
    lines.append("pattern  |d| [%]  " + "".join(f"{p:>8}" for p in result.parameters))
    for k, p in enumerate(result.patterns, 1):
        lines.append(
            f"{k:>7}  {100 * p.norm:>6.2f}   " + "".join(f"{100 * v:>8.2f}" for v in p.deviations.values())
        )
    lines += [
        "",
        f"{len(result.patterns)} distinct local minima; {result.reproducing_rays} of {result.rays} random rays "
        f"meet a reproducing pattern within |d| <= {100 * result.max_deviation:g} %",
        "deviations in % of each parameter's value (of 1 where the file's value is 0)",
    ]
    return "\n".join(lines + [f"note: {n}" for n in result.notes])


def _run_phase_drops(args, mech, names: list[str]) -> None:
    from flexnet.studies.phase_drops import explain_phase_drops

    if args.rays < 1:
        raise UsageError(f"--rays must be at least 1, got {args.rays}")
    if not args.max_deviation > 0:
        raise UsageError(f"--max-deviation must be positive, got {args.max_deviation:g}")
    observations = parse_observations(args.phase_drops, "--phase-drops")
    for obs in observations:
        parameter_list(",".join(obs.operating), "--phase-drops", mech)
    result = explain_phase_drops(
        mech, args.input, args.output, names, observations,
        rays=args.rays, max_deviation=args.max_deviation, seed=args.seed,
    )  # fmt: skip
    emit(args, phase_drop_record(result), lambda: _phase_drop_text(mech.name, result))


# ------------------------------------------------------------- optimize
_GOAL = re.compile(r"^\s*([a-z-]+(?::[0-9.eE+-]+)?)\s*(<=|>=)\s*(\S+)\s*$")


def parse_goal(text: str, flag: str):
    """``QUANTITY<=BOUND`` or ``>=`` → :class:`~flexnet.studies.optimize.Goal` (BOUND
    bare [SI] or with units: ``stress<=200MPa``, ``frequency:1>=20Hz``)."""
    from flexnet.cli.options import flag_number
    from flexnet.studies.optimize import Goal

    match = _GOAL.match(text)
    if match is None:
        raise UsageError(
            f"{flag} expects QUANTITY<=BOUND or QUANTITY>=BOUND (e.g. p-cnmp<=0.01), got `{text}`"
        )
    bound, _ = flag_number(match.group(3), flag, text)
    return Goal(match.group(1), match.group(2), bound)


def optimize_record(design, units) -> dict:
    """The JSON of ``flexnet optimize``."""
    return {
        "variables": design.variables,
        "start": design.start,
        "objective": {"name": design.objective, "sense": design.sense, "value": design.objective_value},
        "constraints": design.constraints,
        "feasible": design.feasible,
        "message": design.message,
        "steps": design.steps,
        "starts": design.starts,
        "effective_samples": design.effective_samples,
        "check": design.check,
        "notes": design.notes,
        "units": {"variables": {p: units.parameter(p) for p in design.variables}},
    }


def _settled_text(settled: dict, objective: str) -> list[str]:
    lines = [
        "",
        "settle rounds (fixed-sample problems; a round's mean is kept where its check meets the bound):",
    ]
    for k, r in enumerate(settled["rounds"], 1):
        values = [d["check"]["worst"] for d in r["optima"]]
        lines.append(
            f"  round {k}: {len(r['optima'])} optima, their checks' worst P(CNMP) {min(values):.4g}-{max(values):.4g}; "
            f"mean {objective} = {r['objective_value']:.6g}, check {r['check']['worst']:.4g} "
            f"(upper {r['check']['worst_upper']:.4g}): {'kept' if r['kept'] else 'not kept'}"
        )
    lines.append(f"  settled: {objective} = {settled['objective_value']:.6g}")
    lines += [f"    {p:<14} {v:>12.6g}" for p, v in settled["variables"].items()]
    return lines


def _optimize_text(name: str, design, units, settled: dict | None = None) -> str:
    state = "feasible" if design.feasible else "NOT feasible"
    lines = [f"{name}: {design.sense} {design.objective} = {design.objective_value:.6g} ({state})", ""]
    for p, v in design.variables.items():
        lines.append(f"  {p:<14} {v:>12.6g}  (start {design.start[p]:.6g}) {units.parameter(p) or ''}")
    lines.append("")
    for c in design.constraints:
        worst = max(c["values"]) if c["sense"] == "<=" else min(c["values"])
        lines.append(
            f"  {c['quantity']} {c['sense']} {c['bound']:g}: {'met' if c['met'] else 'NOT met'} (worst {worst:.4g})"
        )
    if design.check is not None:
        bound = min(c["bound"] for c in design.constraints if c["quantity"] == "p-cnmp")
        verdict = "meets" if design.check["worst_upper"] <= bound else "does NOT meet"
        lines.append(
            f"  check: plain Monte Carlo, {design.check['samples']} fresh samples: worst P(CNMP) "
            f"{design.check['worst']:.4g} (95 % upper bound {design.check['worst_upper']:.4g}): "
            f"{verdict} p-cnmp <= {bound:g}"
        )
    lines.append(f"  {design.starts} run(s), {design.steps} step(s) in the best; {design.message}")
    if settled is not None:
        lines += _settled_text(settled, design.objective)
    return "\n".join(lines + [f"note: {n}" for n in design.notes])


def _settled(mech, design, variables: dict, args, goals, problem: dict) -> dict:
    """``--settle``: rounds of fixed-sample problems from the optimized design
    (:func:`~flexnet.studies.optimize.settle`), as JSON: the best kept mean pattern
    (the optimized one where none was kept), its objective, and each round's optima, mean pattern, check and whether it was kept."""
    from flexnet.studies.optimize import settle

    best, rounds = settle(
        mech.with_parameters(**design.variables), variables, args.objective, goals, problem["channels"],
        problem["workspace"], problem["mass_sigma"], problem["samples"], problem["seed"], args.settle,
        args.check_samples, base=mech,
    )  # fmt: skip

    def brief(check: dict) -> dict:
        return {k: check[k] for k in ("samples", "seed", "worst", "worst_upper", "worst_at")}

    return {
        "variables": design.variables if best is None else best.mean,
        "objective_value": design.objective_value if best is None else best.objective_value,
        "rounds": [
            {
                "start": r.start,
                "optima": [
                    {
                        "variables": d.variables,
                        "first_order": d.first_order,
                        "notes": d.notes,
                        "check": brief(d.check),
                    }
                    for d in r.optima
                ],
                "mean": r.mean,
                "objective_value": r.objective_value,
                "check": brief(r.check),
                "kept": r.kept,
            }
            for r in rounds
        ],
    }


def _channel_pairs(items: list[str]) -> list[tuple[str, str]]:
    out = []
    for item in items:
        inp, sep, outp = item.partition(":")
        if not sep or not inp.strip() or not outp.strip():
            raise UsageError(f"--channel expects IN:OUT, got `{item}`")
        out.append((inp.strip(), outp.strip()))
    return out


@command("optimize", "gradient-based design: file parameters within bounds, an objective, constraints")
def _optimize(parser):
    add_common(parser)
    parser.add_argument(
        "--vary", required=True, metavar="P=LO:HI,…", help="design variables and their bounds"
    )
    parser.add_argument(
        "--objective", required=True, metavar="Q",
        help="added-mass (min), frequency:N (max), band:MS (max, the first --channel) or stress (min)",
    )  # fmt: skip
    parser.add_argument(
        "--constraint", action="append", default=[], metavar="Q<=B",
        help="a bound on added-mass, frequency:N, band:MS, stress or p-cnmp (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--channel", action="append", default=[], metavar="IN:OUT", help="channel for band and p-cnmp"
    )
    parser.add_argument(
        "--workspace", action="append", default=[], metavar="NAME=START:STOP:N",
        help="operating-point grid of p-cnmp (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--mass-sigma", type=float, default=0.02, metavar="S", help="p-cnmp: relative σ of every stage mass"
    )
    parser.add_argument("--samples", type=int, default=500, metavar="N", help="p-cnmp: samples per design")
    parser.add_argument(
        "--check-samples", type=int, default=10_000, metavar="N", help="p-cnmp: samples of the final check"
    )
    parser.add_argument(
        "--starts", type=int, default=0, metavar="N", help="extra runs from Sobol points of the box"
    )
    parser.add_argument(
        "--settle", type=int, default=0, metavar="SETS",
        help="p-cnmp: then rounds of fixed-sample problems on SETS sample sets each, keeping their mean "
        "pattern while its check meets the bound",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0)

    def run(args):
        from flexnet.cli.options import check_given, parse_ranges
        from flexnet.studies.optimize import optimize

        if args.samples < 1 or args.check_samples < 0 or args.starts < 0 or args.settle < 0:
            raise UsageError(
                "--samples must be at least 1, --check-samples, --starts and --settle non-negative"
            )
        mech = load_from_args(args)
        names, boxes = fit_list(args.vary, "--vary", mech)
        if len(boxes) != len(names):
            raise UsageError("--vary: give every design variable its bounds, NAME=LO:HI")
        check_given(args, mech, boxes, "--vary")
        goals = [parse_goal(c, "--constraint") for c in args.constraint]
        workspace = parse_ranges(args.workspace, "--workspace")
        check_given(args, mech, list(workspace.values()), "--workspace")
        if args.settle and not (any(g.quantity == "p-cnmp" for g in goals) and args.check_samples):
            raise UsageError("--settle needs a p-cnmp constraint and --check-samples above 0")
        variables = {b.name: (float(b.values[0]), float(b.values[1])) for b in boxes}
        problem = dict(
            channels=_channel_pairs(args.channel), workspace={k: r.values for k, r in workspace.items()},
            mass_sigma=args.mass_sigma, samples=args.samples, seed=args.seed,
        )  # fmt: skip
        design = optimize(
            mech, variables, args.objective, goals, starts=args.starts, check_samples=args.check_samples,
            **problem,
        )  # fmt: skip
        record = optimize_record(design, mech.units)
        if args.settle:
            record["settled"] = _settled(mech, design, variables, args, goals, problem)
        emit(args, record, lambda: _optimize_text(mech.name, design, mech.units, record.get("settled")))

    return run
