"""The Assembly (flexnet/model/kinematics.py): it gathers every element's pose
vector P = (x_a, y_a, θ_a, x_b, y_b, θ_b) from the coordinates q and scatters
the elements' forces, stiffnesses and constraint derivatives back onto q."""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.model.kinematics import Assembly

L = 0.05  # beam length [m]
K = 1000.0  # transverse stiffness of a parallelogram [N/m]


def assembly(text: str) -> Assembly:
    return Assembly(flexnet.loads(text).data)


# A stage s that rotates, held from ground by one real beam along +x clamped to s at
# (0, 0), an arm (-0.01, 0.004) from s's reference point, and joined by an ideal
# parallelogram along +x to a second rotating stage b (whose position puts the
# parallelogram's near end on s at (0.05, 0.02), an arm (0.04, 0.024)); a spring holds b in y.
ROTATING = f"""
parameters: {{L: {L}}}
stages:
  s: {{mass: 0.1, inertia: 5.0e-5, position: [0.01, -0.004]}}
  b: {{mass: 0.05, inertia: 1.0e-5, position: [0.1, 0.02]}}
elements:
  - {{type: beam, name: blade, from: ground, to: s, start: ["-L", 0], end: [0, 0],
      thickness: 0.5e-3, height: 10e-3, modulus: 70e9}}
  - {{type: parallelogram, name: guide, from: s, to: b, direction: +x, length: L, stiffness: {K}}}
  - {{type: spring, name: hold, from: b, axis: +y, stiffness: 300}}
"""


def test_each_element_sees_the_poses_of_its_two_stages():
    asm = assembly(ROTATING)
    assert asm.coordinates == ["s.x", "s.y", "s.theta", "b.x", "b.y", "b.theta"]
    q = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    # rows: blade (ground, s), guide (s, b), hold (b, ground); ground contributes zeros
    expected = [[0, 0, 0, 1, 2, 3], [1, 2, 3, 4, 5, 6], [4, 5, 6, 0, 0, 0]]
    np.testing.assert_array_equal(asm.poses(q), expected)  # a 0/1 incidence: exact


def test_fixed_coordinates_and_rotations_that_are_held_contribute_zero_to_a_pose():
    asm = assembly("""
stages:
  a: {mass: 0.1, fixed: [y]}
  c: {mass: 0.1}
elements:
  - {type: spring, from: a, to: c, axis: +x, stiffness: 250}
  - {type: spring, from: c, axis: +y, stiffness: 40}
""")
    assert asm.coordinates == ["a.x", "c.x", "c.y"]
    q = np.array([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(asm.poses(q), [[1, 0, 0, 2, 3, 0], [2, 3, 0, 0, 0, 0]])


def test_a_spring_to_ground_puts_its_stiffness_on_its_own_stages_coordinate():
    asm = assembly("""
stages:
  a: {mass: 0.1}
  s: {mass: 0.2}
elements:
  - {type: spring, from: a, axis: +y, stiffness: 40}
  - {type: spring, from: s, axis: +x, stiffness: 250}
""")
    # V = ½·40·a.y² + ½·250·s.x²: K = diag(0, 40, 250, 0) over (a.x, a.y, s.x, s.y);
    # products of 0, 1 and k only, so exact
    np.testing.assert_array_equal(asm.elastic_stiffness(np.zeros(4)), np.diag([0.0, 40.0, 250.0, 0.0]))


def test_a_spring_on_a_stage_with_its_y_fixed_is_the_one_by_one_k():
    asm = assembly("""
stages:
  s: {mass: 0.1, fixed: [y]}
elements:
  - {type: spring, from: s, axis: +x, stiffness: 250}
""")
    assert asm.coordinates == ["s.x"]
    np.testing.assert_array_equal(asm.elastic_stiffness(np.zeros(1)), [[250.0]])


def test_a_spring_along_a_diagonal_couples_x_and_y():
    asm = assembly("""
stages:
  s: {mass: 0.1}
elements:
  - {type: spring, from: s, axis: [1, 1], stiffness: 10}
""")
    # a = (1, 1)/√2: K = k a aᵀ = (k/2) [[1, 1], [1, 1]]; roundoff of 1/√2 squared
    np.testing.assert_allclose(asm.elastic_stiffness(np.zeros(2)), 5.0 * np.ones((2, 2)), rtol=1e-14)


def test_elements_sharing_a_stage_add_their_stiffness_and_forces():
    k1, k2 = 250.0, 40.0
    asm = assembly(f"""
stages:
  a: {{mass: 0.1, fixed: [y]}}
  b: {{mass: 0.1, fixed: [y]}}
elements:
  - {{type: spring, from: a, axis: +x, stiffness: {k1}}}
  - {{type: spring, from: a, to: b, axis: +x, stiffness: {k2}}}
""")
    # V = ½ k1 a.x² + ½ k2 (b.x - a.x)²  ⇒  K = [[k1 + k2, -k2], [-k2, k2]]
    K_hand = np.array([[k1 + k2, -k2], [-k2, k2]])
    q = np.array([1e-3, 3e-3])
    np.testing.assert_allclose(asm.elastic_stiffness(q), K_hand, rtol=1e-15)
    # linear springs: ∇V = K q, V = ½ qᵀ K q (a few roundoffs of products of O(1) numbers)
    np.testing.assert_allclose(asm.energy_gradient(q), K_hand @ q, rtol=1e-14)
    assert asm.energy(q) == pytest.approx(0.5 * q @ K_hand @ q, rel=1e-14)


@pytest.mark.parametrize(
    "ends, direction, row",
    [
        ("from: ground, to: s", "+x", [1.0, 0.0]),  # g = d·(u_s - 0) = s.x
        ("from: s, to: ground", "+x", [-1.0, 0.0]),  # g = d·(0 - u_s) = -s.x
        ("from: ground, to: s", "-y", [0.0, -1.0]),  # d = (0, -1): g = -s.y
    ],
)
def test_a_parallelogram_at_rest_constrains_only_its_axial_coordinate(ends, direction, row):
    asm = assembly(f"""
stages:
  s: {{mass: 0.1}}
elements:
  - {{type: parallelogram, {ends}, direction: {direction}, length: {L}, stiffness: {K}}}
""")
    # at rest t = 0, so ∂g/∂r = d: G = dᵀ ∂r/∂q (docs/theory.md, section 3); entries are ±1 or 0
    np.testing.assert_array_equal(asm.constraint_jacobian(np.zeros(2)), [row])
    np.testing.assert_array_equal(asm.constraints(np.zeros(2)), [0.0])


def test_a_deflected_parallelogram_couples_its_axial_and_transverse_coordinates():
    asm = assembly(f"""
stages:
  s: {{mass: 0.1}}
elements:
  - {{type: parallelogram, from: ground, to: s, direction: +x, length: {L}, stiffness: {K}}}
""")
    t = 0.05 * L
    q = np.array([-0.6 * t * t / L, t])  # on the arc-length law x = -(3/5) t²/L
    # g = x + (3/5) t²/L = 0; G = [1, (6/5) t/L] (eq. 4); ∇²g = (6/5)/L n nᵀ with n = (0, 1);
    # each is a few roundoffs of O(1) products
    assert abs(asm.constraints(q)[0]) <= 1e-16 * L
    np.testing.assert_allclose(asm.constraint_jacobian(q), [[1.0, 1.2 * t / L]], rtol=1e-15)
    lam = 3.0  # axial force [N]
    np.testing.assert_allclose(
        asm.constraint_hessian_sum(q, np.array([lam])), [[0.0, 0.0], [0.0, 1.2 * lam / L]], rtol=1e-15
    )
    # V = ½ k t²: ∇V = (0, k t), ∇²V = diag(0, k)
    np.testing.assert_allclose(asm.energy_gradient(q), [0.0, K * t], rtol=1e-15)
    np.testing.assert_allclose(asm.elastic_stiffness(q), np.diag([0.0, K]), rtol=1e-15)


def test_the_stages_inertia_sits_on_their_coordinates():
    asm = assembly(ROTATING)
    # mass on x and y, moment of inertia on theta, in coordinate order
    np.testing.assert_array_equal(asm.masses(), [0.1, 0.1, 5.0e-5, 0.05, 0.05, 1.0e-5])
    np.testing.assert_array_equal(asm.mass_matrix(np.zeros(6)), np.diag(asm.masses()))  # massless beams


def test_a_force_channel_is_its_direction_on_its_stages_coordinates():
    mech = flexnet.loads(
        ROTATING
        + """
inputs:
  F: {stage: b, direction: [3, 4]}
  M: {stage: s, direction: theta}
"""
    )
    asm = mech.assembly
    # (3, 4)/5 on b.x, b.y; a unit moment on s.theta
    np.testing.assert_allclose(asm.force_vector(mech.data.inputs["F"]), [0, 0, 0, 0.6, 0.8, 0], rtol=1e-15)
    np.testing.assert_array_equal(asm.force_vector(mech.data.inputs["M"]), [0, 0, 1, 0, 0, 0])


def test_a_parallelogram_to_a_rotating_stage_also_ties_the_rotations():
    asm = assembly(ROTATING)
    # guide: the arc-length row and θ_b - θ_s = 0 (docs/theory.md, section 13); the beam has none
    assert asm.constraint_names() == ["guide", "guide"]
    np.testing.assert_array_equal(asm.constraint_jacobian(np.zeros(6))[1], [0, 0, -1, 0, 0, 1])
    # Seen from s (r = R(θ_s)ᵀ(span + w) - span), a turn θ_s of s moves b's end, which
    # sits at p = P_b - P_s = (0.09, 0.024) from s's reference point, by -θ_s J_z p =
    # θ_s (p_y, -p_x).  So at rest ∂(d·r)/∂θ_s = d·(p_y, -p_x) = n·p = 0.024 m, and
    # ∂g/∂(s.x, s.y, s.θ, b.x, b.y, b.θ) = (-1, 0, n·p, 1, 0, 0); a few roundoffs of 0.024
    np.testing.assert_allclose(
        asm.constraint_jacobian(np.zeros(6))[0], [-1, 0, 0.024, 1, 0, 0], rtol=1e-14, atol=1e-17
    )


# --- gradients against central finite differences ----------------------------------
#
# The pose: every coordinate away from zero.  s is turned by 20 mrad, so the beam's end
# (arm (-0.01, 0.004)) moves by u + (R(θ) - I) arm = (-1.8e-5, 1.5e-3) m: bent by 3 % of
# L and 9 µm longer than its arc-length shortening (3/5)t²/L = 27 µm would allow, so in
# tension (about 45 N), well clear of its buckling load 4π²EI/L² = 115 N.  The
# parallelogram is deflected by the turn of its arm and by b.y - s.y.
POSE = np.array([6e-5, 1.7e-3, 0.02, 1e-4, 2.5e-3, 0.015])
# Central differences err by (h²/6) times the third derivative (truncation) and by the
# noise of f over h (roundoff).  The beam's axial stiffness is what varies fastest:
# stretched, a bent beam straightens, and its K_xx runs from 5e5 N/m in compression to
# 6.5e6 N/m in tension over 40 µm, ∂K_xx/∂x ~ 1.5e11 N/m².  With h = 1e-8 m (2e-7 L)
# or rad the truncation is ~3e-6 N on a gradient of ~50 N, and the noise of the energy
# (~1e-16 J, the interior nodes' Newton solve) over h is ~1e-8 N.
H = 1e-8


def central_differences(f, q: np.ndarray, h: float = H) -> np.ndarray:
    """∂f/∂q by (f(q + h eⱼ) - f(q - h eⱼ)) / 2h, column j for coordinate j."""
    columns = []
    for j in range(len(q)):
        step = np.zeros(len(q))
        step[j] = h
        columns.append((np.asarray(f(q + step)) - np.asarray(f(q - step))) / (2 * h))
    return np.array(columns).T


def test_the_energy_gradient_is_the_derivative_of_the_energy():
    asm = assembly(ROTATING)
    # rtol 1e-6 and atol 1e-7 N hold the errors above with a margin of 10; a wrong lever
    # arm or a missing rotation term would be off by 1e-2 relative or more
    numeric = central_differences(asm.energy, POSE)
    np.testing.assert_allclose(asm.energy_gradient(POSE), numeric, rtol=1e-6, atol=1e-7)


def test_the_elastic_stiffness_is_the_derivative_of_the_energy_gradient():
    asm = assembly(ROTATING)
    K_analytic = asm.elastic_stiffness(POSE)
    np.testing.assert_array_equal(K_analytic, K_analytic.T)
    # The axial K_xx ~ 6.5e6 N/m sits beside bending (~1e3 N/m) and rotation (~1e2 N m)
    # terms, so each entry is compared in the energy norm, against 1e-6·sqrt(|K_ii K_jj|):
    # the truncation and the noise ε·|∇V|/h ~ 1e-6 N/m are both below 1e-8 of that
    # scale; the b.θ row and column are zero (no element stiffens b's rotation)
    numeric = central_differences(asm.energy_gradient, POSE)
    diagonal = np.abs(np.diag(K_analytic))
    scale = np.sqrt(np.outer(diagonal, diagonal))
    assert np.all(np.abs(K_analytic - numeric) <= 1e-6 * scale + 1e-9)


def test_the_constraint_jacobian_is_the_derivative_of_the_constraints():
    asm = assembly(ROTATING)
    # g is smooth on the scale of L (a rotation by θ and a quadratic in t): with h = 1e-7
    # truncation is ~h²/L ~ 1e-13, roundoff ε·L/h ~ 1e-10 (g's terms are of size L); atol 1e-8
    numeric = central_differences(asm.constraints, POSE, h=1e-7)
    np.testing.assert_allclose(asm.constraint_jacobian(POSE), numeric, rtol=0, atol=1e-8)


def test_the_geometric_stiffness_is_the_derivative_of_the_constraint_forces():
    asm = assembly(ROTATING)
    lam = np.array([2.0, 0.3])  # axial force [N] and tie moment [N m] of the guide
    analytic = asm.constraint_hessian_sum(POSE, lam)
    # Σ λᵢ ∇²gᵢ = ∂(Gᵀλ)/∂q; same steps and smoothness as the Jacobian, the entries are
    # up to λ·(6/5)/L = 48 N/m, so atol 1e-6 (2e-8 relative)
    numeric = central_differences(lambda q: asm.constraint_jacobian(q).T @ lam, POSE, h=1e-7)
    np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-6)
