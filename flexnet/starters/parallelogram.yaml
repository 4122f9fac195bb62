# A single parallelogram flexure guiding one stage (flexnet starter).
#
# Two parallel beams of length L join the stage to ground.  The stage moves
# freely across the beams (Y here, stiffness k) and, by the arc-length law
# d.r = -(3/5) t^2 / L, is pulled back along them (X) as it does: 2 coordinates,
# 1 constraint, 1 degree of freedom.
#
# Try:  flexnet info FILE ; flexnet modes FILE ; flexnet draw FILE --out stage.png
name: parallelogram
description: One stage guided in Y by a parallelogram flexure to ground

parameters:            # numbers are SI; strings may carry units or use earlier parameters
  L: 47.5 mm           # beam length
  T: 0.625 mm          # beam thickness (in the plane)
  H: 25 mm             # beam height (out of the plane)
  E: 69 GPa            # Young's modulus (aluminium)
  nu: 0.33             # Poisson's ratio
  m: 0.284             # stage mass [kg]
  Yo: 0.0              # operating point: stage Y as a fraction of L

stages:
  stage: {mass: m, position: [0, 0], label: guided stage}   # position [m] is for drawings only

elements:
  # Beams from ground to the stage along +x.  `beam:` gives the geometry; the
  # transverse stiffness is then 2 * 12 E' I / L^3 with the plate modulus
  # E' = E/(1-nu^2) (write `stiffness: ...` in N/m instead to give it directly).
  - type: parallelogram
    name: flexure
    from: ground
    to: stage
    direction: +x
    length: L
    beam: {thickness: T, height: H, E: E, nu: nu}

inputs:
  F: {stage: stage, direction: +y}     # force on the stage [N]
outputs:
  Y: {stage: stage, direction: +y}     # stage motion across the beams [m]
  X: {stage: stage, direction: +x}     # parasitic motion along the beams [m]

operating_point:
  prescribed:
    - {coordinate: stage.y, value: "Yo*L"}   # held by a force on stage.y
