# The leaf guide of mechanisms/leaf_guide.yaml with its stage free (nothing
# prescribed), under an axial load Fx and a lateral load Fy: the buckling and
# range-of-motion references of tests/test_design_statics.py; its ideal twin is
# tests/data/leaf_guide_free_ideal.yaml (the same leaves as one ideal parallelogram).
name: leaf_guide_free
description: Leaf guide with a free stage under axial and lateral loads
parameters:
  L: 50 mm
  T: 0.5 mm
  H: 20 mm
  s: 30 mm
  E: 210 GPa
  Fx: -1 N
  Fy: 0 N
stages:
  stage: {mass: 0.2, inertia: 1e-4, position: [L, 0]}
elements:
  - {type: parallelogram, name: leaves, model: beams, from: ground, to: stage, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: E}
inputs:
  F: {stage: stage, direction: +y}
outputs:
  Y: {stage: stage, direction: +y}
operating_point:
  loads:
    - {stage: stage, direction: +x, force: Fx}
    - {stage: stage, direction: +y, force: Fy}
