"""Elements: the edges of a mechanism graph, and the physics each one owns.

Each element type of the file format is one module here: its element class
(the physics, :mod:`flexnet.model.elements.base` gives the interface), the
pydantic model of its file entry, and one :class:`~flexnet.model.elements.registry.ElementType`
registered in :mod:`flexnet.model.elements.registry` — the one place the rest
of flexnet learns of a type: the schema's tags and messages, default names,
``flexnet info``, the random mechanisms of the property tests and the
capabilities (drawing, beam finite elements, closed form, tolerance) all
come from it.  Importing this package registers the shipped types.
"""

from __future__ import annotations

from collections.abc import Callable

from flexnet.model.elements import registry
from flexnet.model.elements.base import (
    CAPABILITIES,
    ENDS,
    PLANE,
    POSE,
    SPACE,
    Element,
    Space,
    attachment_motion,
    relative_motion,
    rotation,
    space_of,
)
from flexnet.model.elements.beam import BEAM, SEGMENTS, Beam, BeamElementSpec, build_beam
from flexnet.model.elements.parallelogram import (
    ARC_LENGTH_COEFFICIENT,
    BEAM_MASS_AXIAL,
    BEAM_MASS_DEFLECTION,
    BEAM_MASS_TRANSVERSE,
    DPFM,
    PARALLELOGRAM,
    BeamSpec,
    DPFMSpec,
    FlexureSpec,
    Parallelogram,
    ParallelogramSpec,
    build_dpfm,
    build_parallelogram,
    normal_of,
)
from flexnet.model.elements.registry import ElementType, element_type, register, spec_models, types
from flexnet.model.elements.section import SectionSpec
from flexnet.model.elements.spring import SPRING, Spring, SpringSpec, build_spring

__all__ = [
    "Element",
    "Parallelogram",
    "Spring",
    "Beam",
    "ElementType",
    "registry",
    "register",
    "element_type",
    "types",
    "spec_models",
    "builder",
    "PARALLELOGRAM",
    "DPFM",
    "SPRING",
    "BEAM",
    "SHIPPED",
    "ParallelogramSpec",
    "DPFMSpec",
    "SpringSpec",
    "BeamElementSpec",
    "BeamSpec",
    "FlexureSpec",
    "SectionSpec",
    "CAPABILITIES",
    "Space",
    "PLANE",
    "SPACE",
    "space_of",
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
    "build_parallelogram",
    "build_dpfm",
    "build_spring",
    "build_beam",
]


#: The shipped element types, registered in this order (messages and the random
#: mechanisms list them so).  A new type is its module and one entry here.
SHIPPED = (PARALLELOGRAM, DPFM, SPRING, BEAM)
for _type in SHIPPED:
    register(_type)


def builder(kind: str) -> Callable:
    """The builder of element type ``kind`` (:attr:`ElementType.build`)."""
    return element_type(kind).build


def __getattr__(name: str):
    if name == "REGISTRY":  # the old tag → builder dict; the registry now holds ElementType descriptors
        import warnings

        warnings.warn(
            "flexnet.model.elements.REGISTRY is deprecated; use flexnet.model.elements.registry.types()",
            DeprecationWarning,
            stacklevel=2,
        )
        return {t.tag: t.build for t in types()}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
