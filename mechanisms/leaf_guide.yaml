# yaml-language-server: $schema=../flexnet.schema.json
# A parallel leaf-spring guide: a stage held from ground by two parallel steel
# leaves (`model: beams`), the sizing example of docs/statics.md.  The leaves run
# along +x from ground to the stage, their centre lines `s` apart; the stage's
# reference point lies on the leaf-tip plane, midway between the leaves.
#
# Slender beams bend with Young's modulus here (the leaves of a 3-D beam model
# twist and bend about both axes with E); docs/theory.md says when a wide blade's
# plate modulus E/(1-nu^2) applies instead.
name: leaf_guide
description: Parallel leaf-spring guide of two steel leaves, for stresses, range and buckling

parameters:
  L: 50 mm              # leaf length
  T: 0.5 mm             # leaf thickness (in plane)
  H: 20 mm              # leaf height (out of plane)
  s: 30 mm              # distance between the leaves' centre lines
  E: 210 GPa            # Young's modulus, steel
  sigma_allow: 600 MPa  # allowed stress of the leaves (spring steel, with margin)
  stroke: 0.01          # operating point: the stage's y as a fraction of L
  Fx: 0 N               # axial load on the stage along +x (negative: compression)

stages:
  stage: {mass: 0.2, inertia: 1e-4, position: [L, 0], label: guided stage}

elements:
  - {type: parallelogram, name: leaves, model: beams, from: ground, to: stage, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: E, strength: sigma_allow}

inputs:
  Fy: {stage: stage, direction: +y}     # drive force along the guided direction [N]
outputs:
  Y: {stage: stage, direction: +y}      # the guided motion [m]
  X: {stage: stage, direction: +x}      # parasitic motion along the leaves [m]

operating_point:
  prescribed:
    - {coordinate: stage.y, value: "stroke*L"}   # held by a force on stage.y
  loads:
    - {stage: stage, direction: +x, force: Fx}
