"""Beam finite elements (OpenSeesPy): an independent check of the lumped model.

:mod:`~flexnet.checks.fe.parts` describes a mechanism as FE parts,
:mod:`~flexnet.checks.fe.model` builds the OpenSees model, in the plane or
in space (:mod:`~flexnet.checks.fe.spatial`: the geometry and mass of
spatial beams),
:mod:`~flexnet.checks.fe.statics` pushes it to its operating point,
:mod:`~flexnet.checks.fe.linear` linearizes it there,
:mod:`~flexnet.checks.fe.modes` takes its frequencies and zeros,
:mod:`~flexnet.checks.fe.compare` compares them with the lumped model and
:mod:`~flexnet.checks.fe.maps` makes CNMP maps of them.
"""

from flexnet.checks.fe.linear import (
    FELinear,
    consistent_beam_mass,
    coordinate_mass_matrix,
    coordinate_masses,
    linearize,
    mass_matrix,
    solve,
)
from flexnet.checks.fe.model import (
    AXIAL_STIFFNESS_RATIO,
    ELEMENTS_PER_BEAM,
    TIE_STIFFNESS_RATIO,
    FEModel,
    FEUnavailableError,
    FEUnsupportedError,
    build_fe_model,
    opensees,
    quiet,
)
from flexnet.checks.fe.parts import fe_parts
from flexnet.checks.fe.sizing import (
    FEBuckling,
    FERange,
    FERangeLimit,
    fe_buckling_factor,
    fe_load_deflection,
    fe_range,
    fe_stage_compliance,
    fe_stresses,
    stage_compliance,
)
from flexnet.checks.fe.statics import (
    LOAD_STEPS,
    FEBeamForces,
    FEState,
    beam_forces,
    solve_operating_point,
    tangent_stiffness,
)

__all__ = [
    "AXIAL_STIFFNESS_RATIO",
    "ELEMENTS_PER_BEAM",
    "FEModel",
    "FEUnavailableError",
    "FEUnsupportedError",
    "TIE_STIFFNESS_RATIO",
    "build_fe_model",
    "opensees",
    "quiet",
    "FELinear",
    "consistent_beam_mass",
    "coordinate_masses",
    "coordinate_mass_matrix",
    "linearize",
    "mass_matrix",
    "solve",
    "FEState",
    "FEBeamForces",
    "beam_forces",
    "LOAD_STEPS",
    "solve_operating_point",
    "tangent_stiffness",
    "fe_parts",
    "FEBuckling",
    "FERange",
    "FERangeLimit",
    "fe_buckling_factor",
    "fe_load_deflection",
    "fe_range",
    "fe_stage_compliance",
    "fe_stresses",
    "stage_compliance",
]
