"""The forces and stresses in the elements at a static state, and the
strength they are measured against.

Each element that supports ``stress`` gives its largest stress

    σ_max = max over its length and section of |N|/A + |M| c/I   [Pa]

(N the axial force [N], M the bending moment [N m], c the distance of the
outer fibre from the neutral axis [m], I the second moment of area [m⁴]):
a beam from its sub-elements' end forces, an ideal parallelogram from the
S-shape of its guided beams (:mod:`flexnet.model.elements.parallelogram`).
An element that does not know its section (an ideal parallelogram given by
its ``stiffness``, a spring) has σ_max = NaN: not known.

The strength [Pa] an element's stress is measured against comes, in this
order, from the caller (``flexnet range --strength``), the element's own
``strength`` field, or a file parameter named ``strength``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flexnet.model.kinematics import Assembly
from flexnet.model.statics import OperatingPoint

__all__ = ["ElementStress", "element_stresses", "smallest_safety_factor", "STRENGTH_PARAMETER"]

#: A file parameter of this name is the strength of every element that gives none.
STRENGTH_PARAMETER = "strength"


@dataclass(frozen=True)
class ElementStress:
    """An element's axial force and largest stress at a static state.

    Attributes
    ----------
    name, kind
        The element (a beam of a ``beams`` parallelogram is ``p.1``, ``p.2``).
    axial_force_n
        Axial force [N], tension positive (NaN: the element carries none).
    max_stress_pa
        The largest stress [Pa] (NaN: not known, the element has no section).
    strength_pa
        The allowed stress [Pa], or None when none is given.
    stressed
        Whether the element is one that carries a stress (beams and flexures);
        False for a spring, whose stress has no meaning.
    """

    name: str
    kind: str
    axial_force_n: float
    max_stress_pa: float
    strength_pa: float | None = None
    stressed: bool = True

    @property
    def known(self) -> bool:
        """True when the element's stress is known."""
        return math.isfinite(self.max_stress_pa)

    @property
    def safety_factor(self) -> float | None:
        """strength / σ_max [-] (inf for an unstressed element), or None when either is not known."""
        if self.strength_pa is None or not self.known:
            return None
        return self.strength_pa / self.max_stress_pa if self.max_stress_pa > 0 else math.inf


def element_stresses(
    assembly: Assembly, operating_point: OperatingPoint, strength: float | None = None
) -> dict[str, ElementStress]:
    """Every element's axial force [N] and largest stress [Pa] at ``operating_point``.

    ``strength`` [Pa] overrides every element's own (see the module notes).
    """
    stresses = assembly.element_stresses(operating_point.q, operating_point.multipliers)
    default = assembly.data.parameters.get(STRENGTH_PARAMETER)
    out = {}
    for element in assembly.elements:
        allowed = strength if strength is not None else element.strength
        if allowed is None and default is not None:
            allowed = float(default)
        out[element.name] = ElementStress(
            name=element.name,
            kind=element.kind,
            axial_force_n=float(operating_point.axial_forces.get(element.name, math.nan)),
            max_stress_pa=stresses[element.name],
            strength_pa=allowed,
            stressed="stress" in element.capabilities,
        )
    return out


def smallest_safety_factor(stresses: dict[str, ElementStress]) -> tuple[float, str] | None:
    """(strength/σ_max [-], element) of the element nearest its strength, or None
    when no element has both a known stress and a strength."""
    factors = [(s.safety_factor, s.name) for s in stresses.values() if s.safety_factor is not None]
    return min(factors) if factors else None
