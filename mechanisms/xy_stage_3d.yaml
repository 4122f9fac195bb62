# yaml-language-server: $schema=../flexnet.schema.json
# The XY flexure stage of real beams (paper Fig. 1(a); mechanisms/xy_stage_beams.yaml)
# in space: every beam a spatial leaf that bends about both section axes, twists
# (Saint-Venant torsion) and stretches, every stage free to move along z and to turn
# about x, y and z (docs/theory.md, section 16).  The same parameters as
# xy_stage_beams (Ymso, dma..dmh) run the same studies; flexnet.studies.out_of_plane
# asks whether the out-of-plane modes matter (docs/beyond-the-paper.md, "Is
# out-of-plane motion negligible?").
#
# Layout: xy_stage_beams' in the plane z = 0, to the micrometre.  The leaves' height
# H = 25 mm (Table 3) lies along z (`height_axis`, the default +z), centred on z = 0,
# and every stage's centre of mass lies on that mid-height plane, so the stage is
# symmetric about it.  A parallelogram's two leaves lie side by side along their
# thickness, z x direction, s apart, as in the plane.  Each DPFM's first pair of
# leaves (NAME.ps) runs on the line of its primary stage: xy_stage_beams places them
# with `at`, which takes only [x, y] and so cannot be given in a file in space (a
# point there is [x, y, z]); here they are written as their two `beam` entries,
# NAME.ps.1 and NAME.ps.2, with the end points xy_stage_beams' parallelograms give
# their beams.  The second pairs (NAME.sr) are parallelograms, as in the plane.
#
# Material: xy_stage_beams' aluminium with its plate modulus Ep = E/(1-nu^2) for the
# bending and stretching (so that the in-plane dynamics is the planar twin's), and
# `poisson: nu` for the torsion: G = Ep/(2(1+nu)) = 29.1 GPa, 12 % above aluminium's
# E/(2(1+nu)) = 25.9 GPa.  Ep also stiffens the bending across the height, for which
# a real leaf has E: the out-of-plane modes are up to ~6 % high; `--set Ep=E` gives
# E throughout (docs/beyond-the-paper.md quotes both).
#
# Stage inertias [kg m^2].  Each body is a uniform box of its stated mass with the
# in-plane sides xy_stage_beams states (so that Izz is its planar inertia) and a
# depth c = 25 mm along z, the leaves' height H: the bodies of a monolithic flexure
# stage are cut from the plate its leaves are cut from, and a body that clamps a
# leaf over its full height is at least H deep.  A box a (x) by b (y) by c (z) of
# mass m has Ixx = m (b^2 + c^2)/12, Iyy = m (a^2 + c^2)/12, Izz = m (a^2 + b^2)/12:
# - motion stage ms: 284 g, 60 x 60 x 25 mm:
#   Ixx = Iyy = 0.284*(0.06^2 + 0.025^2)/12 = 9.999e-5, Izz = 0.284*2*0.06^2/12 = 1.704e-4;
# - intermediate stages xl, xr, yb, yt: 177 g, 20 x 20 x 25 mm:
#   Ixx = Iyy = 0.177*(0.02^2 + 0.025^2)/12 = 1.512e-5, Izz = 0.177*2*0.02^2/12 = 1.180e-5;
# - secondary bars, 18 g, 105 mm x 5 mm x 25 mm, the long side across their DPFM's
#   leaves (it spans from the first pair of leaves to the second):
#   a, b, g, h (leaves along x, bar along y): Ixx = 0.018*(0.105^2 + 0.025^2)/12 = 1.748e-5,
#   Iyy = 0.018*(0.005^2 + 0.025^2)/12 = 9.75e-7, Izz = 0.018*(0.105^2 + 0.005^2)/12 = 1.658e-5;
#   c, d, e, f (leaves along y, bar along x): Ixx and Iyy exchanged.
#   (Izz is xy_stage_beams' J_secondary; every inertia scales with its mass deviation.)
space: 3d
name: xy_stage_3d
description: XY nanopositioning flexure stage with eight DPFMs of spatial leaves; stages move in space

parameters:
  L: 47.5 mm            # beam length (Table 3)
  H: 25 mm              # beam height, along z (Table 3)
  T: 0.625 mm           # beam thickness (Table 3)
  E: 69 GPa             # Young's modulus, aluminium
  nu: 0.33              # Poisson's ratio: the leaves' torsion, G = Ep/(2(1+nu))
  Ep: "E/(1-nu**2)"     # plate modulus of the wide beams, as xy_stage_beams (docs/theory.md)
  rho: 0                # beam density [kg/m^3]: 0 massless, 2700 aluminium
  s: 10 mm              # separation of the two beams of every parallelogram
  # where each DPFM's first pair of leaves runs (xy_stage_beams' `at` points): the
  # lines of the primary stages and the ends on the secondary bars
  xa: 61 mm             # DPFMs a, b: the leaves end on the bars at x = -/+xa, on ms's line y = 0
  yc: 75 mm             # DPFMs c, d: the leaves end on the bars at y = -/+yc, on ms's line x = 0
  xe: 32 mm             # DPFMs e, f: on the line x = -/+xe of xl and xr ...
  ye: 25 mm             # ... ending on the bars at y = -/+ye
  xg: 94 mm             # DPFMs g, h: ending on the bars at x = +/-xg ...
  yg: 45 mm             # ... on the line y = -/+yg of yb and yt
  m_secondary: 18 g     # nominal secondary stage mass
  m_intermediate: 177 g
  m_motion: 284 g
  bar: 105 mm           # length of a secondary bar
  bar_width: 5 mm
  block: 20 mm          # side of an intermediate stage
  frame: 60 mm          # side of the motion stage
  depth: 25 mm          # every body's extent along z: the leaves' height H (see above)
  J_secondary: "m_secondary*(bar**2 + bar_width**2)/12"          # about z
  J_bar_long: "m_secondary*(bar**2 + depth**2)/12"               # about the bar's width axis
  J_bar_short: "m_secondary*(bar_width**2 + depth**2)/12"        # about the bar's long axis
  J_intermediate: "m_intermediate*2*block**2/12"                 # about z
  J_intermediate_tilt: "m_intermediate*(block**2 + depth**2)/12" # about x and about y
  J_motion: "m_motion*2*frame**2/12"                             # about z
  J_motion_tilt: "m_motion*(frame**2 + depth**2)/12"             # about x and about y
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
  ms: {mass: m_motion, inertia: [J_motion_tilt, J_motion_tilt, J_motion], position: [0, 0, 0], label: motion stage}
  xl: {mass: m_intermediate, inertia: [J_intermediate_tilt, J_intermediate_tilt, J_intermediate], position: [-0.032, -0.090, 0]}
  xr: {mass: m_intermediate, inertia: [J_intermediate_tilt, J_intermediate_tilt, J_intermediate], position: [0.032, 0.090, 0]}
  yb: {mass: m_intermediate, inertia: [J_intermediate_tilt, J_intermediate_tilt, J_intermediate], position: [0.030, -0.045, 0]}
  yt: {mass: m_intermediate, inertia: [J_intermediate_tilt, J_intermediate_tilt, J_intermediate], position: [-0.030, 0.045, 0]}
  # bars of the DPFMs along x (a, b, g, h) are long along y; those along y (c, d, e, f) along x
  a: {mass: "m_secondary*(1+dma)", inertia: ["J_bar_long*(1+dma)", "J_bar_short*(1+dma)", "J_secondary*(1+dma)"], position: [-0.061, -0.044, 0]}
  b: {mass: "m_secondary*(1+dmb)", inertia: ["J_bar_long*(1+dmb)", "J_bar_short*(1+dmb)", "J_secondary*(1+dmb)"], position: [0.061, 0.044, 0]}
  c: {mass: "m_secondary*(1+dmc)", inertia: ["J_bar_short*(1+dmc)", "J_bar_long*(1+dmc)", "J_secondary*(1+dmc)"], position: [0, -0.075, 0]}
  d: {mass: "m_secondary*(1+dmd)", inertia: ["J_bar_short*(1+dmd)", "J_bar_long*(1+dmd)", "J_secondary*(1+dmd)"], position: [0, 0.075, 0]}
  e: {mass: "m_secondary*(1+dme)", inertia: ["J_bar_short*(1+dme)", "J_bar_long*(1+dme)", "J_secondary*(1+dme)"], position: [-0.048, -0.025, 0]}
  f: {mass: "m_secondary*(1+dmf)", inertia: ["J_bar_short*(1+dmf)", "J_bar_long*(1+dmf)", "J_secondary*(1+dmf)"], position: [0.048, 0.025, 0]}
  g: {mass: "m_secondary*(1+dmg)", inertia: ["J_bar_long*(1+dmg)", "J_bar_short*(1+dmg)", "J_secondary*(1+dmg)"], position: [0.094, -0.060, 0]}
  h: {mass: "m_secondary*(1+dmh)", inertia: ["J_bar_long*(1+dmh)", "J_bar_short*(1+dmh)", "J_secondary*(1+dmh)"], position: [-0.094, 0.060, 0]}

elements:
  # DPFM a: ms -> a along -x on ms's line (y = 0); a -> xl along +x
  - {type: beam, name: a.ps.1, from: ms, to: a, start: ["-xa+L", "-s/2", 0], end: ["-xa", "-s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: a.ps.2, from: ms, to: a, start: ["-xa+L", "s/2", 0], end: ["-xa", "s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: a.sr, model: beams, from: a, to: xl, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM b: ms -> b along +x on ms's line; b -> xr along -x
  - {type: beam, name: b.ps.1, from: ms, to: b, start: ["xa-L", "s/2", 0], end: ["xa", "s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: b.ps.2, from: ms, to: b, start: ["xa-L", "-s/2", 0], end: ["xa", "-s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: b.sr, model: beams, from: b, to: xr, direction: -x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM c: ms -> c along -y on ms's line (x = 0); c -> yb along +y
  - {type: beam, name: c.ps.1, from: ms, to: c, start: ["s/2", "-yc+L", 0], end: ["s/2", "-yc", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: c.ps.2, from: ms, to: c, start: ["-s/2", "-yc+L", 0], end: ["-s/2", "-yc", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: c.sr, model: beams, from: c, to: yb, direction: +y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM d: ms -> d along +y on ms's line; d -> yt along -y
  - {type: beam, name: d.ps.1, from: ms, to: d, start: ["-s/2", "yc-L", 0], end: ["-s/2", "yc", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: d.ps.2, from: ms, to: d, start: ["s/2", "yc-L", 0], end: ["s/2", "yc", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: d.sr, model: beams, from: d, to: yt, direction: -y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM e: xl -> e along +y on xl's line (x = -0.032); e -> ground along -y
  - {type: beam, name: e.ps.1, from: xl, to: e, start: ["-xe-s/2", "-ye-L", 0], end: ["-xe-s/2", "-ye", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: e.ps.2, from: xl, to: e, start: ["-xe+s/2", "-ye-L", 0], end: ["-xe+s/2", "-ye", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: e.sr, model: beams, from: e, to: ground, direction: -y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM f: xr -> f along -y on xr's line (x = 0.032); f -> ground along +y
  - {type: beam, name: f.ps.1, from: xr, to: f, start: ["xe+s/2", "ye+L", 0], end: ["xe+s/2", "ye", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: f.ps.2, from: xr, to: f, start: ["xe-s/2", "ye+L", 0], end: ["xe-s/2", "ye", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: f.sr, model: beams, from: f, to: ground, direction: +y,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM g: yb -> g along +x on yb's line (y = -0.045); g -> ground along -x
  - {type: beam, name: g.ps.1, from: yb, to: g, start: ["xg-L", "-yg+s/2", 0], end: ["xg", "-yg+s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: g.ps.2, from: yb, to: g, start: ["xg-L", "-yg-s/2", 0], end: ["xg", "-yg-s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: g.sr, model: beams, from: g, to: ground, direction: -x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM h: yt -> h along -x on yt's line (y = 0.045); h -> ground along +x
  - {type: beam, name: h.ps.1, from: yt, to: h, start: ["-xg+L", "yg-s/2", 0], end: ["-xg", "yg-s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: beam, name: h.ps.2, from: yt, to: h, start: ["-xg+L", "yg+s/2", 0], end: ["-xg", "yg+s/2", 0],
     thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: h.sr, model: beams, from: h, to: ground, direction: +x,
     length: L, separation: s, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}

inputs:
  Fx: {stage: xl, direction: +x}    # X actuator force [N]
  Fy: {stage: yb, direction: +y}    # Y actuator force [N]
  Fxz: {stage: xl, direction: +z}   # force across the plane at the X actuator [N] (a tilted actuator's share)
  Fyz: {stage: yb, direction: +z}   # force across the plane at the Y actuator [N]
outputs:
  Xms: {stage: ms, direction: +x}   # motion stage X [m]
  Yms: {stage: ms, direction: +y}   # motion stage Y [m]
  yaw: {stage: ms, direction: rz}   # motion stage rotation about z [rad]
  Zms: {stage: ms, direction: +z}   # motion stage Z (heave) [m]
  rxms: {stage: ms, direction: rx}  # motion stage rotation about x (roll) [rad]
  ryms: {stage: ms, direction: ry}  # motion stage rotation about y (pitch) [rad]

operating_point:
  prescribed:
    - {coordinate: ms.y, value: "Ymso*L", held_by: Fy}

independent: [ms.x, ms.y]
