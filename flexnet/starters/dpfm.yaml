# A double parallelogram flexure module (DPFM) guiding a primary stage in Y
# (flexnet starter).
#
# primary p --(beams along +x)--> secondary s --(beams along -x)--> ground.
# The secondary stage sits at the folded end; it halves the stiffness (k/2)
# and cancels the parasitic X motion of p to first order, but it is one more
# degree of freedom: a light stage that resonates near 150 Hz.
# 4 coordinates, 2 constraints, 2 degrees of freedom.
#
# Try:  flexnet info FILE ; flexnet matrices FILE ; flexnet modes FILE
name: dpfm
description: One DPFM guiding a primary stage in Y

parameters:
  L: 47.5 mm             # beam length
  E: 69 GPa              # Young's modulus (aluminium)
  nu: 0.33               # Poisson's ratio
  I: 0.509 mm^4          # second moment of area of one beam, H*T^3/12
  # Transverse stiffness of one parallelogram (two beams), plate modulus E/(1-nu^2):
  k: "24*E/(1-nu**2)*I/L**3"
  m_primary: 0.284       # [kg]
  m_secondary: 0.018     # [kg]
  Yo: 0.05               # operating point: Y of the primary stage as a fraction of L

stages:
  p: {mass: m_primary, position: [0, 0], label: primary}
  s: {mass: m_secondary, position: ["1.285*L", "-0.55*L"], label: secondary}

elements:
  # Expands to two parallelograms: d.ps (p -> s along +x) and d.sr (s -> ground along -x).
  - {type: dpfm, name: d, primary: p, secondary: s, reference: ground, direction: +x, length: L, stiffness: k}

inputs:
  Fy: {stage: p, direction: +y}      # drive force on the primary stage [N]
outputs:
  Yp: {stage: p, direction: +y}      # primary stage motion [m]

operating_point:
  prescribed:
    - {coordinate: p.y, value: "Yo*L"}   # linearize about p.y = Yo*L, held by a force on p.y

independent: [p.y, s.y]   # preferred independent coordinates (optional)
