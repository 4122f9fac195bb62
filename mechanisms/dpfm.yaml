# yaml-language-server: $schema=../flexnet.schema.json
# A single double parallelogram flexure module (DPFM) guiding a primary stage
# in Y (docs/theory.md, section 2): primary p -> secondary s along +x, s -> ground
# along -x.  A small starter file: two DOF (p.y, s.y); p.x and s.x follow
# from the 3/5 arc-length law.  An optional axial preload Fx on p shows the
# load-stiffening (geometric stiffness) of the beams.
name: dpfm
description: Single DPFM guiding a primary stage in Y, with an optional axial preload

parameters:
  L: 47.5 mm            # beam length (Table 3)
  E: 69 GPa             # Young's modulus, aluminium
  nu: 0.33              # Poisson's ratio
  I: 0.509 mm^4         # second moment of area of one beam
  k: "24*E/(1-nu**2)*I/L**3"   # transverse stiffness of one parallelogram, plate modulus [N/m]
  m_secondary: 0.018    # nominal secondary stage mass [kg]
  dms: 0.0              # fractional deviation of the secondary mass
  Yo: 0.05              # operating point: Y of the primary stage as a fraction of L
  Fx: 0.0               # axial preload on the primary stage along +x [N]

stages:
  p: {mass: 0.284, label: primary stage}
  s: {mass: "m_secondary*(1+dms)", label: secondary stage}

elements:
  # expands to parallelograms d.ps (p -> s along +x) and d.sr (s -> ground along -x)
  - {type: dpfm, name: d, primary: p, secondary: s, reference: ground, direction: +x, length: L, stiffness: k}

inputs:
  Fy: {stage: p, direction: +y}     # drive force on the primary stage [N]
outputs:
  Yp: {stage: p, direction: +y}     # motion of the primary stage [m]
  Xp: {stage: p, direction: +x}     # parasitic X motion of the primary stage [m]

operating_point:
  prescribed:
    - {coordinate: p.y, value: "Yo*L"}   # held by a force on p.y
  loads:
    - {stage: p, direction: +x, force: Fx}

independent: [p.y, s.y]
