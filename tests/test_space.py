"""Mechanisms in space (``space: 3d``): the file format, the spatial beam and the
parallel leaf-spring guide against the 3-D beam finite elements.

Reference values come from docs/validation-fe.md, "Beams in space": the
leaf guide's six frequencies and its z support stiffness measured with a 3-D
corotational beam FE (20 elements per leaf), and flexnet's own converged
values (64 sub-elements per leaf) that the shipped default of 16 is held to.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from scipy.linalg import eigh
from scipy.spatial.transform import Rotation

import flexnet
from flexnet.analysis.stiffness import stage_stiffness
from flexnet.model.elements.jets import Jet
from flexnet.model.elements.rotations import increment_jets, rotation_jets, rotation_matrix
from flexnet.model.elements.spatial_beam import Section
from flexnet.model.elements.spatial_chain import torsion_constant
from tests.conftest import MECHANISMS

LEAF_GUIDE_3D = MECHANISMS / "leaf_guide_3d.yaml"
#: The leaves (mechanisms/leaf_guide_3d.yaml): steel, L 50, T 0.5, H 20 mm, 30 mm apart.
E, NU, L, T, H = 210e9, 0.3, 0.05, 0.5e-3, 20e-3

#: docs/validation-fe.md, "Beams in space": the 3-D corotational beam FE
#: (20 elements per leaf), frequencies [Hz] and 1/C_zz [N/m] at y/L = 0, 5, 10 %.
FE_TABLE = {
    0.0: ([32.61, 532.63, 875.59, 2062.88, 2188.42, 3261.71], 3.360e6),
    0.05: ([32.67, 422.69, 601.70, 1448.66, 1828.69, 2729.80], 2.013e6),
    0.10: ([32.83, 290.35, 374.36, 922.00, 1320.56, 1981.74], 9.150e5),
}
#: docs/validation-fe.md, "Three-dimensional beam FE": the FE's mesh limit
#: (Richardson from 20, 40 and 80 elements per leaf) at 5 % and 10 % stroke.
FE_LIMIT = {
    0.05: ([32.6679, 421.7453, 600.0471, 1444.7990, 1828.6257, 2729.7320], 2.00365e6),
    0.10: ([32.8339, 289.1247, 372.7886, 918.0994, 1320.4141, 1981.6619], 9.07268e5),
}


def _frequencies_and_support(mech) -> tuple[np.ndarray, float]:
    lm = mech.linearize()
    w2 = eigh(lm.K, lm.M, eigvals_only=True)
    result = stage_stiffness(lm, "stage")
    zz = result.coordinates.index("stage.z")
    return np.sqrt(w2) / (2 * np.pi), 1.0 / result.compliance[zz, zz]


# --- the tools ---------------------------------------------------------------
def test_jets_give_the_exact_gradient_and_hessian():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(5, 3))

    def f(x, y, z):
        return (x * y + z * z).sqrt() if isinstance(x, Jet) else np.sqrt(x * y + z * z)

    u[:, 0] = np.abs(u[:, 0]) + 1
    u[:, 1] = np.abs(u[:, 1]) + 1
    jet = f(*Jet.seeds(u))
    h = 1e-5
    for k in range(3):
        step = np.eye(3)[k] * h
        numeric = (f(*(u + step).T) - f(*(u - step).T)) / (2 * h)
        np.testing.assert_allclose(jet.gradient[:, k], numeric, rtol=1e-8)  # O(h²) ≈ 1e-10
        for m in range(3):
            step2 = np.eye(3)[m] * h
            g_plus = (f(*(u + step + step2).T) - f(*(u - step + step2).T)) / (2 * h)
            g_minus = (f(*(u + step - step2).T) - f(*(u - step - step2).T)) / (2 * h)
            np.testing.assert_allclose(
                jet.hessian[:, k, m], (g_plus - g_minus) / (2 * h), rtol=1e-5, atol=1e-6
            )


def test_rotation_jets_are_rodrigues_and_increments_start_as_the_rotation_vector():
    psi = np.array([[0.3, -1.2, 0.7], [1e-9, 0.0, 2e-9], [0.0, 0.0, 0.0]])
    R = rotation_jets(Jet.seeds(psi))
    values = np.array([[[R[i][j].value[b] for j in range(3)] for i in range(3)] for b in range(3)])
    np.testing.assert_allclose(values, rotation_matrix(psi), atol=1e-15)
    w = increment_jets(R, rotation_matrix(psi))
    # at rest exp(ψ̂) has ∂w/∂ψ = I
    np.testing.assert_allclose(np.stack([c.gradient[2] for c in w]), np.eye(3), atol=1e-15)
    # elsewhere ∂w/∂ψ is the left Jacobian: w matches log(R(ψ+δ)R(ψ)ᵀ) to O(δ²)
    delta = 1e-6 * np.array([1.0, -2.0, 0.5])
    moved = Rotation.from_matrix(rotation_matrix(psi[0] + delta) @ rotation_matrix(psi[0]).T).as_rotvec()
    np.testing.assert_allclose(np.stack([c.gradient[0] for c in w]) @ delta, moved, rtol=1e-6)


def test_saint_venant_torsion_constant_of_rectangles():
    # a square: J = 0.1406 a⁴ (Timoshenko & Goodier, k₁ = 0.141 for b/a = 1)
    assert torsion_constant(1.0, 1.0) == pytest.approx(0.140577, rel=1e-5)
    # a thin strip: J → (H T³/3)(1 - 0.630 T/H)
    assert torsion_constant(T, H) == pytest.approx(H * T**3 / 3 * (1 - 0.630247 * T / H), rel=1e-6)
    circle = Section.circle(2e-3)
    assert circle.torsion == pytest.approx(math.pi * (2e-3) ** 4 / 32)


# --- the leaf guide in space --------------------------------------------------
def test_leaf_guide_at_rest_has_the_fe_frequencies_and_support_stiffness():
    freqs, support = _frequencies_and_support(flexnet.load(LEAF_GUIDE_3D, stroke=0.0))
    reference, fe_support = FE_TABLE[0.0]
    np.testing.assert_allclose(freqs, reference, rtol=2e-4)  # the table's 4 digits
    # two cantilevers across their height, rotations free: 2·3 E T H³/(12 L³)
    assert support == pytest.approx(2 * 3 * E * T * H**3 / 12 / L**3, rel=1e-9)
    assert support == pytest.approx(fe_support, rel=2e-4)


@pytest.mark.parametrize("stroke", [0.05, 0.10])
def test_leaf_guide_with_stroke_matches_the_converged_fe(stroke):
    freqs, support = _frequencies_and_support(flexnet.load(LEAF_GUIDE_3D, stroke=stroke))
    reference, fe_support = FE_LIMIT[stroke]
    # docs/validation-fe.md, "Beams in space": with the default 24 sub-elements
    # every frequency within 0.25 % of the FE's mesh limit (the issue's 0.5 %),
    # the support stiffness within 0.4 % (1 %)
    np.testing.assert_allclose(freqs, reference, rtol=3e-3)
    assert support == pytest.approx(fe_support, rel=5e-3)
    # the collapse itself: 1/C_zz falls 40 % by 5 % stroke and 73 % by 10 %
    assert 1 - support / FE_TABLE[0.0][1] == pytest.approx(1 - fe_support / FE_TABLE[0.0][1], abs=3e-3)


def _twin_documents(stroke: float) -> tuple[dict, dict]:
    space = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    space["parameters"]["stroke"] = stroke
    plane = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    del plane["space"]
    plane["parameters"]["stroke"] = stroke
    plane["stages"]["stage"].update(inertia=1e-4, position=["L", 0])
    leaves = plane["elements"][0]
    del leaves["poisson"]
    leaves["segments"] = space["elements"][0]["segments"] = 16  # the same chain in both
    del plane["inputs"]["Fz"], plane["outputs"]["Z"]
    return plane, space


@pytest.mark.parametrize("stroke", [0.0, 0.10])
def test_a_planar_file_and_its_twin_in_space_share_the_in_plane_modes(stroke, tmp_path):
    plane, space = _twin_documents(stroke)
    for name, doc in (("plane", plane), ("space", space)):
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(doc))
    planar, _ = _modes_of(flexnet.load(tmp_path / "plane.yaml"))
    spatial, shapes = _modes_of(flexnet.load(tmp_path / "space.yaml"))
    in_plane = [k for k in range(6) if np.abs(shapes[[2, 3, 4], k]).max() < 1e-9]
    assert len(in_plane) == 3  # x, y and rz decouple from z, rx, ry in this symmetric guide
    np.testing.assert_allclose(spatial[in_plane], planar, rtol=1e-9)


def _modes_of(mech):
    lm = mech.linearize()
    w2, shapes = eigh(lm.K, lm.M)
    return np.sqrt(w2) / (2 * np.pi), shapes


def _turned_document(turn: Rotation) -> dict:
    """The leaf guide turned by ``turn`` about the origin, its stroke made by a load."""
    doc = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    R = turn.as_matrix()

    def vector(v):
        return [float(c) for c in R @ np.asarray(v, float)]

    doc["parameters"] = {"L": 0.05, "s": 0.03, "T": T, "H": H}
    doc["stages"]["stage"]["position"] = vector([0.05, 0, 0])
    doc["stages"]["stage"]["inertia"] = [
        [float(c) for c in row] for row in R @ np.diag([1e-4, 2e-4, 3e-4]) @ R.T
    ]
    leaves = doc["elements"][0]
    leaves.update(direction=vector([1, 0, 0]), height_axis=vector([0, 0, 1]), modulus=E, poisson=NU)
    doc["inputs"] = {"F": {"stage": "stage", "direction": vector([0, 1, 0])}}
    doc["outputs"] = {"Y": {"stage": "stage", "direction": vector([0, 1, 0])}}
    doc["operating_point"] = {"loads": [{"stage": "stage", "direction": vector([0, 1, 0]), "force": 20.0}]}
    return doc


def test_a_mechanism_turned_in_space_keeps_its_frequencies(tmp_path):
    frequencies = []
    for k, turn in enumerate([Rotation.identity(), Rotation.from_rotvec([0.4, -1.1, 2.0])]):
        (tmp_path / f"turned{k}.yaml").write_text(yaml.safe_dump(_turned_document(turn)))
        frequencies.append(_modes_of(flexnet.load(tmp_path / f"turned{k}.yaml"))[0])
    # 20 N across the leaves deflects them some 2.4 mm (5 % of L)
    np.testing.assert_allclose(frequencies[1], frequencies[0], rtol=1e-6)


def test_stiffness_command_gives_the_six_by_six_stage_stiffness(capsys):
    from flexnet.cli import main

    assert main(["stiffness", str(LEAF_GUIDE_3D), "--stage", "stage", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["coordinates"] == [f"stage.{a}" for a in ("x", "y", "z", "rx", "ry", "rz")]
    K, C = np.array(data["stiffness"]), np.array(data["compliance"])
    np.testing.assert_allclose(K @ C, np.eye(6), atol=1e-8)
    # the guided direction: two leaves guided at both ends, 2·12 E H T³/(12 L³)
    assert K[1, 1] == pytest.approx(2 * 12 * E * H * T**3 / 12 / L**3, rel=1e-9)


# --- the file format -------------------------------------------------------
def _document(**changes) -> dict:
    doc = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    for key, value in changes.items():
        node = doc
        *path, last = key.split("__")
        for part in path:
            node = node[int(part)] if part.isdigit() else node[part]
        key = int(last) if last.isdigit() else last
        if value is None:
            del node[key]
        else:
            node[key] = value
    return doc


@pytest.mark.parametrize(
    ("changes", "field", "says"),
    [
        (
            {
                "elements__0": {
                    "type": "parallelogram",
                    "from": "ground",
                    "to": "stage",
                    "direction": "+x",
                    "length": "L",
                    "stiffness": 1000,
                }
            },
            "elements.0.model",
            "an ideal flexure acts in its plane only",
        ),
        ({"elements__0__poisson": None}, "elements.0", "give the material's `poisson`"),
        ({"stages__stage__inertia": 1e-4}, "stages.stage.inertia", "three principal values"),
        ({"stages__stage__position": ["L", 0]}, "stages.stage.position", r"\[x, y, z\]"),
        ({"inputs__Fy__direction": "theta"}, "inputs.Fy.direction", "use rx, ry or rz"),
        ({"elements__0__height_axis": [1, 0, 0]}, "elements.0.height_axis", "lies along the beam"),
        (
            {"stages__stage__inertia": [[1e-4, 2e-4, 0], [2e-4, 1e-4, 0], [0, 0, 1e-4]]},
            "stages.stage.inertia",
            "positive definite",
        ),
    ],
    ids=[
        "ideal",
        "no-poisson",
        "one-inertia",
        "planar-position",
        "theta",
        "height-along-beam",
        "inertia-not-pd",
    ],
)
def test_bad_files_in_space_give_one_clear_error(changes, field, says, tmp_path, capsys):
    from flexnet.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_document(**changes)))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"field `{field}`" in err, err
    assert __import__("re").search(says, err), err


def test_a_planar_file_refuses_what_belongs_in_space(tmp_path, capsys):
    from flexnet.cli import main

    doc = yaml.safe_load((MECHANISMS / "leaf_guide.yaml").read_text())
    doc["stages"]["stage"]["fixed"] = ["rz"]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "field `stages.stage.fixed`" in err and "add `space: 3d`" in err, err


def test_drawing_a_mechanism_in_space_shows_three_views_of_its_leaves(tmp_path):
    from flexnet.viz.drawing import draw_mechanism

    ax = draw_mechanism(flexnet.load(LEAF_GUIDE_3D, stroke=0.1), mode=2)
    top, front, side = ax.figure.axes[:3]
    assert [a.get_xlabel() for a in (top, front, side)] == ["x [mm]", "x [mm]", "y [mm]"]
    # the two leaves at rest in the top view: x from 0 to 50 mm at y = ±15 mm
    rest = [line for line in top.get_lines() if line.get_linestyle() == "-" and len(line.get_xdata()) > 2]
    ys = sorted({round(float(np.mean(line.get_ydata())), 6) for line in rest})
    assert ys == [-15.0, 15.0]
    # mode 2 moves the stage across the leaves' height: the dashed leaves leave z = 0 in the front view
    moved = [line for line in front.get_lines() if line.get_linestyle() == "--" and len(line.get_xdata()) > 2]
    assert moved and max(float(np.abs(line.get_ydata()).max()) for line in moved) > 1.0


def test_the_linear_model_is_in_small_rotations_about_the_global_axes(tmp_path):
    doc = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    J0 = np.diag([1e-4, 2e-4, 3e-4])
    doc["stages"]["stage"]["inertia"] = [1e-4, 2e-4, 3e-4]
    doc["operating_point"] = {
        "loads": [
            {"stage": "stage", "direction": "rx", "force": 20},
            {"stage": "stage", "direction": "rz", "force": 100},
        ]
    }
    doc["inputs"]["Mx"] = {"stage": "stage", "direction": "rx"}
    doc["outputs"]["RX"] = {"stage": "stage", "direction": "rx"}
    path = tmp_path / "turned.yaml"
    path.write_text(yaml.safe_dump(doc))
    mech = flexnet.load(path)
    lm = mech.linearize()
    psi = mech.operating_point().q[3:]
    assert np.abs(psi).max() > 5e-3  # the stage turns some 7 mrad about x and 5 mrad about z
    R = rotation_matrix(psi)
    # the stage's inertia turned with it, on the angular velocity: R J Rᵀ
    np.testing.assert_allclose(lm.M[3:, 3:], R @ J0 @ R.T, rtol=0, atol=1e-15)
    # a moment about x and a rotation about x are the unit vectors of rx
    np.testing.assert_allclose(lm.inputs["Mx"], np.eye(6)[3], atol=1e-15)
    np.testing.assert_allclose(lm.outputs["RX"], np.eye(6)[3], atol=1e-15)


def test_stresses_of_leaves_in_space_match_the_beam_fe():
    from flexnet.model.stresses import element_stresses

    def stresses_of(mech):
        return element_stresses(mech.assembly, mech.operating_point())

    result = stresses_of(flexnet.load(LEAF_GUIDE_3D, stroke=0.01))
    # docs/validation-fe.md, "Design statics": the leaf guide at 1 % stroke, the
    # beam FE's largest stress 63.550 MPa (leaves.2, in tension)
    largest = max(result.values(), key=lambda e: e.max_stress_pa)
    assert largest.name == "leaves.2"
    assert largest.max_stress_pa == pytest.approx(63.550e6, rel=1e-3)
    # a push in the leaves' plane bends them across their thickness only: the
    # planar leaf guide's axial forces to 1e-6
    planar = stresses_of(flexnet.load("leaf_guide", stroke=0.01))
    for name, e in result.items():
        assert e.axial_force_n == pytest.approx(planar[name].axial_force_n, rel=1e-6)


def test_a_wire_flexure_is_as_stiff_across_both_axes(tmp_path):
    d, length, modulus = 1e-3, 0.04, 200e9
    doc = {
        "space": "3d",
        "stages": {"tip": {"mass": 0.05, "inertia": [1e-6, 1e-6, 1e-6], "position": [length, 0, 0]}},
        "elements": [
            {
                "type": "beam",
                "from": "ground",
                "to": "tip",
                "start": [0, 0, 0],
                "end": [length, 0, 0],
                "diameter": d,
                "modulus": modulus,
                "shear_modulus": modulus / 2.6,
            }
        ],
    }
    path = tmp_path / "wire.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = stage_stiffness(flexnet.load(path).linearize(), "tip")
    C = result.compliance
    inertia = math.pi * d**4 / 64
    # a cantilever with its tip free to turn: 3EI/L³ across both axes, EA/L along, GJ/L in twist
    assert 1 / C[1, 1] == pytest.approx(3 * modulus * inertia / length**3, rel=1e-9)
    assert 1 / C[2, 2] == pytest.approx(1 / C[1, 1], rel=1e-9)  # roundoff of the inverse
    assert 1 / C[0, 0] == pytest.approx(modulus * math.pi * d**2 / 4 / length, rel=1e-9)
    assert 1 / C[3, 3] == pytest.approx(modulus / 2.6 * 2 * inertia / length, rel=1e-9)


def test_a_leaf_beyond_what_was_measured_in_space_is_warned_of():
    op = flexnet.load(LEAF_GUIDE_3D, stroke=0.15).operating_point()
    # docs/theory.md, section 15: a spatial beam is accurate to 10 % of L (measured)
    assert any(
        "leaves.1 deflects 15.0% of its length" in w and "accurate up to 10%" in w for w in op.warnings
    )


def test_a_parallelogram_in_space_is_placed_by_at():
    doc = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    plain = _modes_of(flexnet.loads(yaml.safe_dump(doc)))[0]
    doc["elements"][0]["at"] = ["L", 0, 0]  # where the stage's position puts the leaves' ends anyway
    np.testing.assert_array_equal(_modes_of(flexnet.loads(yaml.safe_dump(doc)))[0], plain)
    doc["elements"][0]["at"] = ["L", 0, "1 mm"]  # 1 mm above the stage's reference point
    raised = _modes_of(flexnet.loads(yaml.safe_dump(doc)))[0]
    assert raised[1] < plain[1]  # the stage now hangs below the leaves: the z-ry mode softens


def test_a_leaf_past_its_lateral_torsional_buckling_is_reported_unstable():
    doc = yaml.safe_load(LEAF_GUIDE_3D.read_text())
    margins = []
    for force in (-200.0, -400.0):  # along the leaves: each carries half
        doc["operating_point"] = {"loads": [{"stage": "stage", "direction": "x", "force": force}]}
        mech = flexnet.loads(yaml.safe_dump(doc))
        margins.append(mech.assembly.interior_margins(mech.operating_point().q)["leaves.1"])
    # the margin of a straight leaf falls linearly with its compression (to the
    # interior's own bowing, 0.2 %)
    assert margins[1] == pytest.approx(2 * margins[0] - 1, abs=2e-3)
    # rolled by 50 N m the leaves bend across their height by some 25 N m, far past
    # their lateral-torsional buckling moment (π/L)√(E I_t G J) ≈ 3.4 N m
    doc["operating_point"] = {"loads": [{"stage": "stage", "direction": "rx", "force": 50.0}]}
    op = flexnet.loads(yaml.safe_dump(doc)).operating_point()
    assert any("leaves.1 is beyond its own buckling" in w for w in op.warnings), op.warnings
