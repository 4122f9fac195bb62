"""The SI unit of every quantity of a mechanism and its linear model, for labels.

flexnet computes in SI.  A coordinate ``STAGE.x`` or ``STAGE.y`` is a
displacement [m], ``STAGE.theta`` a rotation [rad]; the generalized force on
it is a force [N] or a moment [N m].  An input is a force [N], or a moment
[N m] with ``direction: theta``; an output a displacement [m], or a rotation
[rad] with ``direction: theta``.  So a channel's unit is its output's over its
input's (m/N, rad/(N m), rad/N, m/(N m)); the residues bᵢ of
G(s) = Σ bᵢ/(s² + ωᵢ²) carry the channel's unit over s²; an entry of M or K
between two coordinates carries kg or N/m times the lengths that turn their
rotations into displacements (kg m, kg m², N, N m/rad).

:class:`Units` knows which channels of one mechanism are rotational and
answers for all of them; the functions below it answer for coordinates.  Unit
texts are plain (``"N m"``, ``"rad/(N m s^2)"``); :func:`key_suffix` turns one
into the suffix of a JSON key (``rad_per_n_m``).  How values are scaled for a
person (mm, mrad) is presentation: :mod:`flexnet.viz.display`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from flexnet.format.schema import MechanismSpec
    from flexnet.format.units import Dimension
    from flexnet.model.graph import MechanismData

__all__ = [
    "TRANSLATION",
    "ROTATION",
    "FORCE",
    "MOMENT",
    "is_rotation",
    "coordinate_unit",
    "load_unit",
    "quotient",
    "per_second_squared",
    "mass_unit",
    "stiffness_unit",
    "mass_normalized_unit",
    "key_suffix",
    "split_coordinates",
    "Units",
]

#: Units of a translation, a rotation, a force and a moment.
TRANSLATION, ROTATION, FORCE, MOMENT = "m", "rad", "N", "N m"

V = TypeVar("V")


#: The suffixes of rotation coordinates: θ in the plane, rx, ry, rz in space.
ROTATION_AXES = ("theta", "rx", "ry", "rz")


def is_rotation(coordinate: str) -> bool:
    """True for a rotation coordinate (``STAGE.theta``; ``STAGE.rx .ry .rz`` in space)."""
    return coordinate.rpartition(".")[2] in ROTATION_AXES


def coordinate_unit(coordinate: str) -> str:
    """``"rad"`` for a rotation (``STAGE.theta``, ``.rx``, ``.ry``, ``.rz``), ``"m"`` for a translation."""
    return ROTATION if is_rotation(coordinate) else TRANSLATION


def load_unit(coordinate: str) -> str:
    """The unit of the generalized force on ``coordinate``: ``"N m"`` on a rotation, else ``"N"``."""
    return MOMENT if is_rotation(coordinate) else FORCE


def quotient(numerator: str, denominator: str) -> str:
    """``numerator/denominator``, the denominator in parentheses when it is a product.

    >>> quotient("m", "N"), quotient("rad", "N m")
    ('m/N', 'rad/(N m)')
    """
    return f"{numerator}/({denominator})" if " " in denominator else f"{numerator}/{denominator}"


def per_second_squared(unit: str) -> str:
    """``unit`` over s² (a quotient ``a/b`` becomes ``a/(b s^2)``).

    >>> per_second_squared("m/N"), per_second_squared("rad/(N m)")
    ('m/(N s^2)', 'rad/(N m s^2)')
    """
    numerator, _, denominator = unit.partition("/")
    if not denominator:
        return f"{numerator}/s^2"
    return f"{numerator}/({denominator.strip('()')} s^2)"


def mass_unit(a: str, b: str) -> str:
    """The unit of the entry of M between coordinates ``a`` and ``b``: kg, kg m or kg m^2."""
    return {0: "kg", 1: "kg m", 2: "kg m^2"}[is_rotation(a) + is_rotation(b)]


def stiffness_unit(a: str, b: str) -> str:
    """The unit of the entry of K between coordinates ``a`` and ``b``: N/m, N (= N m/m =
    N/rad) between a translation and a rotation, N m/rad between rotations."""
    return {0: "N/m", 1: "N", 2: "N m/rad"}[is_rotation(a) + is_rotation(b)]


def mass_normalized_unit(coordinate: str) -> str:
    """The unit of a mass-normalized mode shape's entry (φᵀMφ = 1, modal coordinate
    in m sqrt(kg)): 1/sqrt(kg) on a translation, rad/(m sqrt(kg)) on a rotation."""
    return "rad/(m sqrt(kg))" if is_rotation(coordinate) else "1/sqrt(kg)"


def key_suffix(unit: str) -> str:
    """A unit text as the suffix of a JSON key.

    >>> key_suffix("m/N"), key_suffix("rad/(N m)"), key_suffix("N m")
    ('m_per_n', 'rad_per_n_m', 'n_m')
    >>> key_suffix("kg m^2"), key_suffix("N m/rad")
    ('kg_m2', 'n_m_per_rad')
    """
    text = unit.lower().replace("(", "").replace(")", "").replace("^", "")
    return "_per_".join(part.strip().replace(" ", "_") for part in text.split("/"))


def split_coordinates(values: Mapping[str, V]) -> tuple[dict[str, V], dict[str, V]]:
    """``values`` by coordinate, split into (translations, rotations), each in the given order."""
    translations = {c: v for c, v in values.items() if not is_rotation(c)}
    rotations = {c: v for c, v in values.items() if is_rotation(c)}
    return translations, rotations


@dataclass(frozen=True)
class Units:
    """The units of one mechanism's channels, holding loads and parameters.

    Built by :meth:`of` from the file (``Mechanism.units``, ``LinearModel.units``);
    the default knows no rotational channel (every input a force, every output
    a displacement).

    Attributes
    ----------
    moments
        Inputs that are moments (``direction: theta``).
    rotations
        Outputs that are rotations (``direction: theta``).
    held_by_moments
        Prescribed coordinates held by a moment (their own ``STAGE.theta``, or
        an input that is a moment).
    angles
        Parameters that prescribe a rotation (dimensionless parameters in the
        value of a prescribed ``STAGE.theta``).
    parameters
        Each parameter's dimension (None where no use fixes it), from the
        file's dimensional analysis.
    """

    moments: frozenset[str] = frozenset()
    rotations: frozenset[str] = frozenset()
    held_by_moments: frozenset[str] = frozenset()
    angles: frozenset[str] = frozenset()
    parameters: Mapping[str, Dimension | None] = field(default_factory=dict, compare=False, hash=False)

    @classmethod
    def of(cls, data: MechanismData, spec: MechanismSpec | None = None) -> Units:
        """The units of a built mechanism (``spec``, the file as written, tells the angles)."""
        from flexnet.format.expressions import names_in

        angles: set[str] = set()
        for p in spec.operating_point.prescribed if spec is not None else ():
            if is_rotation(p.coordinate):
                angles |= {
                    name
                    for name in names_in(p.value)
                    if (dimension := data.parameter_dimensions.get(name)) is None or dimension.dimensionless
                }
        return cls(
            moments=frozenset(n for n, ch in data.inputs.items() if ch.rotational),
            rotations=frozenset(n for n, ch in data.outputs.items() if ch.rotational),
            held_by_moments=frozenset(p.coordinate for p in data.prescribed if p.holder.rotational),
            angles=frozenset(angles),
            parameters=dict(data.parameter_dimensions),
        )

    coordinate = staticmethod(coordinate_unit)
    mass = staticmethod(mass_unit)
    stiffness = staticmethod(stiffness_unit)

    def input(self, name: str) -> str:
        """``"N m"`` for a moment input, ``"N"`` for a force."""
        return MOMENT if name in self.moments else FORCE

    def output(self, name: str) -> str:
        """``"rad"`` for a rotation output, ``"m"`` for a displacement."""
        return ROTATION if name in self.rotations else TRANSLATION

    def channel(self, input: str, output: str) -> str:
        """The unit of the channel ``input`` → ``output``: m/N, rad/(N m), rad/N or m/(N m)."""
        return quotient(self.output(output), self.input(input))

    def residue(self, input: str, output: str) -> str:
        """The unit of the modal residues of the channel: its unit over s² (rad/(N m s^2) …)."""
        return per_second_squared(self.channel(input, output))

    def channels(self, inputs: str | Iterable[str], outputs: str | Iterable[str]) -> list[list[str]]:
        """The unit of every entry of a transfer matrix, ``[output][input]`` (a name: one channel)."""
        inputs = [inputs] if isinstance(inputs, str) else list(inputs)
        outputs = [outputs] if isinstance(outputs, str) else list(outputs)
        return [[self.channel(i, o) for i in inputs] for o in outputs]

    def holding(self, coordinate: str) -> str:
        """The unit of the force holding a prescribed ``coordinate``: ``"N m"`` for a moment."""
        return MOMENT if coordinate in self.held_by_moments else FORCE

    def split_holding(self, values: Mapping[str, V]) -> tuple[dict[str, V], dict[str, V]]:
        """Holding forces by prescribed coordinate, split into (forces [N], moments [N m])."""
        forces = {c: v for c, v in values.items() if c not in self.held_by_moments}
        moments = {c: v for c, v in values.items() if c in self.held_by_moments}
        return forces, moments

    def parameter(self, name: str) -> str | None:
        """A parameter's SI unit: ``"rad"`` for one that prescribes a rotation, else
        the unit of its dimension (``"kg*m^2"``, ``""`` when dimensionless), None
        where no use of it fixes its dimension."""
        if name in self.angles:
            return ROTATION
        dimension = self.parameters.get(name)
        return None if dimension is None else dimension.unit
