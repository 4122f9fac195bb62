"""Measured frequency responses: a CSV file read into SI, and written back.

The format (see :func:`read_frf` for every rule) is one header row naming the
columns, then one row per frequency::

    # sr4dof, Ymso = 1.5 mm, shaker on stage 1, laser on stage 3
    frequency_hz,real [um/N],imag [um/N]
    10.0,1.25,-0.003
    12.5,1.31,-0.004

or with ``magnitude [UNIT],phase_deg`` in place of ``real,imag``.
:func:`write_frf` writes the same format, so synthetic data reads back.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Literal

import numpy as np

from flexnet.errors import Problem, SchemaError
from flexnet.format.units import UnitError, _registry, unit_si

__all__ = ["MeasuredResponse", "CHANNEL_UNITS", "read_frf", "write_frf", "channel_unit"]

FREQUENCY, REAL, IMAG, MAGNITUDE, PHASE = "frequency_hz", "real", "imag", "magnitude", "phase_deg"
#: The columns read, by form: ``real_imag`` or ``magnitude_phase``.
FORMS = {"real_imag": (REAL, IMAG), "magnitude_phase": (MAGNITUDE, PHASE)}
_KNOWN = (FREQUENCY, REAL, IMAG, MAGNITUDE, PHASE)
#: Column names close enough to a known one to be a misspelling of it: an
#: error rather than an ignored column, or a response in dB or radians would be
#: dropped silently.  Any other name is ignored.
_CONFUSABLE_NAMES = {"f", "hz", "re", "im", "mag", "amp", "amplitude", "abs", "arg", "angle", "db"}
_CONFUSABLE_STEMS = ("freq", "real", "imag", "magn", "phase")
#: The units a column other than a value column may state (its name fixes it).
_FIXED_UNITS = {FREQUENCY: ("Hz",), PHASE: ("deg", "degree", "degrees")}

#: SI unit of a channel by (SI text of its dimension, exponent of the radian):
#: angles are dimensionless in SI, so rad/N and m/(N m) differ only by the radian.
CHANNEL_UNITS = {
    ("s^2/kg", 0): "m/N",
    ("s^2/(kg*m^2)", 1): "rad/(N m)",
    ("s^2/(kg*m)", 1): "rad/N",
    ("s^2/(kg*m)", 0): "m/(N m)",
}
_HEADER_CELL = re.compile(r"^([^\[\]]*?)\s*(?:\[([^\[\]]*)\])?$")


@dataclass(frozen=True, eq=False)
class MeasuredResponse:
    """A measured frequency response, in SI.

    Attributes
    ----------
    frequency_hz
        Frequencies [Hz], positive and strictly increasing (read-only array).
    response
        The complex response at each frequency, in ``unit`` (read-only array).
    unit
        Its SI unit: ``"m/N"``, ``"rad/(N m)"``, ``"rad/N"`` or ``"m/(N m)"``.
    file
        The file it was read from.
    """

    frequency_hz: np.ndarray
    response: np.ndarray
    unit: str
    file: str

    def __post_init__(self) -> None:
        for name, dtype in (("frequency_hz", float), ("response", complex)):
            values = np.array(getattr(self, name), dtype=dtype)
            values.setflags(write=False)
            object.__setattr__(self, name, values)

    def __len__(self) -> int:
        return len(self.frequency_hz)


def channel_unit(text: str) -> tuple[float, str]:
    """Factor to SI and SI unit of a channel's unit text.

    ``1 text`` = ``factor`` in the SI unit, one of :data:`CHANNEL_UNITS`: a
    displacement or rotation per force or moment.  ``"um/N"`` gives
    ``(1e-06, "m/N")``, ``"mrad/(N m)"`` gives ``(0.001, "rad/(N m)")``.

    Raises
    ------
    UnitError
        For a unit pint does not know, or one of another dimension (``kg``, or
        ``rad/N m``, which reads as rad·m/N).
    """
    factor, dimension = unit_si(text)
    # the radian is dimensionless, so only pint's own reading of the text can tell rad/N from m/(N m)
    registry = _registry()
    base = registry.Quantity(1.0, registry.parse_units(text.strip())).to_base_units()
    radians = dict(base.unit_items()).get("radian", 0)
    unit = CHANNEL_UNITS.get((dimension.si, radians))
    if unit is None:
        expected = ", ".join(CHANNEL_UNITS.values())
        hint = ""
        if any(si == dimension.si for si, _ in CHANNEL_UNITS):
            hint = f" (it has radian^{radians:g}; a product below the bar needs parentheses: rad/(N m))"
        raise UnitError(
            f"`{text}` is {dimension.describe()}, not a displacement or rotation per force or "
            f"moment ({expected}){hint}"
        )
    return factor, unit


def read_frf(path: str | PathLike[str]) -> MeasuredResponse:
    """Read a measured frequency response from a CSV file.

    Notes
    -----
    The format:

    * UTF-8 text, cells separated by commas (``"`` quotes a cell).  Blank
      lines and lines whose first non-blank character is ``#`` (comments) are
      skipped anywhere; line numbers in messages count every line of the file.
    * The first other line is the header: column names, in any order, not
      case-sensitive, each optionally followed by a unit in brackets:
      ``real [um/N]``.
    * ``frequency_hz`` (required): frequencies in Hz (a unit, if given, must
      be ``[Hz]``), positive, strictly increasing.
    * The response, as exactly one pair: ``real`` and ``imag`` (the real and
      imaginary parts), or ``magnitude`` (linear, not dB; ≥ 0) and
      ``phase_deg`` (degrees; a unit, if given, must be ``[deg]``).
    * The response's unit: m/N when no value column states one; else stated
      on both ``real`` and ``imag`` (the same unit), or on ``magnitude``.  Any
      unit pint reads that is a displacement or rotation per force or moment:
      ``um/N``, ``mm/N``, ``rad/(N m)``, ``urad/(N mm)``, ``mrad/N``,
      ``um/(N m)``.  Values are converted to SI (``um/N`` by exactly 1e-6),
      whose unit is m/N, rad/(N m), rad/N or m/(N m); the last two have one
      dimension (the radian is dimensionless), told apart by an angle unit
      (rad, mrad, deg) in the text.  Write ``rad/(N m)``: ``rad/N m`` is rad·m/N.
    * Other columns are ignored, their cells unread (``coherence``,
      ``temperature [K]``, ``note``), except names that look like a misspelt
      column read, which are errors: ``f``, ``hz``, ``re``, ``im``, ``mag``,
      ``amp``, ``amplitude``, ``abs``, ``arg``, ``angle``, ``db`` and any name
      beginning with ``freq``, ``real``, ``imag``, ``magn`` or ``phase``
      (``phase_rad``, ``magnitude_db``, ``frequency``).
    * Every row has one cell per header column; the cells of the columns read
      are finite numbers (Python float syntax: ``1.5``, ``-2e-3``).  At least
      two rows.

    Returns
    -------
    MeasuredResponse
        Frequencies [Hz] and the complex response in SI.

    Raises
    ------
    SchemaError
        For any problem with the file: its :meth:`~SchemaError.describe` names
        the file, the line (1-based) and the column.
    """
    name = str(path)
    lines = _read_lines(Path(path), name)
    header_line, columns = _header(lines, name)
    form = _form(columns, header_line, name)
    factor, unit = _value_unit(columns, form, header_line, name)
    rows = _rows(lines, header_line, len(columns), name)
    values = {column: _column(rows, columns, column, name) for column in (FREQUENCY, *FORMS[form])}
    _check_frequencies(values[FREQUENCY], rows, name)
    first, second = FORMS[form]
    if form == "real_imag":
        response = (values[first] + 1j * values[second]) * factor
    else:
        _check_magnitudes(values[first], rows, name)
        response = values[first] * factor * np.exp(1j * np.radians(values[second]))
    return MeasuredResponse(values[FREQUENCY], response, unit, name)


def write_frf(
    path: str | PathLike[str],
    frequency_hz: Sequence[float] | np.ndarray,
    response: Sequence[complex] | np.ndarray,
    unit: str = "m/N",
    form: Literal["real_imag", "magnitude_phase"] = "real_imag",
    comment: str = "",
) -> Path:
    """Write a frequency response in the format of :func:`read_frf`; returns the path.

    Parameters
    ----------
    frequency_hz
        Frequencies [Hz], positive and strictly increasing.
    response
        The complex response at each frequency, in SI (m/N, rad/(N m), ...).
    unit
        The unit to write the values in, stated in the header: ``"um/N"``
        writes ``response / 1e-6``.
    form
        ``"real_imag"`` (columns ``real``, ``imag``) or ``"magnitude_phase"``
        (``magnitude``, ``phase_deg`` in (−180°, 180°]).
    comment
        Text of ``#`` lines written above the header.

    Raises
    ------
    ValueError
        For arrays of other shapes or lengths, frequencies :func:`read_frf`
        would refuse, non-finite values, an unknown ``form`` or ``unit``.

    Notes
    -----
    Every number is written as Python's ``repr`` of the float, which reads
    back to the same float, so ``read_frf`` returns the values written: the
    frequencies exactly; the real–imaginary form in an SI unit (``m/N``)
    exactly, in another unit to within a rounding of the division by its
    factor and the multiplication back (a few 1e-16 relative); the
    magnitude–phase form adds the roundoff of the polar conversion and back
    (likewise a few 1e-16).
    """
    f, z = _writable(frequency_hz, response, unit, form)
    if form == "real_imag":
        a, b = z.real, z.imag
    else:
        a, b = np.abs(z), np.degrees(np.angle(z))
    first, second = FORMS[form]
    second_unit = f" [{unit}]" if form == "real_imag" else ""
    header = f"{FREQUENCY},{first} [{unit}],{second}{second_unit}\n"
    notes = "".join(f"# {line}\n" for line in comment.splitlines())
    body = "".join(f"{float(x)!r},{float(y)!r},{float(w)!r}\n" for x, y, w in zip(f, a, b))
    target = Path(path)
    target.write_text(notes + header + body, encoding="utf-8")
    return target


def _writable(
    frequency_hz: Sequence[float] | np.ndarray, response: Sequence[complex] | np.ndarray, unit: str, form: str
) -> tuple[np.ndarray, np.ndarray]:
    """The frequencies [Hz] and the response in ``unit``, checked as :func:`write_frf` says."""
    f = np.asarray(frequency_hz, dtype=float)
    z = np.asarray(response, dtype=complex)
    if form not in FORMS:
        raise ValueError(f"form must be one of {', '.join(FORMS)}, got {form!r}")
    if f.ndim != 1 or z.shape != f.shape or len(f) < 2:
        raise ValueError(f"need two 1-D arrays of the same length ≥ 2, got shapes {f.shape} and {z.shape}")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(z)) and f[0] > 0 and np.all(np.diff(f) > 0)):
        raise ValueError("frequencies must be finite, positive and strictly increasing, responses finite")
    if re.search(r"[\[\],\"\n]", unit):
        raise ValueError(f"unit {unit!r} cannot be written in a CSV header")
    factor, _ = channel_unit(unit)
    return f, z / factor


# ------------------------------------------------------------------ reading
def _error(file: str, column: str, message: str, line: int | None = None) -> SchemaError:
    return SchemaError([Problem(column, message, line)], file=file)


def _read_lines(path: Path, name: str) -> list[str]:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise _error(name, "", f"cannot read the file ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _error(name, "", f"the file is not UTF-8 text (byte {exc.start} cannot be decoded)") from None
    if not text.strip():
        raise _error(name, "", "the file is empty; expected a CSV frequency response (see help(read_frf))")
    return [line.rstrip("\r") for line in text.split("\n")]


def _skipped(line: str) -> bool:
    stripped = line.strip()
    return not stripped or stripped.startswith("#")


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in next(csv.reader([line]))]


def _header(lines: list[str], file: str) -> tuple[int, list[tuple[str, str | None]]]:
    """(1-based line of the header, its columns as (lower-case name, unit text or None))."""
    number = next((i + 1 for i, line in enumerate(lines) if not _skipped(line)), None)
    if number is None:
        expected = f"`{FREQUENCY},{REAL},{IMAG}`"
        raise _error(file, "", f"the file holds only comments; expected a header row such as {expected}")
    columns: list[tuple[str, str | None]] = []
    for cell in _cells(lines[number - 1]):
        match = _HEADER_CELL.match(cell)
        if match is None or not match.group(1):
            raise _error(
                file,
                cell,
                "expected a column name, optionally with a unit in brackets: `real [um/N]`",
                number,
            )
        name, unit = match.group(1).lower(), match.group(2)
        if unit is not None and not unit.strip():
            raise _error(file, name, "the brackets hold no unit", number)
        _check_name(name, unit, [c for c, _ in columns], file, number)
        columns.append((name, None if unit is None else unit.strip()))
    return number, columns


def _check_name(name: str, unit: str | None, before: list[str], file: str, line: int) -> None:
    if name in _KNOWN:
        if name in before:
            raise _error(file, name, "the column appears twice", line)
        fixed = _FIXED_UNITS.get(name)
        if fixed is not None and unit is not None and unit.strip() not in fixed:
            raise _error(file, name, f"the column is in {fixed[0]} by its name; got the unit `{unit}`", line)
    elif name in _CONFUSABLE_NAMES or name.startswith(_CONFUSABLE_STEMS):
        raise _error(
            file,
            name,
            f"not a column flexnet reads: the columns are {', '.join(_KNOWN)} (magnitude linear, "
            "phase in degrees); rename a column that is not one of them to have it ignored",
            line,
        )


def _form(columns: list[tuple[str, str | None]], line: int, file: str) -> str:
    names = {name for name, _ in columns}
    if FREQUENCY not in names:
        raise _error(file, FREQUENCY, "no `frequency_hz` column in the header", line)
    given = [form for form, pair in FORMS.items() if names & set(pair)]
    if len(given) != 1:
        what = "both" if given else "neither"
        raise _error(
            file,
            "",
            f"the header has {what} of `{REAL},{IMAG}` and `{MAGNITUDE},{PHASE}`; give one pair",
            line,
        )
    missing = [column for column in FORMS[given[0]] if column not in names]
    if missing:
        other = ({REAL, IMAG, MAGNITUDE, PHASE} & names).pop()
        raise _error(file, missing[0], f"the header has `{other}` but no `{missing[0]}` column", line)
    return given[0]


def _value_unit(columns: list[tuple[str, str | None]], form: str, line: int, file: str) -> tuple[float, str]:
    """(factor to SI, SI unit) of the value columns: m/N when none states a unit."""
    units = dict(columns)
    stated = {c: units[c] for c in FORMS[form] if c != PHASE}
    if all(u is None for u in stated.values()):
        return 1.0, "m/N"
    converted = {}
    for column, text in stated.items():
        try:
            converted[column] = None if text is None else channel_unit(text)
        except UnitError as exc:
            raise _error(file, column, str(exc), line) from None
    if len(set(converted.values())) > 1:
        said = [f"`{c}` " + (f"is in [{u}]" if u else "states no unit") for c, u in stated.items()]
        raise _error(file, IMAG, f"{' but '.join(said)}; state the same unit on both, or none for m/N", line)
    return next(iter(converted.values()))


def _rows(lines: list[str], header_line: int, width: int, file: str) -> list[tuple[int, list[str]]]:
    """The data rows after the header, as (1-based line, cells)."""
    rows = []
    for number in range(header_line + 1, len(lines) + 1):
        line = lines[number - 1]
        if _skipped(line):
            continue
        cells = _cells(line)
        if len(cells) != width:
            raise _error(file, "", f"the row has {len(cells)} cells but the header {width} columns", number)
        rows.append((number, cells))
    if len(rows) < 2:
        raise _error(file, FREQUENCY, f"{len(rows)} data row(s); at least 2 are needed", header_line)
    return rows


def _column(
    rows: list[tuple[int, list[str]]], columns: list[tuple[str, str | None]], name: str, file: str
) -> np.ndarray:
    index = [c for c, _ in columns].index(name)
    values = np.empty(len(rows))
    for k, (line, cells) in enumerate(rows):
        cell = cells[index]
        try:
            value = float(cell)
        except ValueError:
            what = "an empty cell" if not cell else f"`{cell}`"
            raise _error(file, name, f"{what} is not a number", line) from None
        if not math.isfinite(value):
            raise _error(file, name, f"`{cell}` is not a finite number", line)
        values[k] = value
    return values


def _check_frequencies(f: np.ndarray, rows: list[tuple[int, list[str]]], file: str) -> None:
    for k, (line, _) in enumerate(rows):
        if f[k] <= 0:
            raise _error(file, FREQUENCY, f"frequency {f[k]:g} Hz is not positive", line)
        if k and f[k] <= f[k - 1]:
            raise _error(
                file,
                FREQUENCY,
                f"frequency {f[k]!r} Hz is not above {f[k - 1]!r} Hz on line {rows[k - 1][0]}; "
                "rows must be in strictly increasing frequency",
                line,
            )


def _check_magnitudes(magnitude: np.ndarray, rows: list[tuple[int, list[str]]], file: str) -> None:
    negative = np.flatnonzero(magnitude < 0)
    if negative.size:
        k = negative[0]
        raise _error(
            file, MAGNITUDE, f"magnitude {magnitude[k]!r} is negative; it is linear (not dB), ≥ 0", rows[k][0]
        )
