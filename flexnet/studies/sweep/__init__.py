"""Batched parameter studies.

A sweep evaluates a channel's dynamics at many parameter points.  Points are
split by what they change:

* **structural** parameters (anything but stage masses: geometry,
  stiffnesses, the operating point) need a new operating point, velocity map
  C and stiffness K — solved once per distinct structural combination;
* **mass-only** parameters (referenced only by stage masses) change only
  M = Cᵀ diag(m) C, which is assembled for a whole chunk of points at once
  with numpy broadcasting.

Each chunk's eigenproblems and zero pencils are then solved by single batched
LAPACK calls (:func:`analyze_chunk`).  Chunks bound the memory and are the
unit of work of the backends (in-process, or Dask).

The package has one module per job: :mod:`~flexnet.studies.sweep.roles` (parameter
roles), :mod:`~flexnet.studies.sweep.batched` (the batched core),
:mod:`~flexnet.studies.sweep.results` (:class:`SweepResult` and its files) and
:mod:`~flexnet.studies.sweep.driver` (:func:`sweep`: chunks, backends, progress).
"""

from flexnet.studies.sweep.batched import (
    MEMORY_BUDGET_BYTES,
    ChannelGroup,
    analyze_chunk,
    analyze_stage_masses,
    assemble_masses,
    batched_modes,
    fields_from_stage_masses,
    mass_matrices,
    stage_masses,
)
from flexnet.studies.sweep.driver import SweepInterrupted, sweep
from flexnet.studies.sweep.results import SweepResult
from flexnet.studies.sweep.roles import grid_points, mass_only_parameters, operating_only_parameters

__all__ = [
    "SweepResult",
    "ChannelGroup",
    "sweep",
    "SweepInterrupted",
    "analyze_chunk",
    "mass_only_parameters",
    "operating_only_parameters",
    "grid_points",
    "stage_masses",
    "analyze_stage_masses",
    "assemble_masses",
    "batched_modes",
    "mass_matrices",
    "fields_from_stage_masses",
    "MEMORY_BUDGET_BYTES",
]
