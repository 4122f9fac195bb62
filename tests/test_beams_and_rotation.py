"""Stages that rotate and flexures made of real beams (flexnet.model.elements.beam,
flexnet.model.elements.base): the element equations, the model they build, and
its invariances.

Reference figures of the stage on two beams are an independent corotational
beam finite-element model, recorded in docs/validation-fe.md ("A stage on
two real beams").
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import flexnet
from flexnet.analysis import modes
from flexnet.errors import FlexnetError
from flexnet.format.library import resolve
from flexnet.model.elements import Beam, Parallelogram, relative_motion

L, T, H, E, W = 0.0475, 0.625e-3, 25e-3, 69e9, 0.020
MASS, INERTIA = 0.1, 5e-5

STAGE_ON_TWO_BEAMS = """
name: stage-on-two-beams
parameters:
  L: 47.5 mm
  T: 0.625 mm
  H: 25 mm
  E: 69 GPa
  w: 20 mm
  push: 0.0
  angle: 0.0
stages:
  s: {mass: 0.1, inertia: 5e-5, position: [0, 0]}
elements:
  - {type: beam, name: top, from: ground, to: s, start: ["-L", "w/2"], end: [0, "w/2"], thickness: T, height: H, modulus: E}
  - {type: beam, name: bottom, from: ground, to: s, start: ["-L", "-w/2"], end: [0, "-w/2"], thickness: T, height: H, modulus: E}
inputs:
  F: {stage: s, direction: +y}
  M: {stage: s, direction: theta}
outputs:
  Y: {stage: s, direction: +y}
  yaw: {stage: s, direction: theta}
operating_point:
  prescribed:
    - {coordinate: s.y, value: "push*L"}
"""

#: Independent corotational FE (docs/validation-fe.md): s.y/L → frequencies
#: [Hz] (transverse, then the rotation and the axial mode), s.x [m], s.θ [rad].
REFERENCE = {
    0.0: ((44.596, 1517.47, 3390.96), 0.0, 0.0),
    0.05: ((44.655, 1357.54, 3037.30), -71.04e-6, 122.05e-6),
    0.10: ((44.829, 1071.02, 2406.74), -284.9e-6, 393.6e-6),
}


def _stage_on_two_beams(**params) -> flexnet.Mechanism:
    return flexnet.loads(STAGE_ON_TWO_BEAMS, name="stage-on-two-beams", **params)


# --- element equations ---------------------------------------------------------------


def _finite_difference(f, P: np.ndarray, h: float) -> np.ndarray:
    """Central differences of f (…) over the pose components of P (6,)."""
    cols = [(f(P + h * e) - f(P - h * e)) / (2 * h) for e in np.eye(6)]
    return np.stack(cols, axis=-1)


def _beam_on_rotating_stages() -> Beam:
    return Beam(
        "b", "A", "B", start=np.array([0.01, 0.02]), end=np.array([0.05, 0.035]), thickness=T, height=H,
        modulus=E, arm_a=np.array([0.01, -0.005]), arm_b=np.array([-0.02, 0.01]),
    )  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_beam_forces_and_tangent_are_the_derivatives_of_its_energy(seed):
    rng = np.random.default_rng(seed)
    beam = _beam_on_rotating_stages()
    P = np.concatenate(
        [rng.normal(0, 2e-3, 2), rng.normal(0, 0.03, 1), rng.normal(0, 2e-3, 2), rng.normal(0, 0.03, 1)]
    )
    gradient = beam.energy_gradient(P)
    # central differences of a condensed chain: truncation ~h², roundoff ~ε·V/h
    np.testing.assert_allclose(
        gradient, _finite_difference(beam.energy, P, 1e-7), rtol=1e-5, atol=1e-6 * np.abs(gradient).max()
    )
    hessian = beam.energy_hessian(P)
    np.testing.assert_allclose(hessian, hessian.T, atol=1e-9 * np.abs(hessian).max())
    numeric = _finite_difference(beam.energy_gradient, P, 1e-8)
    np.testing.assert_allclose(hessian, numeric, rtol=1e-5, atol=1e-6 * np.abs(hessian).max())


def test_a_rigid_motion_of_both_stages_strains_no_beam():
    beam = _beam_on_rotating_stages()
    # rotate both stages by 0.3 rad about the origin of the plane: each stage's
    # reference point (attachment minus arm) moves on the same rigid motion
    theta, c, s = 0.3, np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s], [s, c]])
    poses = []
    for point, arm in ((beam.start, beam.arm_a), (beam.end, beam.arm_b)):
        reference = point - arm
        poses += [*(R @ reference - reference), theta]
    P = np.array(poses)
    assert abs(beam.energy(P)) < 1e-12 * beam.axial_stiffness * L
    np.testing.assert_allclose(beam.energy_gradient(P), 0.0, atol=1e-9)


def test_relative_motion_has_the_derivatives_it_states():
    rng = np.random.default_rng(4)
    P = rng.normal(0, 0.2, (3, 6))
    arms, span = rng.normal(0, 0.02, (2, 3, 2)), rng.normal(0, 0.05, (3, 2))
    for in_frame_a in (False, True):
        r, J, Hs = relative_motion(P, arms[0], arms[1], span, in_frame_a)
        h = 1e-6
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            rp, Jp, _ = relative_motion(P + e, arms[0], arms[1], span, in_frame_a)
            rm, Jm, _ = relative_motion(P - e, arms[0], arms[1], span, in_frame_a)
            np.testing.assert_allclose(J[:, :, k], (rp - rm) / (2 * h), atol=1e-9)
            np.testing.assert_allclose(Hs[:, :, :, k], (Jp - Jm) / (2 * h), atol=1e-8)


def test_ideal_parallelogram_holds_the_rotation_of_a_rotating_stage():
    p = Parallelogram("p", "A", "B", direction=np.array([1.0, 0.0]), length=L, stiffness=8826.0,
                      holds_rotation=True, arm_a=np.array([0.0, 0.01]), arm_b=np.array([0.02, 0.0]))  # fmt: skip
    P = np.array([1e-4, 2e-3, 0.01, -3e-5, 4e-3, 0.012])
    g = p.constraint(P)
    assert g.shape == (2,) and g[1] == pytest.approx(0.002)
    np.testing.assert_allclose(p.constraint_jacobian(P), _finite_difference(p.constraint, P, 1e-7), atol=1e-8)


# --- the model they build -----------------------------------------------------------


def test_stage_on_two_beams_has_three_modes_with_exact_beam_stiffness_at_rest():
    mech = _stage_on_two_beams()
    assert mech.coordinates == ["s.x", "s.y", "s.theta"] and mech.dof == 3
    model = mech.linearize()
    # two clamped beams of Euler-Bernoulli theory, ends at (0, ±w/2) on the stage
    EI, EA = E * H * T**3 / 12, E * H * T
    K = np.zeros((3, 3))
    for side in (1, -1):
        arm = side * W / 2
        k_end = np.array(
            [[EA / L, 0, 0], [0, 12 * EI / L**3, -6 * EI / L**2], [0, -6 * EI / L**2, 4 * EI / L]]
        )
        T_end = np.array([[1, 0, -arm], [0, 1, 0], [0, 0, 1]])  # end (x, y, θ) from the stage's
        K += T_end.T @ k_end @ T_end
    np.testing.assert_allclose(model.K, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(model.M, np.diag([MASS, MASS, INERTIA]))


@pytest.mark.parametrize("push", sorted(REFERENCE))
def test_stage_on_two_beams_agrees_with_beam_finite_elements(push):
    model = _stage_on_two_beams(push=push).linearize()
    frequencies = np.sort(modes(model).frequencies_hz)
    reference, x, theta = REFERENCE[push]
    # docs/validation-fe.md: within 0.06 % in frequency (the goal: 0.1 %)
    np.testing.assert_allclose(frequencies, reference, rtol=1e-3)
    state = model.operating_point.displacements
    if push:
        # the reference's 16-element mesh shortens the beams 0.33 % too little
        # ((1/1.2)(1/16)²); the parasitic rotation it resolves to 0.1 %
        assert state["s.x"] == pytest.approx(x, rel=5e-3)
        assert state["s.theta"] == pytest.approx(theta, rel=2e-3)


def _loaded_stage(degrees: float, force: float) -> flexnet.Mechanism:
    """The stage on two beams turned by ``degrees`` about the origin, pushed
    across its beams by a constant ``force`` [N] (no prescription)."""
    a = np.radians(degrees)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    start, end = (R @ np.array([-L, W / 2]), R @ np.array([0.0, W / 2]))
    start2, end2 = (R @ np.array([-L, -W / 2]), R @ np.array([0.0, -W / 2]))
    normal = R @ np.array([0.0, 1.0])
    beam = "thickness: 0.625 mm, height: 25 mm, modulus: 69 GPa"
    text = f"""
stages:
  s: {{mass: 0.1, inertia: 5e-5, position: [0, 0]}}
elements:
  - {{type: beam, from: ground, to: s, start: {start.tolist()}, end: {end.tolist()}, {beam}}}
  - {{type: beam, from: ground, to: s, start: {start2.tolist()}, end: {end2.tolist()}, {beam}}}
operating_point:
  loads:
    - {{stage: s, direction: {normal.tolist()}, force: {force!r}}}
"""
    return flexnet.loads(text, name=f"turned-{degrees}")


@pytest.mark.parametrize("degrees", [30.0, 135.0, 210.0])
def test_a_rotated_mechanism_has_the_same_frequencies_and_rotated_parasitic_motion(degrees):
    force = _stage_on_two_beams(push=0.05).operating_point().holding_forces["s.y"]
    reference = _loaded_stage(0.0, force).linearize()
    turned = _loaded_stage(degrees, force).linearize()
    # the model is frame-independent to roundoff of the Newton solution (1e-10 L)
    np.testing.assert_allclose(modes(turned).frequencies_hz, modes(reference).frequencies_hz, rtol=1e-8)
    a = np.radians(degrees)
    state, ref = turned.operating_point.displacements, reference.operating_point.displacements
    along = np.cos(a) * state["s.x"] + np.sin(a) * state["s.y"]  # along the turned beams
    assert along == pytest.approx(ref["s.x"], rel=1e-7)
    assert state["s.theta"] == pytest.approx(ref["s.theta"], rel=1e-7)
    assert ref["s.y"] == pytest.approx(0.05 * L, rel=1e-6)


def _written_out(data: dict) -> dict:
    """The file with every `model: beams` parallelogram replaced by its two `beam`
    entries, following the geometry rule of the file format (docs/yaml-reference.md):
    beams along `direction`, `length` long, at ±separation/2 along the normal, their
    `to` ends centred on the `to` stage's position."""
    axis = {"+x": ("1", "0"), "-x": ("-1", "0"), "+y": ("0", "1"), "-y": ("0", "-1")}
    out = []
    for entry in data["elements"]:
        if entry.get("model") != "beams":
            out.append(entry)
            continue
        dx, dy = axis[entry["direction"]]
        px, py = (f"({v})" for v in data["stages"][entry["to"]]["position"])
        length, sep = entry["length"], entry["separation"]
        for k, side in ((1, "+1"), (2, "-1")):
            # normal n = (-dy, dx); end = P_to + side·sep/2·n, start = end - L·d
            ex, ey = f"{px} - ({dy})*({side})*{sep}/2", f"{py} + ({dx})*({side})*{sep}/2"
            section = {key: entry[key] for key in ("thickness", "height", "modulus", "density")}
            out.append(
                {"type": "beam", "name": f"{entry['name']}.{k}", "from": entry["from"], "to": entry["to"],
                 "start": [f"{ex} - ({dx})*{length}", f"{ey} - ({dy})*{length}"], "end": [ex, ey], **section}
            )  # fmt: skip
    return {**data, "elements": out}


def test_parallelogram_of_beams_is_two_beams_written_out():
    data = yaml.safe_load(resolve("sr4dof_beams").read_text())
    by_hand = yaml.safe_dump(_written_out(data), sort_keys=False)
    assert by_hand.count("type: beam") == 8 and "model: beams" not in by_hand
    for params in ({"Y1o": 0.0}, {"Y1o": 0.08, "dm23": 0.05, "rho": 2700.0}):
        expanded = flexnet.load("sr4dof_beams", **params).linearize()
        written = flexnet.loads(by_hand, name="by-hand", **params).linearize()
        np.testing.assert_allclose(written.K, expanded.K, rtol=0, atol=1e-8 * np.abs(expanded.K).max())
        np.testing.assert_allclose(written.M, expanded.M, rtol=0, atol=1e-8 * np.abs(expanded.M).max())


def test_a_rotating_stage_on_ideal_parallelograms_keeps_the_paper_model():
    plain = flexnet.load("sr4dof", Y1o=0.05).linearize()
    text = resolve("sr4dof").read_text().replace('"1": {mass: 0.284,', '"1": {mass: 0.284, inertia: 4.7e-4,')
    turning = flexnet.loads(text, name="sr4dof-inertia", Y1o=0.05)
    assert "1.theta" in turning.coordinates and turning.dof == 4  # held by the parallelograms
    np.testing.assert_allclose(
        modes(turning.linearize()).frequencies_hz, modes(plain).frequencies_hz, rtol=1e-9
    )


def test_a_torsional_spring_and_a_moment_input():
    text = """
stages:
  r: {mass: 0.2, inertia: 2e-4, fixed: [x, y], position: [0, 0]}
elements:
  - {type: spring, name: kt, from: r, axis: theta, stiffness: 3.0}
inputs:
  M: {stage: r, direction: theta}
outputs:
  yaw: {stage: r, direction: theta}
operating_point:
  prescribed:
    - {coordinate: r.theta, value: 0.01}
"""
    mech = flexnet.loads(text, name="rotor")
    model = mech.linearize()
    assert modes(model).frequencies_hz[0] == pytest.approx(np.sqrt(3.0 / 2e-4) / (2 * np.pi), rel=1e-12)
    assert model.operating_point.holding_forces["r.theta"] == pytest.approx(0.03, rel=1e-12)  # k θ [N m]
    assert model.input_vector("M") @ model.output_row("yaw") == 1.0


@pytest.mark.parametrize(
    "change, field, words",
    [
        ("s: {mass: 0.1, inertia: 5e-5, position: [0, 0]}", "stages.s.position", "needs a `position`"),
        ("M: {stage: s, direction: theta}", "inputs.M.direction", "does not rotate"),
    ],
)
def test_rotation_without_what_it_needs_is_a_user_error(change, field, words):
    broken = {
        "stages.s.position": STAGE_ON_TWO_BEAMS.replace(change, "s: {mass: 0.1, inertia: 5e-5}"),
        "inputs.M.direction": STAGE_ON_TWO_BEAMS.replace(
            "s: {mass: 0.1, inertia: 5e-5, position: [0, 0]}", "s: {mass: 0.1, position: [0, 0], fixed: [x]}"
        ),
    }[field]
    with pytest.raises(FlexnetError) as info:
        flexnet.loads(broken, name="broken")
    message = str(info.value.problems) if hasattr(info.value, "problems") else str(info.value)
    assert field in message and words in message


def test_stages_without_a_path_to_ground_are_an_error_naming_them():
    text = """
stages:
  a: {mass: 0.1}
  b: {mass: 0.2}
elements:
  - {type: parallelogram, from: a, to: b, direction: +x, length: 0.05, stiffness: 1e4}
"""
    with pytest.raises(FlexnetError, match=r"stages `a`, `b` have no path to ground"):
        flexnet.loads(text, name="floating")
    assert flexnet.loads(text, name="floating", allow_free=True).dof == 3


@pytest.mark.parametrize("push, error", [(0.15, False), (0.45, True)])
def test_beam_deflection_beyond_its_stated_validity_is_refused(push, error):
    mech = _stage_on_two_beams(push=push)
    if error:
        with pytest.raises(FlexnetError, match=r"beyond 40%, the validity of the beam model"):
            mech.operating_point()
    else:
        assert mech.operating_point().warnings == []  # within the accurate 20 %


def test_lever_amplifier_amplifies_by_its_arm_ratio_less_its_compliance():
    # mechanisms/lever_amplifier.yaml: r_out / r_in = 4 on a cross-spring pivot of beams
    rest = flexnet.load("lever_amplifier", push=0.0).linearize()
    K_inv = np.linalg.inv(rest.K)
    gain = (rest.output_row("Y_out") @ K_inv @ rest.input_vector("F")) / (
        rest.output_row("Y_in") @ K_inv @ rest.input_vector("F")
    )
    assert -4.0 < gain < -3.8  # the links and the pivot give way a little
    stroke = flexnet.load("lever_amplifier", push=0.5e-3).operating_point().displacements
    assert stroke["lever.theta"] == pytest.approx(-0.5e-3 / 0.010, rel=0.05)  # it turns about its pivot
    assert -4.0 < stroke["out.y"] / 0.5e-3 < -3.7
    deeper = flexnet.load("lever_amplifier", push=1e-3).operating_point().displacements
    assert abs(deeper["out.y"] / 1e-3) < abs(stroke["out.y"] / 0.5e-3)  # large deflection costs ratio


def test_operating_points_of_beams_solved_together_are_those_solved_one_by_one():
    # past the path's first three points a sweep solves its operating points 16 at a
    # time (every beam of every point in one bank, each interior started from the
    # bank's last state, the checks after the solve from the same bank); the
    # one-by-one solve starts from rest.  Both stop at the residual tolerance 1e-9 and
    # the interior's increment tolerance: the models agree within 1e-8 relative
    from flexnet.studies.sweep import sweep

    mech = flexnet.load("sr4dof_beams")
    assert mech.assembly.stacks()
    y1o = np.linspace(0.0, 0.08, 8)
    result = sweep(mech, "P", "X1", grid={"Y1o": y1o, "dm23": np.array([0.0])}, progress=False)
    for i in (4, 7):  # solved together
        alone = flexnet.load("sr4dof_beams", Y1o=float(y1o[i]))
        np.testing.assert_allclose(
            result.data["frequencies_hz"][i, 0], modes(alone.linearize()).frequencies_hz, rtol=1e-8
        )
        op = alone.operating_point()
        assert not op.warnings
