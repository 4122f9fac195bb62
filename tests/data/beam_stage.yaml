# A stage on two real beams (flexnet.model.elements.beam): the reference case of
# docs/validation-fe.md ("The beam element against beam finite elements").
# Stage s (0.1 kg, 5e-5 kg m^2 about its position, the origin) is held from ground
# by two beams along +x from (-L, +w/2) and (-L, -w/2) to (0, +w/2) and (0, -w/2),
# bending and stretching with E; it is pushed across them (s.y = push*L) by a force
# on s.y, with its x and its rotation free: the beams shorten (s.x < 0) and the
# upper one, stretched, turns the stage counterclockwise (s.theta > 0).
name: beam_stage
description: A rotating stage on two real beams, pushed across them

parameters:
  L: 47.5 mm            # beam length
  w: 20 mm              # distance between the beams
  T: 0.625 mm           # beam thickness (in plane)
  H: 25 mm              # beam height
  E: 69 GPa             # Young's modulus, for bending and stretching
  push: 0.0             # transverse displacement of the stage, a fraction of L

stages:
  s: {mass: 0.1, inertia: 5e-5, position: [0, 0]}

elements:
  - {type: beam, name: upper, from: ground, to: s, start: ["-L", "w/2"], end: [0, "w/2"],
     thickness: T, height: H, modulus: E}
  - {type: beam, name: lower, from: ground, to: s, start: ["-L", "-w/2"], end: [0, "-w/2"],
     thickness: T, height: H, modulus: E}

inputs:
  F: {stage: s, direction: [0, 1]}    # transverse force [N]
outputs:
  Y: {stage: s, direction: [0, 1]}    # transverse displacement [m]

operating_point:
  prescribed:
    - {coordinate: s.y, value: "push*L", held_by: F}
