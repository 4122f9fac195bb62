# yaml-language-server: $schema=../flexnet.schema.json
# The parallel leaf-spring guide of leaf_guide.yaml in space: a stage held from
# ground by two parallel steel leaves, which here bend about both section axes,
# twist (Saint-Venant torsion) and stretch.  The leaves run along +x from ground
# to the stage, 0.5 mm thick along y, 20 mm high along z (`height_axis`, the
# default +z), their centre lines `s` apart along y; the stage's reference point
# lies on the leaf-tip plane, midway between the leaves.  Its six modes and its
# support stiffness, and how they fall with the stroke, are the comparison with
# the 3-D beam finite elements of docs/validation-fe.md ("Beams in space").
space: 3d
name: leaf_guide_3d
description: Parallel leaf-spring guide of two steel leaves, in space (support stiffness and out-of-plane modes)

parameters:
  L: 50 mm              # leaf length
  T: 0.5 mm             # leaf thickness (along y)
  H: 20 mm              # leaf height (along z)
  s: 30 mm              # distance between the leaves' centre lines
  E: 210 GPa            # Young's modulus, steel
  nu: 0.3               # Poisson's ratio: G = E/(2(1+nu)) twists the leaves
  stroke: 0.0           # operating point: the stage's y as a fraction of L

stages:
  # 0.2 kg; 1e-4 kg m^2 about each axis through the reference point (a compact
  # aluminium block some 40 mm across: m(a^2+b^2)/12 = 0.2*(0.04^2+0.04^2)/12 = 5e-5,
  # rounded up for its clamps)
  stage: {mass: 0.2, inertia: [1e-4, 1e-4, 1e-4], position: [L, 0, 0], label: guided stage}

elements:
  - {type: parallelogram, name: leaves, model: beams, from: ground, to: stage, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: E, poisson: nu}

inputs:
  Fy: {stage: stage, direction: +y}     # drive force along the guided direction [N]
  Fz: {stage: stage, direction: +z}     # a force across the leaves' height [N]
outputs:
  Y: {stage: stage, direction: +y}      # the guided motion [m]
  Z: {stage: stage, direction: +z}      # the supported direction [m]

operating_point:
  prescribed:
    - {coordinate: stage.y, value: "stroke*L", held_by: Fy}
