# yaml-language-server: $schema=../flexnet.schema.json
# A cross-spring pivot: a balanced rotor held from ground by two crossed leaf
# springs (real beams), each at 45 degrees to the y axis (90 degrees between
# them), crossing at their midpoints on the rotation axis (the origin).  The rotor
# rotates (its `theta` is a coordinate); the leaves bend and stretch.
#
# Geometry at rest [mm]: leaf1 from ground at (-a, -a) to the rotor at (a, a),
# leaf2 from ground at (a, -a) to the rotor at (-a, a), a = L/(2 sqrt 2), so each
# leaf is L long and the two cross at the origin, the rotor's centre of mass.
#
# Rotational stiffness about the crossing, by hand: a rotation theta about a
# leaf's midpoint moves its rotor end by d = theta*L/2 across the leaf and turns
# it by theta.  A beam clamped at one end, its other end moved by d and turned by
# theta, stores V = (EI/L^3)(6 d^2 - 6 L d theta + 2 L^2 theta^2) = (1/2)(EI/L) theta^2
# (uniform curvature theta/L) and pushes with F = 12 EI d/L^3 - 6 EI theta/L^2 = 0,
# so the rotation is decoupled from the translations and
#     k_theta = 2 EI/L,  I = H T^3/12.
# Here I = 6.667e-15 m^4, EI = 1.333e-3 N m^2, k_theta = 0.1333 N m/rad; with the
# rotor's J = m R^2/2 = 2.147e-6 kg m^2 (m = 19.09 g),
#     f_theta = sqrt(k_theta/J)/(2 pi) = 39.661 Hz.
# flexnet: mode 1 is the rotation, 39.6611 Hz at rest (--set turn=0), 39.6613 Hz
# at the operating point, held there by M = k_theta*turn = 0.667 mN m
# (`flexnet matrices`).  The two translations are stiff along the leaves:
# k = EA/L + 12 EI/L^3 = 2.0e7 N/m each, 5152 Hz by hand and at rest (5142 Hz at
# 5 mrad).  Bending stress at 5 mrad: E (T/2) theta/L = 5 MPa.
name: cross_pivot
description: Cross-spring pivot, a balanced rotor on two crossed spring-steel leaves (rotation about the crossing)

parameters:
  E: 200 GPa            # spring steel
  L: 20 mm              # leaf length
  T: 0.2 mm             # leaf thickness (in plane)
  H: 10 mm              # leaf height (out of plane)
  a: "L/(2*sqrt(2))"    # half-size of the cross: leaf ends at (+-a, +-a)
  R: 15 mm              # the rotor: an aluminium disc of radius R, slotted for the leaves
  h_rotor: 10 mm        # disc thickness
  rho_rotor: 2700 kg/m^3
  m_rotor: "rho_rotor*pi*R**2*h_rotor"   # 19.09 g
  J_rotor: "m_rotor*R**2/2"              # about its centre, on the axis
  turn: 5 mrad          # operating point: rotor rotation

stages:
  rotor: {mass: m_rotor, inertia: J_rotor, position: [0, 0], label: rotor}

elements:
  - {type: beam, name: leaf1, from: ground, to: rotor, start: ["-a", "-a"], end: [a, a],
     thickness: T, height: H, modulus: E}
  - {type: beam, name: leaf2, from: ground, to: rotor, start: [a, "-a"], end: ["-a", a],
     thickness: T, height: H, modulus: E}

inputs:
  M: {stage: rotor, direction: theta}       # input moment [N m]
outputs:
  rotation: {stage: rotor, direction: theta}  # rotor rotation [rad]

operating_point:
  prescribed:
    - {coordinate: rotor.theta, value: turn, held_by: M}
