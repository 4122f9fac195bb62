"""Old module paths of flexnet, forwarded to their new homes with a DeprecationWarning.

flexnet's modules were regrouped into one subpackage per family (format,
model, analysis, studies, checks, paper, viz, cli; docs/architecture.md).  The
paths of the flat layout keep working for now: ``import flexnet.linear`` or
``from flexnet.sweep import sweep`` gives the objects of
:mod:`flexnet.model.linear` and :mod:`flexnet.studies.sweep`, and warns once
per old module.  Names that left a package which still exists
(``flexnet.studies.table2_phase_drops``) are forwarded by that package's
``__getattr__`` through :func:`moved_attribute`.

This module sits outside the layers: it imports nothing of flexnet until an
old path is used, and it will go when the old paths do.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

#: Old module → the module that now holds its names (None: split, see :data:`MOVED_NAMES`).
MOVED_MODULES: dict[str, str | None] = {
    "flexnet.cnmp_physics": "flexnet.analysis.cnmp_physics",
    "flexnet.commands": "flexnet.cli",
    "flexnet.commands.authoring": "flexnet.cli.authoring",
    "flexnet.commands.control": "flexnet.cli.control",
    "flexnet.commands.dynamics": "flexnet.cli.dynamics",
    "flexnet.commands.fe_check": "flexnet.cli.fe_check",
    "flexnet.commands.report": "flexnet.cli.report",
    "flexnet.commands.structure": "flexnet.cli.structure",
    "flexnet.commands.studies": "flexnet.cli.studies",
    "flexnet.commands.symbolic": "flexnet.cli.symbolic",
    "flexnet.control_figures": "flexnet.viz.control_figures",
    "flexnet.dimensions": "flexnet.format.dimensions",
    "flexnet.display": "flexnet.viz.display",
    "flexnet.drawing": "flexnet.model.shapes",
    "flexnet.elements": "flexnet.model.elements",
    "flexnet.elements.base": "flexnet.model.elements.base",
    "flexnet.elements.beam": "flexnet.model.elements.beam",
    "flexnet.elements.parallelogram": "flexnet.model.elements.parallelogram",
    "flexnet.elements.spring": "flexnet.model.elements.spring",
    "flexnet.elimination": "flexnet.model.elimination",
    "flexnet.expressions": "flexnet.format.expressions",
    "flexnet.extras": "flexnet.errors",
    "flexnet.fe": None,
    "flexnet.fe_compare": "flexnet.checks.fe.compare",
    "flexnet.fe_maps": "flexnet.checks.fe.maps",
    "flexnet.fe_modes": "flexnet.checks.fe.modes",
    "flexnet.fedata": "flexnet.model.fe_description",
    "flexnet.figures": "flexnet.viz.figures",
    "flexnet.graph": "flexnet.model.graph",
    "flexnet.jsonable": "flexnet.viz.jsonable",
    "flexnet.kinematics": "flexnet.model.kinematics",
    "flexnet.library": "flexnet.format.library",
    "flexnet.limits": "flexnet.analysis.limits",
    "flexnet.linear": "flexnet.model.linear",
    "flexnet.mechanism": "flexnet.model.mechanism",
    "flexnet.onset_study": "flexnet.studies.onset",
    "flexnet.plots": "flexnet.viz.drawing",
    "flexnet.report": None,
    "flexnet.report_beyond": "flexnet.paper.beyond",
    "flexnet.schema": "flexnet.format.schema",
    "flexnet.source": "flexnet.format.source",
    "flexnet.statics": "flexnet.model.statics",
    "flexnet.sweep": "flexnet.studies.sweep",
    "flexnet.sweep.batched": "flexnet.studies.sweep.batched",
    "flexnet.sweep.driver": "flexnet.studies.sweep.driver",
    "flexnet.sweep.results": "flexnet.studies.sweep.results",
    "flexnet.sweep.roles": "flexnet.studies.sweep.roles",
    "flexnet.symbolic": "flexnet.checks.symbolic",
    "flexnet.testing": "flexnet.checks.random_mechanisms",
    "flexnet.transmission": "flexnet.analysis.transmission",
    "flexnet.units": "flexnet.format.units",
}

#: Old module → {name: "new.module:name"} where a name did not go with the rest.
MOVED_NAMES: dict[str, dict[str, str]] = {
    "flexnet.fe": {
        "AXIAL_STIFFNESS_RATIO": "flexnet.checks.fe.model:AXIAL_STIFFNESS_RATIO",
        "ELEMENTS_PER_BEAM": "flexnet.checks.fe.model:ELEMENTS_PER_BEAM",
        "FELinear": "flexnet.checks.fe.linear:FELinear",
        "FEModel": "flexnet.checks.fe.model:FEModel",
        "FEState": "flexnet.checks.fe.statics:FEState",
        "FEUnavailableError": "flexnet.checks.fe.model:FEUnavailableError",
        "FEUnsupportedError": "flexnet.checks.fe.model:FEUnsupportedError",
        "LOAD_STEPS": "flexnet.checks.fe.statics:LOAD_STEPS",
        "TIE_STIFFNESS_RATIO": "flexnet.checks.fe.model:TIE_STIFFNESS_RATIO",
        "build_fe_model": "flexnet.checks.fe.model:build_fe_model",
        "consistent_beam_mass": "flexnet.checks.fe.linear:consistent_beam_mass",
        "coordinate_masses": "flexnet.checks.fe.linear:coordinate_masses",
        "fe_parts": "flexnet.checks.fe.parts:fe_parts",
        "linearize": "flexnet.checks.fe.linear:linearize",
        "mass_matrix": "flexnet.checks.fe.linear:mass_matrix",
        "opensees": "flexnet.checks.fe.model:opensees",
        "quiet": "flexnet.checks.fe.model:quiet",
        "solve": "flexnet.checks.fe.linear:solve",
        "solve_operating_point": "flexnet.checks.fe.statics:solve_operating_point",
        "tangent_stiffness": "flexnet.checks.fe.statics:tangent_stiffness",
    },
    "flexnet.fe_maps": {
        "CACHED_MAP": "flexnet.paper.fe_cache:FE_CNMP_MAP",
        "cached_cnmp_map": "flexnet.paper.fe_cache:cached_cnmp_map",
    },
    "flexnet.onset_study": {
        "path_mechanism": "flexnet.checks.random_mechanisms:random_path",
        "run_path": "flexnet.checks.random_mechanisms:random_trial",
    },
    "flexnet.report": {
        "FIG6_GRID": "flexnet.paper.reproduce:FIG6_GRID",
        "Report": "flexnet.viz.report:Report",
        "ReportFolderError": "flexnet.viz.report:ReportFolderError",
        "Section": "flexnet.studies.findings:Section",
        "beyond_the_paper": "flexnet.paper.reproduce:beyond_the_paper",
        "bode_cases_section": "flexnet.paper.reproduce:bode_cases_section",
        "check_folder": "flexnet.viz.report:check_folder",
        "cnmp_map_section": "flexnet.paper.reproduce:cnmp_map_section",
        "dof_section": "flexnet.studies.mechanism_report:dof_section",
        "figure_html": "flexnet.viz.report:figure_html",
        "mechanism_report": "flexnet.studies.mechanism_report:mechanism_report",
        "mode_shapes_section": "flexnet.paper.reproduce:mode_shapes_section",
        "plain_text": "flexnet.viz.report:plain_text",
        "reproduce": "flexnet.paper.reproduce:reproduce",
        "table1_section": "flexnet.paper.reproduce:table1_section",
        "table2_section": "flexnet.paper.reproduce:table2_section",
        "table_html": "flexnet.viz.report:table_html",
        "veering_section": "flexnet.paper.reproduce:veering_section",
    },
    "flexnet.schema": {
        "json_schema": "flexnet.model.mechanism:file_schema",
        "validate": "flexnet.model.mechanism:validate_file",
        "BeamElementSpec": "flexnet.model.elements.beam:BeamElementSpec",
        "BeamSpec": "flexnet.model.elements.parallelogram:BeamSpec",
        "DPFMSpec": "flexnet.model.elements.parallelogram:DPFMSpec",
        "ParallelogramSpec": "flexnet.model.elements.parallelogram:ParallelogramSpec",
        "SpringSpec": "flexnet.model.elements.spring:SpringSpec",
    },
    "flexnet.testing": {
        "KINDS": "flexnet.checks.random_mechanisms:KINDS",
    },
    "flexnet.report_beyond": {
        "FE_TABLE1": "flexnet.paper.fe_cache:FE_TABLE1",
        "cached_data": "flexnet.paper.fe_cache:cached_data",
    },
}

#: Names that left a package which keeps its path: package → {name: "new.module:name"}.
MOVED_ATTRIBUTES: dict[str, dict[str, str]] = {
    "flexnet.studies": {
        "Table2Result": "flexnet.paper.table2:Table2Result",
        "table2_phase_drops": "flexnet.paper.table2:table2_phase_drops",
    },
    "flexnet.cli": {
        "UsageError": "flexnet.cli.common:UsageError",
        "bare_si_note": "flexnet.cli.options:bare_si_note",
        "build_parser": "flexnet.cli.app:build_parser",
        "command": "flexnet.cli.common:command",
        "emit": "flexnet.cli.common:emit",
        "flag_number": "flexnet.cli.options:flag_number",
        "load_from_args": "flexnet.cli.options:load_from_args",
        "note": "flexnet.cli.common:note",
    },
}


def _resolve(location: str):
    module, _, name = location.partition(":")
    return getattr(importlib.import_module(module), name)


def _warn(old: str, new: str, stacklevel: int = 3) -> None:
    warnings.warn(
        f"{old} is deprecated; use {new} (see docs/architecture.md)", DeprecationWarning, stacklevel=3
    )


class _Forward(types.ModuleType):
    """An old module: its attributes are looked up in their new homes."""

    def __getattr__(self, name: str):
        old = self.__name__
        location = MOVED_NAMES.get(old, {}).get(name)
        if location is None:
            target = MOVED_MODULES.get(old)
            if target is None or name.startswith("__"):
                raise AttributeError(f"module {old!r} has no attribute {name!r}")
            location = f"{target}:{name}"
        try:
            value = _resolve(location)
        except AttributeError:
            raise AttributeError(f"module {old!r} has no attribute {name!r}") from None
        setattr(self, name, value)
        return value

    def __dir__(self):
        target = MOVED_MODULES.get(self.__name__)
        names = set(MOVED_NAMES.get(self.__name__, {}))
        if target is not None:
            names |= set(dir(importlib.import_module(target)))
        return sorted(names)


class _Loader(importlib.abc.Loader):
    def create_module(self, spec):
        module = _Forward(spec.name)
        module.__path__ = []  # old packages (flexnet.sweep, flexnet.elements) had submodules
        return module

    def exec_module(self, module) -> None:
        target = MOVED_MODULES.get(module.__name__)
        if target is None:  # split: name the modules its names went to
            homes = sorted({location.partition(":")[0] for location in MOVED_NAMES[module.__name__].values()})
            target = ", ".join(homes)
        _warn(module.__name__, target)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED_MODULES:
            return importlib.machinery.ModuleSpec(fullname, _Loader())
        return None


def install() -> None:
    """Make the old module paths importable (idempotent)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())


def moved_attribute(package: str, name: str):
    """``name`` of ``package`` from its new home (for a package's ``__getattr__``)."""
    location = MOVED_ATTRIBUTES.get(package, {}).get(name)
    if location is None:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    _warn(f"{package}.{name}", location.replace(":", "."), stacklevel=4)
    value = _resolve(location)
    setattr(sys.modules[package], name, value)  # warn once
    return value
