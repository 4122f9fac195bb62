# yaml-language-server: $schema=../flexnet.schema.json
# A displacement amplifier: a lever on a cross-spring pivot of two beams, driven at
# its short arm through a thin link and driving a guided output stage through
# another.  The lever rotates (its `theta` is a coordinate), the pivot beams bend
# and stretch, the links carry the force along their axis: no model of ideal
# parallelograms alone can express it (docs/theory.md, sections 13-14).
#
# Geometry at rest [mm]: pivot at the origin, the two pivot beams crossing there
# from ground at (-a, -a) and (a, -a) to the lever at (a, a) and (-a, a); input link
# from the input stage to the lever at x = -r_in, output link from the lever at
# x = r_out to the output stage; both stages guided along y by parallelograms.
name: lever_amplifier
description: Lever amplifier on a cross-spring beam pivot (ratio r_out/r_in), input and output stages guided in y

parameters:
  E: 69 GPa             # aluminium
  a: 5 mm               # half-size of the cross-spring pivot (beams 2*sqrt(2)*a long)
  T_pivot: 0.3 mm       # pivot beam thickness
  T_link: 0.4 mm        # link beam thickness
  H: 10 mm              # beam height (out of plane)
  r_in: 10 mm           # input arm
  r_out: 40 mm          # output arm
  link: 10 mm           # link beam length
  m_lever: 20 g         # the lever: a bar 60 mm x 8 mm
  bar: 60 mm
  bar_width: 8 mm
  J_lever: "m_lever*(bar**2 + bar_width**2)/12"
  k_guide: 2 kN/m       # transverse stiffness of each guiding parallelogram
  push: 0.2 mm          # operating point: input stage displacement

stages:
  lever: {mass: m_lever, inertia: J_lever, position: ["(r_out - r_in)/2", 0], label: lever}
  in: {mass: 50 g, position: ["-r_in", "-a - link"], label: input stage}
  out: {mass: 20 g, position: ["r_out", "a + link"], label: output stage}

elements:
  # cross-spring pivot
  - {type: beam, name: pivot1, from: ground, to: lever, start: ["-a", "-a"], end: [a, a],
     thickness: T_pivot, height: H, modulus: E}
  - {type: beam, name: pivot2, from: ground, to: lever, start: [a, "-a"], end: ["-a", a],
     thickness: T_pivot, height: H, modulus: E}
  # links along y: they push and pull the lever's arms
  - {type: beam, name: link_in, from: in, to: lever, start: ["-r_in", "-a - link"], end: ["-r_in", "-a"],
     thickness: T_link, height: H, modulus: E}
  - {type: beam, name: link_out, from: lever, to: out, start: [r_out, a], end: [r_out, "a + link"],
     thickness: T_link, height: H, modulus: E}
  # guides: the input and output stages move along y
  - {type: parallelogram, name: guide_in, from: ground, to: in, direction: +x, length: 30 mm, stiffness: k_guide}
  - {type: parallelogram, name: guide_out, from: ground, to: out, direction: -x, length: 30 mm, stiffness: k_guide}

inputs:
  F: {stage: in, direction: +y}       # input force [N]
outputs:
  Y_in: {stage: in, direction: +y}    # input stroke [m]
  Y_out: {stage: out, direction: +y}  # output stroke [m]
  tilt: {stage: lever, direction: theta}  # lever rotation [rad]

operating_point:
  prescribed:
    - {coordinate: in.y, value: push, held_by: F}
