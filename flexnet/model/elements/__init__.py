"""Elements: the edges of a mechanism graph, and the physics each one owns.

One registry maps the ``type`` of an entry under ``elements`` in a
mechanism file to the function that builds its elements; each element class
declares what it supports (:attr:`Element.supports`).  A new element type is
its class, its file-format model in :mod:`flexnet.format.schema`, and one entry
here.  See :mod:`flexnet.model.elements.base` for the interface.
"""

from __future__ import annotations

from collections.abc import Callable

from flexnet.model.elements.base import (
    CAPABILITIES,
    ENDS,
    POSE,
    Element,
    attachment_motion,
    relative_motion,
    rotation,
)
from flexnet.model.elements.beam import SEGMENTS, Beam, build_beam
from flexnet.model.elements.parallelogram import (
    ARC_LENGTH_COEFFICIENT,
    BEAM_MASS_AXIAL,
    BEAM_MASS_DEFLECTION,
    BEAM_MASS_TRANSVERSE,
    Parallelogram,
    build_dpfm,
    build_parallelogram,
    normal_of,
)
from flexnet.model.elements.spring import Spring, build_spring

__all__ = [
    "Element",
    "Parallelogram",
    "Spring",
    "Beam",
    "REGISTRY",
    "builder",
    "CAPABILITIES",
    "ARC_LENGTH_COEFFICIENT",
    "BEAM_MASS_AXIAL",
    "BEAM_MASS_TRANSVERSE",
    "BEAM_MASS_DEFLECTION",
    "SEGMENTS",
    "ENDS",
    "POSE",
    "normal_of",
    "rotation",
    "attachment_motion",
    "relative_motion",
]

#: File ``type`` → builder(spec, name, path, context) → elements.
REGISTRY: dict[str, Callable] = {
    "parallelogram": build_parallelogram,
    "dpfm": build_dpfm,
    "spring": build_spring,
    "beam": build_beam,
}


def builder(kind: str) -> Callable:
    """The builder registered for element type ``kind``."""
    return REGISTRY[kind]
