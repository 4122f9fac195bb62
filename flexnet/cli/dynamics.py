"""Dynamics commands: ``modes``, ``zeros``, ``bode``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from flexnet.cli import control
from flexnet.cli.common import command, emit, note
from flexnet.cli.options import add_channel, add_common, is_set, load_from_args

if TYPE_CHECKING:
    from flexnet import analysis


def _complex_list(values) -> list[dict[str, float]]:
    return [{"re": float(v.real), "im": float(v.imag)} for v in values]


def _warn_operating_point(args, model) -> None:
    for w in model.operating_point.warnings:
        note(args, f"warning: {w}")


def _modes_text(model, m) -> str:
    from flexnet.viz.display import band_line, shape_label

    head = f"{model.name}: {model.dof} modes"
    lines = [head, f"mode  frequency [Hz]   {shape_label(m.independent)}"]
    for i, f in enumerate(m.frequencies_hz):
        shape = "  ".join(f"{v:+.4f}" for v in m.shapes_unit[:, i])
        lines.append(f"{i + 1:>4}  {f:>14.4f}   {shape}")
    if line := band_line(model.band_hz, m.frequencies_hz, "modes"):
        lines.append(line)
    return "\n".join(lines)


@command("modes", "natural frequencies [Hz] and mode shapes at the operating point")
def _modes(parser):
    add_common(parser)

    def run(args):
        from flexnet import analysis

        model = load_from_args(args).linearize()
        _warn_operating_point(args, model)
        m = analysis.modes(model)
        data = {
            "frequencies_hz": m.frequencies_hz,
            "independent": m.independent,
            "shapes": m.shapes_unit.T,
            "shapes_mass_normalized": m.shapes.T,
            "coordinates": m.coordinates,
            "shapes_physical": m.shapes_physical.T,
            "band_hz": model.band_hz,
            "units": _modes_units(m),
        }
        emit(args, data, lambda: _modes_text(model, m))

    return run


def _modes_units(m) -> dict:
    """The ``units`` of ``flexnet modes --json``; with rotations among the coordinates,
    the shapes name the unit of each coordinate's entry."""
    from flexnet.model.quantities import coordinate_unit, is_rotation, mass_normalized_unit

    units = {
        "frequencies_hz": "Hz",
        "band_hz": "Hz, edge of the band the model describes (null: massless elements, no edge)",
        "shapes": "unit-norm, one row per mode over `independent`",
        "shapes_mass_normalized": "1/sqrt(kg), one row per mode",
        "shapes_physical": "one row per mode over `coordinates`",
    }
    if any(map(is_rotation, m.coordinates)):
        units["shapes"] += " (entries in m and rad as they are, by coordinate in `coordinate_units`)"
        units["shapes_mass_normalized"] = "one row per mode, units by coordinate in `mass_normalized_units`"
        units["shapes_physical"] += ", units by coordinate in `mass_normalized_units`"
        units["coordinate_units"] = {c: coordinate_unit(c) for c in m.coordinates}
        units["mass_normalized_units"] = {c: mass_normalized_unit(c) for c in m.coordinates}
    return units


def damped_rhp_zeros(model, z: analysis.ChannelZeros) -> dict:
    """Right-half-plane zeros of the damped channel (modal damping from the
    file) within the lumped band, against the undamped model's.

    The lumped band reaches 1.5 times the highest natural frequency of the
    model (beyond it the lumped model does not apply).  ``lost`` is the
    number of undamped right-half-plane zeros the damping moves into the
    left half-plane: the predicted phase drop does not appear in the
    damped response then.
    """
    import numpy as np

    from flexnet import analysis

    band_hz = 1.5 * float(np.max(z.frequencies_hz, initial=0.0))
    damped_hz = analysis.damped_zeros(model, z.input, z.output) / (2 * np.pi)
    in_band = damped_hz[np.abs(damped_hz.imag) <= band_hz]
    rhp = int(np.count_nonzero(in_band.real > 0))
    undamped = z.classes["RNMP"] + z.classes["CNMP"]
    return {
        "ratio": model.damping.get("ratio"),
        "model": model.damping.get("model", "modal"),
        "band_hz": band_hz,
        "zeros_hz": in_band,
        "rhp": rhp,
        "undamped_rhp": undamped,
        "lost": max(undamped - rhp, 0),
    }


def zeros_record(
    model, z: analysis.ChannelZeros, measured: float | None = None, damped: dict | None = None
) -> dict:
    """The JSON contract of ``flexnet zeros``."""
    import numpy as np

    from flexnet.analysis.channel_zeros import BAND_FACTOR
    from flexnet.analysis.classes import ZERO_CLASSES

    return {
        "input": z.input,
        "output": z.output,
        "zeros": _complex_list(z.zeros),
        "zeros_hz": _complex_list(z.zeros_hz),
        "classes": {k: z.classes[k] for k in (*ZERO_CLASSES, "indeterminate")},
        "cancellations": z.cancellations,  # zero_hz: the cancelling zero, {"re", "im"} in Hz
        "discriminant": z.discriminant,
        "discriminant_reliable": z.discriminant_reliable,
        "discriminant_sign": z.discriminant_sign,
        "phase_drop_deg": z.phase_drop_deg,
        "phase_drop_measured_deg": measured,
        "damped": None if damped is None else {**damped, "zeros_hz": _complex_list(damped["zeros_hz"])},
        "poles_hz": z.frequencies_hz,
        "residues": z.residues,
        "out_of_band_hz": _complex_list(z.out_of_band / (2 * np.pi)),
        "band_hz": model.band_hz,
        "units": {
            "zeros": "rad/s",
            "zeros_hz": "Hz",
            "poles_hz": "Hz",
            "out_of_band_hz": f"Hz, zeros beyond {BAND_FACTOR:g} x the highest mode, not classified",
            "band_hz": "Hz, edge of the band the model describes (null: massless elements, no edge)",
            "residues": model.units.residue(z.input, z.output),
            "phase_drop_deg": "deg",
            "damped": "zeros_hz and band_hz in Hz; rhp counts right-half-plane zeros in the band",
        },
    }


def _degrees(value: float) -> str:
    """A phase [deg] to 0.1°, without a negative zero."""
    text = f"{value:.1f}"
    return "0.0" if text == "-0.0" else text


def _discriminant_line(z: analysis.ChannelZeros) -> str:
    if z.discriminant is not None:
        sign = "−, one CNMP quartet" if z.discriminant < 0 else "+, no CNMP quartet"
        reliable = "" if z.discriminant_reliable else " (within roundoff of 0: sign not reliable)"
        return f"discriminant D (eq. 8, scaled) = {z.discriminant:.6g}: sign {sign}{reliable}"
    sign = {1: "+ (an even number of CNMP quartets)", -1: "− (an odd number of CNMP quartets)"}
    text = sign.get(z.discriminant_sign, "0 (a near-double root: not decided)")
    return f"discriminant of the numerator N(u) (eq. 8 is for 4 DOF only): sign {text}"


def _phase_lines(z: analysis.ChannelZeros, measured: float, damped: dict | None) -> list[str]:
    lines = [
        f"phase drop vs minimum phase: {_degrees(z.phase_drop_deg)} deg predicted from the undamped zeros, "
        f"{_degrees(measured)} deg measured from the damped frequency response"
    ]
    if damped is not None and damped["lost"]:
        zeta = f"ζ = {damped['ratio']:g}" if damped["model"] == "modal" else "the file's Rayleigh damping"
        lines.append(
            f"  note: with the file's damping ({zeta}) {damped['lost']} of the {damped['undamped_rhp']} "
            f"right-half-plane zeros move to the left half-plane (below {damped['band_hz']:.4g} Hz): "
            "the damped response does not show the predicted drop"
        )
    return lines


def _zeros_text(model, z: analysis.ChannelZeros, measured: float, damped: dict | None = None) -> str:
    from flexnet.viz.display import zero_notes, zero_table

    unit = model.units.channel(z.input, z.output)
    lines = [f"{model.name}: zeros of {z.input} -> {z.output} [{unit}] (undamped model)"]
    lines += zero_table(z) + zero_notes(z, model.band_hz)
    lines.append(_discriminant_line(z))
    lines += _phase_lines(z, measured, damped)
    return "\n".join(lines)


@command(
    "zeros",
    "zeros of an input→output channel (or transmission zeros of a square set), classes, D, phase drop",
)
def _zeros(parser):
    add_common(parser)
    add_channel(parser)

    def run(args):
        from flexnet import analysis

        if is_set(args):
            return control.run_mimo_zeros(args)
        model = load_from_args(args).linearize()
        _warn_operating_point(args, model)
        z = analysis.zeros(model, args.input, args.output)
        measured = analysis.measured_phase_drop(analysis.frequency_response(model, args.input, args.output))
        damped = damped_rhp_zeros(model, z)
        residues = control.residue_record(model, z)
        emit(
            args,
            {**zeros_record(model, z, measured, damped), **residues},
            lambda: (
                _zeros_text(model, z, measured, damped)
                + "\n"
                + control.residue_text(residues, model.units.residue(z.input, z.output))
            ),
        )

    return run


@command("bode", "Bode plot [output unit/input unit, deg] and pole-zero map of a channel")
def _bode(parser):
    add_common(parser)
    add_channel(parser)
    parser.add_argument("--out", required=True, metavar="PLOT.png", help="PNG file for the Bode plot")
    parser.add_argument("--pzmap", metavar="PZ.png", help="also write the pole-zero map")
    parser.add_argument("--fmin", type=float, help="lowest frequency shown [Hz]")
    parser.add_argument("--fmax", type=float, help="highest frequency shown [Hz]")

    def run(args):
        import numpy as np

        from flexnet import analysis
        from flexnet.model.quantities import key_suffix
        from flexnet.viz.figures import bode_figure, pole_zero_figure, save

        if is_set(args):
            return control.run_mimo_bode(args)
        mech = load_from_args(args)
        model = mech.linearize()
        _warn_operating_point(args, model)
        fr = analysis.frequency_response(model, args.input, args.output)
        z = analysis.zeros(model, args.input, args.output)
        window = (args.fmin or fr.f_hz[0], args.fmax or fr.f_hz[-1])
        title = f"{mech.name}: {args.input} → {args.output}"
        unit = model.units.channel(args.input, args.output)
        curves = [(f"{args.input}→{args.output}", fr)]
        save(bode_figure(curves, title=title, f_range=window, unit=unit), args.out)
        if args.pzmap:
            poles = 1j * analysis.modes(model).frequencies_hz
            save(pole_zero_figure(np.concatenate([poles, -poles]), z.zeros_hz, title=title), args.pzmap)
        data = {
            "plot": args.out,
            "pzmap": args.pzmap,
            "f_hz": fr.f_hz,
            f"magnitude_{key_suffix(unit)}": fr.magnitude,
            "phase_deg": fr.phase_deg,
            "phase_drop_deg": z.phase_drop_deg,
            "phase_drop_measured_deg": analysis.measured_phase_drop(fr),
        }
        emit(args, data, lambda: f"wrote {args.out}" + (f" and {args.pzmap}" if args.pzmap else ""))

    return run
