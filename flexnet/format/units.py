"""Physical dimensions, and unit texts converted to SI through a persistent cache.

A :class:`Dimension` is a vector of exact (integer or fractional) exponents
over the SI base units m, kg, s, A, K, mol and cd; a force is
kg·m·s⁻², a stiffness kg·s⁻².  Angles are dimensionless, as in SI.

:func:`unit_si` gives the factor to SI and the dimension of a unit text such
as ``"mm"`` or ``"kN/m"``, so that ``47.5 mm`` = 47.5 × 0.001 m.  pint parses
the text, but importing pint and building its unit registry costs several
times the rest of a short command, so each conversion is kept in a small
file in the user's cache folder (``$XDG_CACHE_HOME/flexnet/units.json``, by
default ``~/.cache/flexnet/units.json``), valid for one pint version, and
pint is imported only for a text that file does not hold.  The file is
written atomically and ignored when it cannot be read or written.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

__all__ = [
    "BASE_UNITS",
    "DIMENSIONLESS",
    "Dimension",
    "UnitError",
    "cache_file",
    "describe_unit",
    "unit_si",
]

#: The SI base units, in the order of :attr:`Dimension.exponents`.
BASE_UNITS = ("m", "kg", "s", "A", "K", "mol", "cd")
#: pint's names of the base dimensions, in the same order.
_PINT_BASES = ("[length]", "[mass]", "[time]", "[current]", "[temperature]", "[substance]", "[luminosity]")
#: Order of the base units in SI texts: ``kg*m^2/s^2``, ``kg/m^3``.
_TEXT_ORDER = (1, 0, 2, 3, 4, 5, 6)
#: Version of the cache file's layout.
_CACHE_FORMAT = 1

Exponent = int | Fraction


class UnitError(ValueError):
    """A unit text pint does not know, or one flexnet cannot use (an offset
    unit such as °C, a dimension outside the SI base units)."""


@dataclass(frozen=True)
class Dimension:
    """Exponents of the SI base units (m, kg, s, A, K, mol, cd), exact.

    Examples
    --------
    >>> force = Dimension.of("N")
    >>> force.si
    'kg*m/s^2'
    >>> (force / Dimension.of("m")).describe()
    'a force per length (N/m)'
    """

    exponents: tuple[Exponent, ...] = (0,) * len(BASE_UNITS)

    @classmethod
    def of(cls, unit: str) -> Dimension:
        """The dimension of a unit text (``""`` is dimensionless)."""
        return DIMENSIONLESS if not unit.strip() else unit_si(unit)[1]

    def __mul__(self, other: Dimension) -> Dimension:
        return Dimension(tuple(a + b for a, b in zip(self.exponents, other.exponents)))

    def __truediv__(self, other: Dimension) -> Dimension:
        return Dimension(tuple(a - b for a, b in zip(self.exponents, other.exponents)))

    def __pow__(self, power: Exponent) -> Dimension:
        return Dimension(tuple(_exact(a * power) for a in self.exponents))

    @property
    def dimensionless(self) -> bool:
        """True for a pure number (every exponent zero)."""
        return not any(self.exponents)

    @property
    def si(self) -> str:
        """The SI base-unit text, e.g. ``kg*m^2/s^2`` (empty when dimensionless)."""
        up = [_power(BASE_UNITS[i], self.exponents[i]) for i in _TEXT_ORDER if self.exponents[i] > 0]
        down = [_power(BASE_UNITS[i], -self.exponents[i]) for i in _TEXT_ORDER if self.exponents[i] < 0]
        text = "*".join(up) or ("1" if down else "")
        if len(down) == 1:
            text += f"/{down[0]}"
        elif down:
            text += f"/({'*'.join(down)})"
        return text

    def describe(self) -> str:
        """A phrase for messages: ``a length (m)``, ``a dimensionless number``,
        else ``a quantity in SI-TEXT``."""
        return _NAMES.get(self.si) or f"a quantity in {self.si}"

    @property
    def unit(self) -> str:
        """The SI unit by its name where it has one (``N/m``, ``Pa``, ``kg*m^2``),
        else the base-unit text (empty when dimensionless).

        >>> Dimension.of("kN/m").unit, Dimension.of("mm").unit, Dimension.of("").unit
        ('N/m', 'm', '')
        """
        named = _NAMES.get(self.si, "")
        return named[named.index("(") + 1 : -1] if "(" in named else self.si

    def __str__(self) -> str:
        return self.si or "1"


def _exact(value) -> Exponent:
    """An exponent as an int where it is whole, else a Fraction."""
    if isinstance(value, int):
        return value
    value = Fraction(value)
    return value.numerator if value.denominator == 1 else value


def _power(unit: str, exponent: Exponent) -> str:
    if exponent == 1:
        return unit
    text = str(exponent)
    return f"{unit}^({text})" if "/" in text else f"{unit}^{text}"


#: The dimension of a pure number (and of an angle).
DIMENSIONLESS = Dimension()

#: Names of the dimensions mechanism files use, by SI text.
_NAMES = {
    "": "a dimensionless number",
    "m": "a length (m)",
    "kg": "a mass (kg)",
    "s": "a time (s)",
    "m^2": "an area (m^2)",
    "m^3": "a volume (m^3)",
    "m^4": "a second moment of area (m^4)",
    "kg*m/s^2": "a force (N)",
    "kg/s^2": "a force per length (N/m)",
    "kg/(m*s^2)": "a pressure (Pa)",
    "kg*m^2": "a moment of inertia (kg*m^2)",
    "kg*m^2/s^2": "a moment (N*m)",
    "kg/m^3": "a density (kg/m^3)",
    "1/s": "a frequency (1/s)",
}


#: Field units whose dimension is better known by another name.
_FIELD_NAMES = {"N*m/rad": "a torsional stiffness (N*m/rad)", "rad": "an angle (rad)"}


def describe_unit(unit: str) -> str:
    """What a field of SI unit ``unit`` expects, for messages: ``a length (m)``,
    ``an angle (rad)`` (``""``: a dimensionless number)."""
    return _FIELD_NAMES.get(unit.strip()) or Dimension.of(unit).describe()


# ------------------------------------------------------------------ conversion
def unit_si(text: str) -> tuple[float, Dimension]:
    """Factor to SI and dimension of a unit text.

    Parameters
    ----------
    text
        A unit as pint reads it: ``"mm"``, ``"GPa"``, ``"kN/m"``, ``"mm^4"``.

    Returns
    -------
    factor, dimension
        ``1 text`` = ``factor`` in SI base units, of ``dimension``.

    Raises
    ------
    UnitError
        If pint does not know the unit, or it has an offset (°C) or a
        dimension outside the SI base units.
    """
    return _cache(os.environ.get("XDG_CACHE_HOME"), os.environ.get("HOME")).get(text.strip())


def cache_file() -> Path | None:
    """``$XDG_CACHE_HOME/flexnet/units.json`` (``~/.cache`` when the variable
    is unset or not an absolute path), or None when there is no home folder."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        try:
            base = str(Path.home() / ".cache")
        except RuntimeError:
            return None
    return Path(base) / "flexnet" / "units.json"


class _UnitCache:
    """The conversions of one cache file: read once, extended on a miss."""

    def __init__(self, path: Path | None):
        self.path = path
        self.entries: dict[str, tuple[float, Dimension]] = self._read()

    def get(self, key: str) -> tuple[float, Dimension]:
        entry = self.entries.get(key)
        if entry is None:
            entry = self.entries[key] = _convert_with_pint(key)
            self._write()
        return entry

    def _read(self) -> dict[str, tuple[float, Dimension]]:
        if self.path is None:
            return {}
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            if data.get("format") != _CACHE_FORMAT or data.get("pint") != _pint_version():
                return {}
            return {key: _decode(value) for key, value in data["units"].items()}
        except Exception:  # a missing, partial or foreign file is a cold cache
            return {}

    def _write(self) -> None:
        if self.path is None:
            return
        data = {
            "format": _CACHE_FORMAT,
            "pint": _pint_version(),
            "units": {
                key: [factor, [str(e) for e in dim.exponents]] for key, (factor, dim) in self.entries.items()
            },
        }
        temporary = None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(
                "w", dir=self.path.parent, prefix=".units-", suffix=".tmp", delete=False, encoding="utf-8"
            ) as out:
                temporary = out.name
                json.dump(data, out)
            os.replace(temporary, self.path)
        except OSError:  # a read-only or full disk: convert again next time
            if temporary is not None:
                Path(temporary).unlink(missing_ok=True)


def _decode(value) -> tuple[float, Dimension]:
    factor, exponents = value
    if not isinstance(factor, (int, float)) or len(exponents) != len(BASE_UNITS):
        raise ValueError("malformed cache entry")
    return float(factor), Dimension(tuple(_exact(Fraction(e)) for e in exponents))


@lru_cache(maxsize=8)
def _cache(xdg_cache_home: str | None, home: str | None) -> _UnitCache:
    """The cache of :func:`cache_file` (for these values of the variables it depends on)."""
    return _UnitCache(cache_file())


@lru_cache(maxsize=1)
def _pint_version() -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pint")
    except PackageNotFoundError:
        return None


@lru_cache(maxsize=1)
def _registry():
    import pint

    return pint.UnitRegistry()


def _convert_with_pint(text: str) -> tuple[float, Dimension]:
    try:
        registry = _registry()
    except ImportError:  # pragma: no cover - pint is a dependency
        raise UnitError("quantities with units need the `pint` package") from None
    try:
        unit = registry.parse_units(text)
        one = registry.Quantity(1.0, unit).to_base_units()
        zero = registry.Quantity(0.0, unit).to_base_units()
    except Exception as exc:  # pint raises many types for unknown units
        raise UnitError(f"unknown unit `{text}` ({type(exc).__name__})") from None
    if zero.magnitude != 0:
        raise UnitError(f"`{text}` is a unit with an offset (like °C); use an absolute unit such as K")
    exponents = dict(one.dimensionality)
    if set(exponents) - set(_PINT_BASES):
        raise UnitError(f"`{text}` is not made of the SI base units {', '.join(BASE_UNITS)}")
    factor = float(one.magnitude)
    if not (math.isfinite(factor) and factor > 0):
        raise UnitError(f"`{text}` converts to SI by {factor:g}, which is not usable")
    dimension = Dimension(
        tuple(_exact(Fraction(exponents.get(b, 0)).limit_denominator(1000)) for b in _PINT_BASES)
    )
    return factor, dimension
