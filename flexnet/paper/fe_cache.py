"""The finite-element results shipped with flexnet (package data in ``flexnet/paper/cached``).

Beam finite-element runs take minutes and need OpenSeesPy, so the report
quotes cached results: each file records its settings, the package versions,
when it was computed, how long it took and the command that regenerates it.
"""

from __future__ import annotations

import json
from importlib import resources

__all__ = ["cached_data", "cached_cnmp_map", "provenance", "FE_CNMP_MAP", "FE_TABLE1"]

#: The FE CNMP map of the SR4DOF (written by benchmarks/fe_cnmp_map.py).
FE_CNMP_MAP = "fe_cnmp_sr4dof.json"
#: The FE Table 1 of the SR4DOF with beam mass (written by benchmarks/fe_table1.py).
FE_TABLE1 = "fe_table1_sr4dof.json"


def cached_data(name: str) -> dict:
    """The JSON file ``name`` of FE results shipped in ``flexnet/paper/cached``."""
    return json.loads(resources.files("flexnet.paper").joinpath("cached", name).read_text(encoding="utf-8"))


def cached_cnmp_map() -> dict:
    """The cached FE CNMP map of the SR4DOF, channel P → X1 (:data:`FE_CNMP_MAP`):
    settings, every point's FE and lumped CNMP counts and band zeros [Hz], the
    refined band edges, the disagreements, the wall time it took [s] and how to
    regenerate it.  Read it instead of recomputing (several minutes)."""
    return cached_data(FE_CNMP_MAP)


def provenance(cache: dict, regenerate: str | None = None) -> dict:
    """Where a cached result the report quotes comes from: that it is cached, the
    command that regenerates it (``regenerate``, or the cache's own), when it was
    computed (UTC) and how long it took [s]."""
    return {
        "cached": True,
        "regenerate": regenerate or cache["regenerate"],
        "computed": cache.get("computed_utc"),
        "wall_time_s": cache.get("wall_time_s"),
    }
