"""The section and material of real beams, as a file gives them: shared by the
``beam`` element and by parallelograms and DPFMs of ``model: beams``."""

from __future__ import annotations

from pydantic import Field

from flexnet.format.schema import Number, Spec

__all__ = ["SectionSpec"]


class SectionSpec(Spec):
    """The section and material of real beams (``thickness``, ``height``, ``modulus``, ``density``)."""

    thickness: Number | None = Field(default=None, description="In-plane beam thickness T [m].")
    height: Number | None = Field(default=None, description="Out-of-plane beam height H [m].")
    modulus: Number | None = Field(
        default=None, description="Young's modulus E [Pa], for bending and stretching."
    )
    density: Number = Field(default=0.0, description="Beam density [kg/m^3] (0: massless beams).")
