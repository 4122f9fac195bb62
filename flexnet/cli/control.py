"""Control commands and the MIMO forms of ``zeros``, ``bode`` and ``sweep``:
square channel sets given as comma-separated names (``--input Fx,Fy
--output Xms,Yms``), and ``limits`` (the bandwidth right-half-plane zeros
allow)."""

from __future__ import annotations

from flexnet.cli.common import UsageError, command, emit, note
from flexnet.cli.options import add_common, channel_set, load_from_args

#: The default of ``--epsilon`` (flexnet.analysis.limits.DEFAULT_EPSILON, kept here so
#: that configuring the command line loads no numerics).
DEFAULT_EPSILON = 0.5


def _complex_list(values) -> list[dict[str, float]]:
    return [{"re": float(v.real), "im": float(v.imag)} for v in values]


# ------------------------------------------------------------- MIMO zeros
def mimo_zeros_record(z, band_hz: float | None = None) -> dict:
    """The JSON of ``flexnet zeros`` for a square set (the SISO keys ``zeros``,
    ``zeros_hz`` and ``classes`` mean the same)."""
    import numpy as np

    from flexnet import analysis

    return {
        "inputs": z.inputs,
        "outputs": z.outputs,
        "zeros": _complex_list(z.zeros),
        "zeros_hz": _complex_list(z.zeros_hz),
        "classes": {k: z.classes[k] for k in (*analysis.ZERO_CLASSES, "indeterminate")},
        "cancellations": z.cancellations,
        "rhp_zeros": z.rhp_zeros,
        "poles_hz": z.frequencies_hz,
        "out_of_band_hz": _complex_list(z.out_of_band / (2 * np.pi)),
        "band_hz": band_hz,
        "units": {
            "zeros": "rad/s",
            "zeros_hz": "Hz",
            "poles_hz": "Hz",
            "out_of_band_hz": f"Hz, zeros beyond {analysis.BAND_FACTOR:g} x the highest mode, not classified",
            "band_hz": "Hz, edge of the band the model describes (null: massless elements, no edge)",
        },
    }


def set_unit(units) -> str:
    """One label for the entries' ``units`` (``[output][input]``) of a channel set: their
    unit when they share one, else each distinct unit (``by entry: m/N, rad/(N m)``)."""
    distinct = list(dict.fromkeys(u for row in units for u in row))
    return distinct[0] if len(distinct) == 1 else "by entry: " + ", ".join(distinct)


def mimo_zeros_text(name: str, z, band_hz: float | None = None, unit: str = "m/N") -> str:
    """The text of ``flexnet zeros`` for a square set; ``unit`` labels the set (:func:`set_unit`)."""
    from flexnet.viz.display import zero_notes, zero_table

    channels = f"{','.join(z.inputs)} -> {','.join(z.outputs)}"
    lines = [f"{name}: transmission zeros of {channels} [{unit}] (undamped)"]
    lines += zero_table(z) + zero_notes(z, band_hz)
    lines.append(f"right-half-plane transmission zeros: {z.rhp_zeros}")
    return "\n".join(lines)


def run_mimo_zeros(args) -> None:
    from flexnet.analysis.transmission import transmission_zeros

    inputs, outputs = channel_set(args)
    model = load_from_args(args).linearize()
    for w in model.operating_point.warnings:
        note(args, f"warning: {w}")
    z = transmission_zeros(model, inputs, outputs)
    unit = set_unit(model.units.channels(inputs, outputs))
    emit(
        args,
        mimo_zeros_record(z, model.band_hz),
        lambda: mimo_zeros_text(model.name, z, model.band_hz, unit),
    )


def run_mimo_bode(args) -> None:
    import numpy as np

    from flexnet import analysis
    from flexnet.analysis.transmission import frequency_response_matrix, transmission_zeros
    from flexnet.viz.control_figures import bode_matrix_figure
    from flexnet.viz.figures import pole_zero_figure, save

    inputs, outputs = channel_set(args)
    mech = load_from_args(args)
    model = mech.linearize()
    fr = frequency_response_matrix(model, inputs, outputs)
    keep = (fr.f_hz >= (args.fmin or fr.f_hz[0])) & (fr.f_hz <= (args.fmax or fr.f_hz[-1]))
    fr = type(fr)(fr.f_hz[keep], fr.response[keep], fr.inputs, fr.outputs)
    title = f"{mech.name}: {','.join(inputs)} → {','.join(outputs)}"
    units = model.units.channels(inputs, outputs)
    save(bode_matrix_figure(fr, title=title, units=units), args.out)
    z = transmission_zeros(model, inputs, outputs)
    if args.pzmap:
        poles = 1j * analysis.modes(model).frequencies_hz
        save(pole_zero_figure(np.concatenate([poles, -poles]), z.zeros_hz, title=title), args.pzmap)
    magnitude, singular, unit_map = _matrix_keys(units)
    data = {
        "plot": args.out,
        "pzmap": args.pzmap,
        "inputs": inputs,
        "outputs": outputs,
        "f_hz": fr.f_hz,
        magnitude: np.abs(fr.response),
        "phase_deg": np.degrees(np.unwrap(np.angle(fr.response), axis=0)),
        singular: fr.singular_values,
        "rhp_zeros": z.rhp_zeros,
        "units": unit_map,
    }
    emit(args, data, lambda: f"wrote {args.out}" + (f" and {args.pzmap}" if args.pzmap else ""))


def _matrix_keys(units) -> tuple[str, str, dict]:
    """The keys of the magnitudes and singular values of ``flexnet bode --json`` for a
    square set, and its ``units``: ``magnitude_m_per_n`` (the unit the entries share
    as the key's suffix), or, for entries of different units, the neutral
    ``magnitude`` and ``singular_values`` with the unit of each entry under
    ``units.entries``."""
    from flexnet.model.quantities import key_suffix

    unit = set_unit(units)
    if not unit.startswith("by entry"):
        magnitude, singular = f"magnitude_{key_suffix(unit)}", f"singular_values_{key_suffix(unit)}"
        return (
            magnitude,
            singular,
            {
                magnitude: f"{unit}, [frequency][output][input]",
                "phase_deg": "deg, [frequency][output][input]",
                singular: f"{unit}, [frequency][k], descending",
            },
        )
    return (
        "magnitude",
        "singular_values",
        {
            "magnitude": "the unit of each entry (`entries`), [frequency][output][input]",
            "phase_deg": "deg, [frequency][output][input]",
            "singular_values": "of a matrix of mixed units (`entries`), [frequency][k], descending",
            "entries": units,
        },
    )


# ------------------------------------------------------------- limits
def check_epsilon(value: float, flag: str = "--epsilon") -> float:
    if not 0 < value < 1:
        raise UsageError(f"{flag} must be between 0 and 1 (exclusive), got {value:g}")
    return value


def check_peak(value: float, flag: str) -> float:
    if not value > 1:
        raise UsageError(f"{flag} must exceed 1 (a sensitivity peak ‖S‖∞ is at least 1), got {value:g}")
    return value


def limits_record(result) -> dict:
    """The JSON contract of ``flexnet limits``."""
    return {
        "rhp_zeros_hz": _complex_list(result.rhp_zeros_hz),
        "band_hz": result.band_hz,
        "epsilon": result.epsilon,
        "sensitivity_peak_min": result.sensitivity_peak_min,
        "peak": result.peak,
        "max_band_hz": result.max_band_hz,
        "indeterminate_zeros": result.indeterminate,
        "units": {"rhp_zeros_hz": "Hz", "band_hz": "Hz", "max_band_hz": "Hz", "sensitivity_peak_min": "-"},
    }


def _limits_text(name: str, label: str, result) -> str:
    lines = [
        f"{name}: Freudenberg-Looze bound for {label} (undamped zeros, |S| <= {result.epsilon:g} on the band)"
    ]
    if result.rhp_zeros_hz.size:
        zeros = ", ".join(f"{z.real:.4g}{z.imag:+.6g}j" for z in result.rhp_zeros_hz)
        lines.append(f"right-half-plane zeros s/2pi [Hz]: {zeros}")
    else:
        lines.append("right-half-plane zeros: none (no limit from zeros)")
    if result.band_hz is not None:
        lines.append(f"band 0..{result.band_hz:g} Hz: ||S||inf >= {result.sensitivity_peak_min:.6g}")
    else:
        band = "not limited by zeros" if result.max_band_hz is None else f"{result.max_band_hz:.6g} Hz"
        lines.append(f"largest band with ||S||inf <= {result.peak:g}: {band}")
    if result.indeterminate:
        lines.append(
            f"note: {result.indeterminate} zeros too close to a double real root to classify (left out)"
        )
    return "\n".join(lines)


@command("limits", "bandwidth that right-half-plane zeros allow: the Freudenberg-Looze sensitivity bound")
def _limits(parser):
    from flexnet import analysis

    add_common(parser)
    from flexnet.cli.options import add_channel

    add_channel(parser)
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--band", type=float, metavar="HZ", help="band [Hz] over which |S| <= epsilon")
    target.add_argument("--peak", type=float, metavar="MS", help="allowed sensitivity peak ||S||inf (> 1)")
    parser.add_argument(
        "--epsilon",
        type=float,
        default=DEFAULT_EPSILON,
        metavar="E",
        help="|S| <= E on the band (default 0.5)",
    )

    def run(args):
        from flexnet.analysis.limits import channel_limits
        from flexnet.analysis.transmission import transmission_zeros

        check_epsilon(args.epsilon)
        if args.peak is not None:
            check_peak(args.peak, "--peak")
        if args.band is not None and args.band < 0:
            raise UsageError(f"--band must be non-negative, got {args.band:g}")
        inputs, outputs = channel_set(args)
        model = load_from_args(args).linearize()
        if isinstance(inputs, str):
            z = analysis.zeros(model, inputs, outputs)
        else:
            z = transmission_zeros(model, inputs, outputs)
        result = channel_limits(z.zeros, z.labels, z.u, args.band, args.peak, args.epsilon)
        label = f"{args.input} -> {args.output} [{set_unit(model.units.channels(inputs, outputs))}]"
        emit(args, limits_record(result), lambda: _limits_text(model.name, label, result))

    return run


# ------------------------------------------------- residues and quartets
def _hz(value) -> dict | None:
    return None if value is None else {"re": float(value.real), "im": float(value.imag)}


def residue_record(model, z) -> dict:
    """``modal_residues`` and ``quartets`` of ``flexnet zeros --json`` (one channel)."""
    from flexnet.analysis.cnmp_physics import modal_residues, quartets

    return {
        "modal_residues": modal_residues(model, z.input, z.output),
        "quartets": [
            {
                "zero_hz": _hz(q.zero_hz),
                "modes": list(q.modes),
                "frequencies_hz": list(q.frequencies_hz),
                "residues": list(q.residues),
                "approximation_hz": _hz(q.approximation_hz),
                "relative_error": q.relative_error,
            }
            for q in quartets(model, z)
        ],
    }


def residue_text(record: dict, unit: str) -> str:
    """The residue block printed below the zeros table of ``flexnet zeros``; ``unit``
    is the residues' (:meth:`flexnet.model.quantities.Units.residue` of the channel)."""
    lines = [f"modal residues r_i = (c.phi_i)(phi_i.Q), G(s) = sum r_i/(s^2 + w_i^2) [{unit}]:"]
    for r in record["modal_residues"]:
        lines.append(f"  mode {r['mode']:>3}  {r['frequency_hz']:>12.4f} Hz  {r['residue']:+.6e}")
    for q in record["quartets"]:
        z = q["zero_hz"]
        pair = " and ".join("-" if m is None else str(m) for m in q["modes"])
        line = (
            f"quartet at {z['re']:.4f} {z['im']:+.4f}j Hz: generated by modes {pair} (opposite-sign residues)"
        )
        lines.append(line)
        if q["approximation_hz"] is not None:
            a = q["approximation_hz"]
            lines.append(
                f"  two-mode-plus-residual model: {a['re']:.4f} {a['im']:+.4f}j Hz "
                f"(relative error in u = s^2: {q['relative_error']:.2e})"
            )
    return "\n".join(lines)
