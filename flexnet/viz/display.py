"""How results read for a person: roundoff shown as 0, zeros grouped in their
pairs and quartets, units as labels (translations in mm, rotations in mrad,
the units of channels and matrix entries from :mod:`flexnet.model.quantities`),
and HTML tables for Jupyter (``_repr_html_``).

Presentation only: every number comes from the result objects themselves.
"""

from __future__ import annotations

import cmath
import html
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from flexnet.model import quantities

if TYPE_CHECKING:
    from flexnet.analysis.channel_zeros import ChannelZeros
    from flexnet.analysis.modal import Modes
    from flexnet.analysis.transmission import TransmissionZeros
    from flexnet.model.linear import LinearModel
    from flexnet.studies.sweep import SweepResult

__all__ = [
    "ROUNDOFF",
    "SHOWN",
    "shown_unit",
    "coordinate_scale",
    "db_label",
    "matrix_unit",
    "labelled_coordinates",
    "shape_label",
    "without_roundoff",
    "zero_pairs",
    "zero_table",
    "zero_notes",
    "out_of_band_line",
    "band_line",
    "linear_model_html",
    "modes_html",
    "channel_zeros_html",
    "sweep_result_html",
]

#: Entries below this fraction of the largest one in the same matrix, vector
#: or list are roundoff of a zero and are shown as 0.
ROUNDOFF = 1e-12


#: How an SI unit is shown to a person: (factor, unit shown) — translations in mm,
#: rotations in mrad; any other unit as it is.
SHOWN = {quantities.TRANSLATION: (1e3, "mm"), quantities.ROTATION: (1e3, "mrad")}


def shown_unit(unit: str) -> tuple[float, str]:
    """(factor, unit shown) of an SI ``unit``: ``"m"`` → (1000, "mm"), ``"rad"`` → (1000, "mrad")."""
    return SHOWN.get(unit, (1.0, unit))


def coordinate_scale(coordinate: str) -> tuple[float, str]:
    """(factor, unit shown) of a coordinate's value: mm for ``STAGE.x``/``.y``, mrad for ``STAGE.theta``.

    >>> coordinate_scale("1.x"), coordinate_scale("rotor.theta")
    ((1000.0, 'mm'), (1000.0, 'mrad'))
    """
    return shown_unit(quantities.coordinate_unit(coordinate))


def db_label(unit: str) -> str:
    """A magnitude axis in decibels of a channel of ``unit``: ``dB re 1 rad/(N m)``."""
    return f"dB re 1 {unit}"


def matrix_unit(matrix: str, coordinates: Sequence[str]) -> str:
    """The unit of the entries of M (``matrix="M"``) or K (``"K"``) over ``coordinates``:
    one unit, or which entries have which when translations and rotations mix.

    >>> matrix_unit("K", ["1.x", "1.y"])
    'N/m'
    >>> matrix_unit("M", ["s.y", "s.theta"])
    'kg; kg m between x or y and theta; kg m^2 between thetas'
    """
    entry = {"M": quantities.mass_unit, "K": quantities.stiffness_unit}[matrix]
    rotations = [quantities.is_rotation(c) for c in coordinates]
    x, theta = "STAGE.x", "STAGE.theta"
    if not any(rotations):
        return entry(x, x)
    if all(rotations):
        return entry(theta, theta)
    return f"{entry(x, x)}; {entry(x, theta)} between x or y and theta; {entry(theta, theta)} between thetas"


def labelled_coordinates(coordinates: Sequence[str]) -> list[str]:
    """Coordinate names, each with its unit (``rotor.theta [rad]``) when translations
    and rotations mix; the bare names when all are translations."""
    if not any(quantities.is_rotation(c) for c in coordinates):
        return list(coordinates)
    return [f"{c} [{quantities.coordinate_unit(c)}]" for c in coordinates]


def shape_label(coordinates: Sequence[str]) -> str:
    """What a unit-norm mode shape is over: ``unit-norm shape over 1.x, 1.y`` (with each
    coordinate's unit when rotations are among them: the norm takes m and rad as they are)."""
    return "unit-norm shape over " + ", ".join(labelled_coordinates(coordinates))


def without_roundoff(values, scale: float | None = None) -> np.ndarray:
    """``values`` as a float array with |v| ≤ ROUNDOFF · scale set to exactly 0.

    ``scale`` defaults to the largest |v|; the result has no negative zeros.

    >>> without_roundoff([1.0, 1e-15, -2e-16, -3.0]).tolist()
    [1.0, 0.0, 0.0, -3.0]
    """
    values = np.asarray(values, dtype=float)
    reference = float(np.max(np.abs(values), initial=0.0)) if scale is None else scale
    return np.where(np.abs(values) <= ROUNDOFF * reference, 0.0, values) + 0.0


def zero_pairs(z: ChannelZeros | TransmissionZeros) -> list[tuple[str, str, str]]:
    """(zeros s/2π [Hz], class, where) for each pair of zeros, by frequency.

    A complex u = s² (listed with its conjugate) gives a quartet ±a ± bj: the
    pair with Re s < 0 is CMP, the pair with Re s > 0 is CNMP.  A negative
    real u gives an MMP pair ±bj; a positive one an RMP zero −a and an RNMP
    zero +a.
    """
    rows, quartets = [], []
    for u, label in zip(z.u, z.labels):
        root = cmath.sqrt(complex(u)) / (2 * cmath.pi)
        a, b = abs(root.real), abs(root.imag)
        if label == "quartet":
            if any(abs(a - a0) + abs(b - b0) <= 1e-9 * abs(root) for a0, b0 in quartets):
                continue  # the conjugate u of a quartet already listed
            quartets.append((a, b))
            rows.append((b, f"{-a:+.4f} ± {b:.4f}j", "CMP", f"left half-plane, quartet ±{a:.4f} ± {b:.4f}j"))
            rows.append((b, f"{a:+.4f} ± {b:.4f}j", "CNMP", "right half-plane, same quartet"))
        elif label == "MMP" and abs(root) == 0:
            rows.append((0.0, "0 (double)", "MMP", "at the origin"))
        elif label == "MMP":
            rows.append((b, f"±{b:.4f}j", "MMP", "on the imaginary axis"))
        elif label == "RMP/RNMP":
            rows.append((a, f"{-a:+.4f}", "RMP", "real, left half-plane"))
            rows.append((a, f"{a:+.4f}", "RNMP", "real, right half-plane"))
        else:
            rows.append((b, f"±({root.real:+.4f} {root.imag:+.4f}j)", "indeterminate", "near-double root"))
    return [row[1:] for row in sorted(rows, key=lambda row: row[0])]


def out_of_band_line(out_of_band: np.ndarray, frequencies_hz: np.ndarray) -> str | None:
    """One line on the zeros set aside beyond the band (``out_of_band`` s [rad/s]),
    or None when there are none."""
    from flexnet.analysis.channel_zeros import BAND_FACTOR

    if not np.size(out_of_band):
        return None
    smallest = float(np.abs(out_of_band).min()) / (2 * np.pi)
    return (
        f"{np.size(out_of_band)} zeros beyond {BAND_FACTOR:g} x the highest mode "
        f"({BAND_FACTOR * float(np.max(frequencies_hz)):.4g} Hz), |s|/2pi >= {smallest:.4g} Hz: "
        "outside the band a lumped model describes, not classified"
    )


def band_line(band_hz: float | None, frequencies_hz, what: str) -> str | None:
    """One line on the ``what`` (modes, zeros; |frequencies_hz| [Hz]) above the
    band the model describes, or None when all lie within it."""
    from flexnet.model.mechanism import OWN_MODE_MARGIN

    if band_hz is None:
        return None
    beyond = int(np.count_nonzero(np.abs(np.asarray(frequencies_hz)) > band_hz))
    if not beyond:
        return None
    return (
        f"note: {beyond} {what} above {band_hz:.4g} Hz lie beyond the band the model describes "
        f"(1/{OWN_MODE_MARGIN:g} of the beams' first bending mode, {OWN_MODE_MARGIN * band_hz:.4g} Hz, "
        "which the lumped model lacks)"
    )


def zero_table(z: ChannelZeros | TransmissionZeros) -> list[str]:
    """The zero table as text lines: zeros s/2π [Hz], class and where each pair
    lies (:func:`zero_pairs`), aligned."""
    pairs = zero_pairs(z)
    if not pairs:
        return ["  none"]
    width = max(len("zeros s/2π [Hz]"), *(len(p[0]) for p in pairs))
    head = f"  {'zeros s/2π [Hz]':<{width}}  {'class':<13}  where"
    return [head] + [f"  {text:<{width}}  {cls:<13}  {where}" for text, cls, where in pairs]


def zero_notes(z: ChannelZeros | TransmissionZeros, band_hz: float | None) -> list[str]:
    """The lines under a zero table: class counts, cancelled modes, zeros set
    aside beyond the band, and zeros above the band the model describes."""
    counts = ", ".join(f"{k} {v}" for k, v in z.classes.items() if v)
    lines = [f"classes (number of zeros): {counts or 'none'}"]
    lines += [
        f"cancelled: mode {c['mode']} at {c['frequency_hz']:.4f} Hz ({c['reason']})" for c in z.cancellations
    ]
    extra = (out_of_band_line(z.out_of_band, z.frequencies_hz), band_line(band_hz, z.zeros_hz, "zeros"))
    return lines + [line for line in extra if line]


# ------------------------------------------------------------------ HTML
def _table(header: Sequence[str], rows: Sequence[Sequence[str]], caption: str = "") -> str:
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table>{cap}<tr>{head}</tr>{body}</table>"


def _number(value: float) -> str:
    return "0" if value == 0 else f"{value:.6g}"


def _matrix_html(name: str, matrix: np.ndarray, labels: Sequence[str], unit: str) -> str:
    rows = [[label, *map(_number, row)] for label, row in zip(labels, without_roundoff(matrix))]
    return _table(["", *labels], rows, f"{name} [{unit}]")


def _channel_rows(model: LinearModel) -> tuple[list[list[str]], str]:
    """Rows of the inputs Q and outputs c, and their caption: each row with its unit
    when a channel is a moment or a rotation."""
    units = model.units
    rotational = bool(units.moments & set(model.inputs) or units.rotations & set(model.outputs))
    inputs = {n: f"input {n}" + (f" (per {units.input(n)})" if rotational else "") for n in model.inputs}
    outputs = {n: f"output {n}" + (f" ({units.output(n)})" if rotational else "") for n in model.outputs}
    rows = [[inputs[n], *map(_number, without_roundoff(q))] for n, q in model.inputs.items()]
    rows += [[outputs[n], *map(_number, without_roundoff(c))] for n, c in model.outputs.items()]
    if rotational:
        return (
            rows,
            "inputs Q [generalized force per unit input] and outputs c [output unit per unit coordinate]",
        )
    return rows, "inputs Q [N per N] and outputs c [m per unit coordinate]"


def linear_model_html(model: LinearModel) -> str:
    """M [kg], K [N/m] (with the units of rotation entries), the inputs Q and the
    outputs c of a linear model as HTML tables."""
    labels = model.independent
    channels, caption = _channel_rows(model)
    return "".join(
        [
            f"<p><b>{html.escape(model.name)}</b>: linear model, {model.dof} DOF over "
            f"{html.escape(', '.join(labels))} (entries below {ROUNDOFF:g} of the largest shown as 0)</p>",
            _matrix_html("M", model.M, labels, matrix_unit("M", labels)),
            _matrix_html("K", model.K, labels, matrix_unit("K", labels)),
            _table(["", *labels], channels, caption),
        ]
    )


def modes_html(m: Modes) -> str:
    """Natural frequencies [Hz] and unit-norm mode shapes as an HTML table."""
    rows = [
        [str(k + 1), f"{f:.4f}", *(f"{v:+.4f}" for v in m.shapes_unit[:, k])]
        for k, f in enumerate(m.frequencies_hz)
    ]
    header = ["mode", "frequency [Hz]", *labelled_coordinates(m.independent)]
    return _table(header, rows, "modes (unit-norm shapes)")


def channel_zeros_html(z: ChannelZeros) -> str:
    """The zeros of a channel by pair and class, D and the phase drop, as HTML."""
    rows = [list(row) for row in zero_pairs(z)] or [["none", "", ""]]
    if z.discriminant is not None:
        sign = "−: one CNMP quartet" if z.discriminant < 0 else "+: no CNMP quartet"
        d = f"D (eq. 8, scaled) = {z.discriminant:.6g}, sign {sign}"
    else:
        d = f"sign of the discriminant of N(u): {'+' if z.discriminant_sign > 0 else '−' if z.discriminant_sign < 0 else '0'}"
    return "".join(
        [
            _table(
                ["zeros s/2π [Hz]", "class", "where"], rows, f"zeros of {z.input} → {z.output} (undamped)"
            ),
            f"<p>{html.escape(d)}; phase drop {z.phase_drop_deg:.1f}° predicted from the zeros</p>",
        ]
    )


def sweep_result_html(result: SweepResult) -> str:
    """A sweep's channel, axes and share of points with CNMP zeros as HTML."""
    cnmp = int(np.count_nonzero(result.data["cnmp"]))
    axes = [
        [name, f"{values[0]:g}", f"{values[-1]:g}", str(values.size)]
        for name, values in result.axes.items()
        if name != "sample"
    ]
    axes += [
        [f"{name} (random)", f"{v.min():g}", f"{v.max():g}", str(v.size)]
        for name, v in result.samples.items()
    ]
    return "".join(
        [
            f"<p><b>{html.escape(result.mechanism)}</b>: sweep of {html.escape(result.input)} → "
            f"{html.escape(result.output)}, {result.points} points in {result.elapsed_s:.2f} s; "
            f"points with CNMP zeros: {cnmp} ({100 * cnmp / max(result.points, 1):.1f} %)</p>",
            _table(["parameter", "from", "to", "values"], axes, "parameters"),
        ]
    )
