"""Dynamics commands: ``modes``, ``zeros``, ``bode``."""

from __future__ import annotations

import numpy as np

from .. import analysis
from ..cli import add_common, command, emit, load_from_args, note
from . import control


def _complex_list(values) -> list[dict[str, float]]:
    return [{"re": float(v.real), "im": float(v.imag)} for v in values]


def _warn_operating_point(args, model) -> None:
    for w in model.operating_point.warnings:
        note(args, f"warning: {w}")


def _modes_text(model, m) -> str:
    head = f"{model.name}: {model.dof} modes"
    lines = [head, "mode  frequency [Hz]   unit-norm shape over " + ", ".join(m.independent)]
    for i, f in enumerate(m.frequencies_hz):
        shape = "  ".join(f"{v:+.4f}" for v in m.shapes_unit[:, i])
        lines.append(f"{i + 1:>4}  {f:>14.4f}   {shape}")
    return "\n".join(lines)


@command("modes", "natural frequencies [Hz] and mode shapes at the operating point")
def _modes(parser):
    add_common(parser)

    def run(args):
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
            "units": {
                "frequencies_hz": "Hz",
                "shapes": "unit-norm, one row per mode over `independent`",
                "shapes_mass_normalized": "1/sqrt(kg), one row per mode",
                "shapes_physical": "one row per mode over `coordinates`",
            },
        }
        emit(args, data, lambda: _modes_text(model, m))

    return run


def add_channel(parser) -> None:
    parser.add_argument(
        "--input",
        required=True,
        metavar="IN",
        help="input (force) name, or IN1,IN2,... for a square MIMO set",
    )
    parser.add_argument(
        "--output", required=True, metavar="OUT", help="output (displacement) name, or OUT1,OUT2,..."
    )


def zeros_record(model, z: analysis.ChannelZeros, measured: float | None = None) -> dict:
    """The JSON contract of ``flexnet zeros``."""
    return {
        "input": z.input,
        "output": z.output,
        "zeros": _complex_list(z.zeros),
        "zeros_hz": _complex_list(z.zeros_hz),
        "classes": {k: z.classes[k] for k in (*analysis.ZERO_CLASSES, "indeterminate")},
        "cancellations": z.cancellations,  # zero_hz: the cancelling zero, {"re", "im"} in Hz
        "discriminant": z.discriminant,
        "discriminant_reliable": z.discriminant_reliable,
        "discriminant_sign": z.discriminant_sign,
        "phase_drop_deg": z.phase_drop_deg,
        "phase_drop_measured_deg": measured,
        "poles_hz": z.frequencies_hz,
        "residues": z.residues,
        "units": {
            "zeros": "rad/s",
            "zeros_hz": "Hz",
            "poles_hz": "Hz",
            "residues": "m/(N s^2)",
            "phase_drop_deg": "deg",
        },
    }


def _zeros_text(model, z: analysis.ChannelZeros, measured: float) -> str:
    lines = [f"{model.name}: zeros of {z.input} -> {z.output} (undamped)"]
    labels = {"MMP": "MMP", "RMP/RNMP": "RMP/RNMP", "quartet": "CMP/CNMP", "indeterminate": "indeterminate"}
    lines.append("  s/2pi [Hz]                        class")
    for u, label in zip(z.u, z.labels):
        root = np.sqrt(complex(u)) / (2 * np.pi)
        lines.append(f"  ±({root.real:+.4f} {root.imag:+.4f}j)            {labels[label]}")
    counts = ", ".join(f"{k} {v}" for k, v in z.classes.items() if v)
    lines.append(f"classes (zeros): {counts or 'none'}")
    for c in z.cancellations:
        lines.append(f"cancelled: mode {c['mode']} at {c['frequency_hz']:.4f} Hz ({c['reason']})")
    if z.discriminant is not None:
        sign = "< 0: one CNMP quartet" if z.discriminant < 0 else ">= 0: no CNMP quartet"
        reliable = "" if z.discriminant_reliable else " (within roundoff of 0: sign not reliable)"
        lines.append(f"discriminant D (eq. 8, scaled): {z.discriminant:.6g}  {sign}{reliable}")
    lines.append(
        f"phase drop vs minimum phase: {z.phase_drop_deg:.1f} deg predicted from the zeros, "
        f"{measured:.1f} deg measured from the damped frequency response"
    )
    return "\n".join(lines)


@command(
    "zeros",
    "zeros of an input→output channel (or transmission zeros of a square set), classes, D, phase drop",
)
def _zeros(parser):
    add_common(parser)
    add_channel(parser)

    def run(args):
        if control.is_set(args):
            return control.run_mimo_zeros(args)
        model = load_from_args(args).linearize()
        _warn_operating_point(args, model)
        z = analysis.zeros(model, args.input, args.output)
        measured = analysis.measured_phase_drop(analysis.frequency_response(model, args.input, args.output))
        residues = control.residue_record(model, z)
        emit(
            args,
            {**zeros_record(model, z, measured), **residues},
            lambda: _zeros_text(model, z, measured) + "\n" + control.residue_text(residues),
        )

    return run


@command("bode", "Bode plot [m/N, deg] and pole-zero map of a channel")
def _bode(parser):
    add_common(parser)
    add_channel(parser)
    parser.add_argument("--out", required=True, metavar="PLOT.png", help="PNG file for the Bode plot")
    parser.add_argument("--pzmap", metavar="PZ.png", help="also write the pole-zero map")
    parser.add_argument("--fmin", type=float, help="lowest frequency shown [Hz]")
    parser.add_argument("--fmax", type=float, help="highest frequency shown [Hz]")

    def run(args):
        from ..figures import bode_figure, pole_zero_figure, save

        if control.is_set(args):
            return control.run_mimo_bode(args)
        mech = load_from_args(args)
        model = mech.linearize()
        _warn_operating_point(args, model)
        fr = analysis.frequency_response(model, args.input, args.output)
        z = analysis.zeros(model, args.input, args.output)
        window = (args.fmin or fr.f_hz[0], args.fmax or fr.f_hz[-1])
        title = f"{mech.name}: {args.input} → {args.output}"
        save(bode_figure([(f"{args.input}→{args.output}", fr)], title=title, f_range=window), args.out)
        if args.pzmap:
            poles = 1j * analysis.modes(model).frequencies_hz
            save(pole_zero_figure(np.concatenate([poles, -poles]), z.zeros_hz, title=title), args.pzmap)
        data = {
            "plot": args.out,
            "pzmap": args.pzmap,
            "f_hz": fr.f_hz,
            "magnitude_m_per_n": fr.magnitude,
            "phase_deg": fr.phase_deg,
            "phase_drop_deg": z.phase_drop_deg,
            "phase_drop_measured_deg": analysis.measured_phase_drop(fr),
        }
        emit(args, data, lambda: f"wrote {args.out}" + (f" and {args.pzmap}" if args.pzmap else ""))

    return run
