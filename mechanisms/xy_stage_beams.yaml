# yaml-language-server: $schema=../flexnet.schema.json
# The XY flexure stage (paper Fig. 1(a); mechanisms/xy_stage.yaml) with every
# parallelogram made of two real beams (`model: beams`) and every stage free to
# rotate: the motion stage's yaw (output `yaw`) is a coordinate, and the beams
# stretch and bend at large deflection (docs/theory.md, sections 13-14).
#
# Layout: the stages sit where mechanisms/xy_stage.yaml draws them (positions at
# rest are their centres of mass); each DPFM's first pair of beams runs on the
# line of its primary stage (`at`), its second pair ends on its reference stage.
# The secondary bars are 18 g, 105 mm x 5 mm; the intermediate stages 177 g
# blocks 20 mm square; the motion stage 284 g, 60 mm square.  Beams 10 mm apart.
name: xy_stage_beams
description: XY nanopositioning flexure stage with eight DPFMs of real beams; stages rotate

parameters:
  L: 47.5 mm            # beam length (Table 3)
  H: 25 mm              # beam height
  T: 0.625 mm           # beam thickness
  E: 69 GPa             # Young's modulus, aluminium
  nu: 0.33
  Ep: "E/(1-nu**2)"     # plate modulus of the wide beams (docs/theory.md)
  rho: 0                # beam density [kg/m^3]: 0 massless, 2700 aluminium
  s: 10 mm              # separation of the two beams of every parallelogram
  m_secondary: 18 g     # nominal secondary stage mass
  m_intermediate: 177 g
  m_motion: 284 g
  bar: 105 mm           # length of a secondary bar (5 mm wide)
  bar_width: 5 mm
  block: 20 mm          # side of an intermediate stage
  frame: 60 mm          # side of the motion stage
  J_secondary: "m_secondary*(bar**2 + bar_width**2)/12"
  J_intermediate: "m_intermediate*2*block**2/12"
  J_motion: "m_motion*2*frame**2/12"
  Ymso: 0.0             # operating point: Y of the motion stage as a fraction of L
  dma: 0.0
  dmb: 0.0
  dmc: 0.0
  dmd: 0.0
  dme: 0.0
  dmf: 0.0
  dmg: 0.0
  dmh: 0.0

stages:
  ms: {mass: m_motion, inertia: J_motion, position: [0, 0], label: motion stage}
  xl: {mass: m_intermediate, inertia: J_intermediate, position: [-0.032, -0.090]}
  xr: {mass: m_intermediate, inertia: J_intermediate, position: [0.032, 0.090]}
  yb: {mass: m_intermediate, inertia: J_intermediate, position: [0.030, -0.045]}
  yt: {mass: m_intermediate, inertia: J_intermediate, position: [-0.030, 0.045]}
  a: {mass: "m_secondary*(1+dma)", inertia: "J_secondary*(1+dma)", position: [-0.061, -0.044]}
  b: {mass: "m_secondary*(1+dmb)", inertia: "J_secondary*(1+dmb)", position: [0.061, 0.044]}
  c: {mass: "m_secondary*(1+dmc)", inertia: "J_secondary*(1+dmc)", position: [0, -0.075]}
  d: {mass: "m_secondary*(1+dmd)", inertia: "J_secondary*(1+dmd)", position: [0, 0.075]}
  e: {mass: "m_secondary*(1+dme)", inertia: "J_secondary*(1+dme)", position: [-0.048, -0.025]}
  f: {mass: "m_secondary*(1+dmf)", inertia: "J_secondary*(1+dmf)", position: [0.048, 0.025]}
  g: {mass: "m_secondary*(1+dmg)", inertia: "J_secondary*(1+dmg)", position: [0.094, -0.06]}
  h: {mass: "m_secondary*(1+dmh)", inertia: "J_secondary*(1+dmh)", position: [-0.094, 0.06]}

elements:
  # DPFM a: ms -> a along -x, centred on ms's line; a -> xl along +x
  - {type: parallelogram, name: a.ps, model: beams, from: ms, to: a, direction: -x,
     at: [-0.061, 0], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: a.sr, model: beams, from: a, to: xl, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM b: ms -> b along +x, centred on ms's line; b -> xr along -x
  - {type: parallelogram, name: b.ps, model: beams, from: ms, to: b, direction: +x,
     at: [0.061, 0], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: b.sr, model: beams, from: b, to: xr, direction: -x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM c: ms -> c along -y, centred on ms's line; c -> yb along +y
  - {type: parallelogram, name: c.ps, model: beams, from: ms, to: c, direction: -y,
     at: [0, -0.075], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: c.sr, model: beams, from: c, to: yb, direction: +y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM d: ms -> d along +y, centred on ms's line; d -> yt along -y
  - {type: parallelogram, name: d.ps, model: beams, from: ms, to: d, direction: +y,
     at: [0, 0.075], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: d.sr, model: beams, from: d, to: yt, direction: -y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM e: xl -> e along +y, centred on xl's line; e -> ground along -y
  - {type: parallelogram, name: e.ps, model: beams, from: xl, to: e, direction: +y,
     at: [-0.032, -0.025], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: e.sr, model: beams, from: e, to: ground, direction: -y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM f: xr -> f along -y, centred on xr's line; f -> ground along +y
  - {type: parallelogram, name: f.ps, model: beams, from: xr, to: f, direction: -y,
     at: [0.032, 0.025], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: f.sr, model: beams, from: f, to: ground, direction: +y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM g: yb -> g along +x, centred on yb's line; g -> ground along -x
  - {type: parallelogram, name: g.ps, model: beams, from: yb, to: g, direction: +x,
     at: [0.094, -0.045], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: g.sr, model: beams, from: g, to: ground, direction: -x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM h: yt -> h along -x, centred on yt's line; h -> ground along +x
  - {type: parallelogram, name: h.ps, model: beams, from: yt, to: h, direction: -x,
     at: [-0.094, 0.045], length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: h.sr, model: beams, from: h, to: ground, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, density: rho}

inputs:
  Fx: {stage: xl, direction: +x}    # X actuator force [N]
  Fy: {stage: yb, direction: +y}    # Y actuator force [N]
outputs:
  Xms: {stage: ms, direction: +x}   # motion stage X [m]
  Yms: {stage: ms, direction: +y}   # motion stage Y [m]
  yaw: {stage: ms, direction: theta}  # motion stage rotation [rad]

operating_point:
  prescribed:
    - {coordinate: ms.y, value: "Ymso*L", held_by: Fy}

independent: [ms.x, ms.y]
