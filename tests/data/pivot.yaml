# A cross-spring pivot: a rotor on two crossed beams from ground, the test case of
# tests/test_rotation_units.py (the units of rotation coordinates and channels).
# The beams cross at the rotor's reference point (the origin): from ground at
# (-a, -a) and (a, -a) to the rotor at (a, a) and (-a, a).  The rotor turns about
# the crossing (its `theta` is a coordinate); its x and y are held by the beams'
# axial stiffness.  Inputs: a moment M and a force F across the pivot; outputs:
# the rotation and a translation of the rotor.  The operating point turns the
# rotor by th0 (10 mrad), held by the moment M.
name: pivot
description: Cross-spring pivot of two beams, a rotor turned by 10 mrad

parameters:
  E: 69 GPa             # aluminium
  a: 5 mm               # half-size of the pivot (beams 2*sqrt(2)*a long)
  T: 0.3 mm             # beam thickness
  H: 10 mm              # beam height (out of plane)
  m_rotor: 20 g
  J_rotor: 6e-6 kg*m^2  # moment of inertia about the crossing
  th0: 10 mrad          # operating point: rotor rotation

stages:
  rotor: {mass: m_rotor, inertia: J_rotor, position: [0, 0], label: rotor}

elements:
  - {type: beam, name: beam1, from: ground, to: rotor, start: ["-a", "-a"], end: [a, a],
     thickness: T, height: H, modulus: E}
  - {type: beam, name: beam2, from: ground, to: rotor, start: [a, "-a"], end: ["-a", a],
     thickness: T, height: H, modulus: E}

inputs:
  M: {stage: rotor, direction: theta}   # moment [N m]
  F: {stage: rotor, direction: +y}      # force [N]
outputs:
  theta: {stage: rotor, direction: theta}   # rotation [rad]
  Y: {stage: rotor, direction: +y}          # displacement [m]

operating_point:
  prescribed:
    - {coordinate: rotor.theta, value: th0, held_by: M}
