"""The section and material of real beams, as a file gives them: shared by the
``beam`` element and by parallelograms and DPFMs of ``model: beams``."""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import Field

from flexnet.format.schema import Number, Spec

__all__ = ["SectionSpec", "BeamSection", "strength_of"]


class SectionSpec(Spec):
    """The section and material of real beams (``thickness``, ``height``, ``modulus``, ``density``, ``strength``)."""

    thickness: Number | None = Field(default=None, description="In-plane beam thickness T [m].")
    height: Number | None = Field(default=None, description="Out-of-plane beam height H [m].")
    modulus: Number | None = Field(
        default=None, description="Young's modulus E [Pa], for bending and stretching."
    )
    density: Number = Field(default=0.0, description="Beam density [kg/m^3] (0: massless beams).")
    strength: Number | None = Field(
        default=None,
        description="Allowed stress of the beams' material [Pa] (yield or fatigue strength): the limit "
        "`flexnet range` and the safety factor use; `--strength` overrides it.",
    )
    poisson: Number | None = Field(
        default=None,
        description="Poisson's ratio nu [-]: the shear modulus G = E/(2(1+nu)) of the beams' torsion "
        "in a file in space (or give `shear_modulus`).",
    )
    shear_modulus: Number | None = Field(
        default=None, description="Shear modulus G [Pa] of the beams' torsion in a file in space."
    )
    height_axis: tuple[Number, Number, Number] | None = Field(
        default=None,
        description="In space: the direction of the section's height H at rest (default +z); the "
        "thickness lies along height_axis x beam axis.",
    )


@dataclass(frozen=True)
class BeamSection:
    """The rectangular section of ``count`` equal beams and their bending modulus.

    Parameters
    ----------
    modulus
        The bending modulus E' [Pa] (E, or the plate modulus E/(1-ν²) of wide blades).
    thickness, height
        In-plane thickness T and out-of-plane height H of one beam [m].
    count
        Number of beams side by side.
    """

    modulus: float
    thickness: float
    height: float
    count: int = 1

    @property
    def inertia(self) -> float:
        """Second moment of area of one beam, I = H T³/12 [m⁴]."""
        return self.height * self.thickness**3 / 12

    @property
    def area(self) -> float:
        """Section area of one beam, A = H T [m²]."""
        return self.height * self.thickness

    @property
    def fibre(self) -> float:
        """Distance of the outer fibre from the neutral axis, c = T/2 [m]."""
        return self.thickness / 2


def strength_of(spec: SectionSpec, path: str, ctx) -> float | None:
    """The entry's ``strength`` [Pa] (checked positive), or None when it gives none."""
    if spec.strength is None:
        return None
    return ctx.number(spec.strength, f"{path}.strength", "Pa", positive=True)
