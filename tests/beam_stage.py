"""The stage on two real beams (tests/data/beam_stage.yaml) at any orientation,
solved by flexnet's beam element and by the beam finite elements.

Shared by tests/test_fe_beam_element.py and benchmarks/fe_tables.py, which
records the figures in docs/validation-fe.md ("The beam element against beam
finite elements").

Rotating the whole mechanism by φ about the origin turns every stage
position, beam end and channel direction by R(φ).  A prescription cannot be
turned the same way (it names one global coordinate), so the rotated file
prescribes the global coordinate closest to the beams' transverse direction,
held by the transverse force F as before, at the value that the unrotated
solution (x₀, δ) of the same model has there: then the rotated equilibrium
is exactly the unrotated one turned by R(φ), and the frequencies, the
parasitic motions seen in the beams' frame and the rotation must not change.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

import flexnet

FILE = Path(__file__).resolve().parent / "data" / "beam_stage.yaml"
DATA = yaml.safe_load(FILE.read_text())
L = 0.0475
#: The orientations checked [degrees].
ORIENTATIONS = (0.0, 30.0, 90.0, 135.0, 210.0)


@dataclass
class Solution:
    """One model's answer: frequencies [Hz] and the stage's motion in the beams'
    frame, axial x [m], transverse y [m], rotation θ [rad]."""

    hz: np.ndarray
    x: float
    y: float
    theta: float


def _turn(point, c: float, s: float) -> list[str]:
    x, y = (f"({v})" for v in point)
    return [f"{x}*{c!r} - {y}*{s!r}", f"{x}*{s!r} + {y}*{c!r}"]


def text(push: float, degrees: float = 0.0, unrotated: Solution | None = None, **changes) -> str:
    """The mechanism file pushed to ``push`` × L across its beams, turned by ``degrees``.

    Turned files need the ``unrotated`` solution of the model they are for
    (module notes); ``changes`` replace fields of every beam (``segments``).
    """
    data = copy.deepcopy(DATA)
    data["parameters"]["push"] = float(push)
    for element in data["elements"]:
        element.update(changes)
    if degrees == 0.0:
        return yaml.safe_dump(data)
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    for stage in data["stages"].values():
        stage["position"] = _turn(stage["position"], c, s)
    for element in data["elements"]:
        element["start"], element["end"] = _turn(element["start"], c, s), _turn(element["end"], c, s)
    for group in ("inputs", "outputs"):
        for channel in data[group].values():
            dx, dy = channel["direction"]  # the file gives vectors
            channel["direction"] = [dx * c - dy * s, dx * s + dy * c]
    (prescribed,) = data["operating_point"]["prescribed"]
    x0, y0 = unrotated.x, unrotated.y
    if abs(s) > abs(c):
        prescribed["coordinate"], prescribed["value"] = "s.x", x0 * c - y0 * s
    else:
        prescribed["coordinate"], prescribed["value"] = "s.y", x0 * s + y0 * c
    return yaml.safe_dump(data)


def _in_beam_frame(hz, displacements, degrees: float) -> Solution:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    ux, uy = displacements["s.x"], displacements["s.y"]
    return Solution(np.asarray(hz), ux * c + uy * s, -ux * s + uy * c, displacements["s.theta"])


def lumped(push: float, degrees: float = 0.0, unrotated: Solution | None = None, **changes) -> Solution:
    """flexnet's beam element (8 corotational sub-elements per beam by default)."""
    from flexnet.analysis import modes

    mech = flexnet.loads(text(push, degrees, unrotated, **changes), name=str(FILE))
    hz = modes(mech.linearize()).frequencies_hz
    return _in_beam_frame(hz, mech.operating_point().displacements, degrees)


def finite_elements(push: float, degrees: float = 0.0, unrotated: Solution | None = None, elements: int = 32):
    """The beam finite elements (flexnet.checks.fe), ``elements`` per beam."""
    from flexnet.checks.fe import fe_parts, solve
    from flexnet.checks.fe.modes import lowest_modes

    mech = flexnet.loads(text(push, degrees, unrotated), name=str(FILE))
    state, lin = solve(fe_parts(mech), elements)
    hz = np.sqrt(lowest_modes(lin)[0]) / (2 * np.pi)
    return _in_beam_frame(hz, state.displacements, degrees)


def turned(solve, push: float, degrees: float, **options) -> Solution:
    """``solve`` (:func:`lumped` or :func:`finite_elements`) of the file turned by ``degrees``."""
    return solve(push, degrees, solve(push, **options), **options)
