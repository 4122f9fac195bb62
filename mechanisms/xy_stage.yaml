# yaml-language-server: $schema=../flexnet.schema.json
# The full XY flexure stage (paper Fig. 1(a)) laid out as in docs/theory.md, section 11:
# a motion stage `ms`, intermediate stages xl, xr (guided in X) and yb, yt
# (guided in Y), and eight DPFMs with secondary stages a..h.  The labelling
# of a..h is this project's (the paper's figure is not in its text).
name: xy_stage
description: Large-range XY nanopositioning flexure stage with eight DPFMs (13 stages, 16 parallelograms)

parameters:
  L: 47.5 mm            # beam length (Table 3)
  H: 25 mm              # beam height (Table 3)
  T: 0.625 mm           # beam thickness (Table 3)
  E: 69 GPa
  nu: 0.33
  I: 0.509 mm^4
  k: "24*E/(1-nu**2)*I/L**3"   # parallelogram transverse stiffness, plate modulus [N/m]
  rho: 0                        # beam density [kg/m^3]: 0 massless (the paper), 2700 aluminium
  m_secondary: 0.018            # nominal secondary stage mass [kg]
  Xmso: 0.0                     # operating point: X of the motion stage as a fraction of L
  Ymso: 0.0                     # operating point: Y of the motion stage as a fraction of L
  dma: 0.0                      # fractional deviation of secondary mass a
  dmb: 0.0                      # fractional deviation of secondary mass b
  dmc: 0.0                      # fractional deviation of secondary mass c
  dmd: 0.0                      # fractional deviation of secondary mass d
  dme: 0.0                      # fractional deviation of secondary mass e
  dmf: 0.0                      # fractional deviation of secondary mass f
  dmg: 0.0                      # fractional deviation of secondary mass g
  dmh: 0.0                      # fractional deviation of secondary mass h

stages:
  ms: {mass: 0.284, position: [0, 0], label: motion stage}
  xl: {mass: 0.177, position: [-0.032, -0.090]}
  xr: {mass: 0.177, position: [0.032, 0.090]}
  yb: {mass: 0.177, position: [0.030, -0.045]}
  yt: {mass: 0.177, position: [-0.030, 0.045]}
  a: {mass: "m_secondary*(1+dma)", position: [-0.061, -0.044]}
  b: {mass: "m_secondary*(1+dmb)", position: [0.061, 0.044]}
  c: {mass: "m_secondary*(1+dmc)", position: [0, -0.075]}
  d: {mass: "m_secondary*(1+dmd)", position: [0, 0.075]}
  e: {mass: "m_secondary*(1+dme)", position: [-0.048, -0.025]}
  f: {mass: "m_secondary*(1+dmf)", position: [0.048, 0.025]}
  g: {mass: "m_secondary*(1+dmg)", position: [0.094, -0.060]}
  h: {mass: "m_secondary*(1+dmh)", position: [-0.094, 0.060]}

elements:
  # DPFM: primary -> secondary along `direction`, secondary -> reference along its opposite
  - {type: dpfm, name: a, primary: ms, secondary: a, reference: xl, direction: -x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: b, primary: ms, secondary: b, reference: xr, direction: +x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: c, primary: ms, secondary: c, reference: yb, direction: -y, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: d, primary: ms, secondary: d, reference: yt, direction: +y, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: e, primary: xl, secondary: e, reference: ground, direction: +y, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: f, primary: xr, secondary: f, reference: ground, direction: -y, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: g, primary: yb, secondary: g, reference: ground, direction: +x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: dpfm, name: h, primary: yt, secondary: h, reference: ground, direction: -x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}

inputs:
  Fx: {stage: xl, direction: +x}    # X actuator force [N]
  Fy: {stage: yb, direction: +y}    # Y actuator force [N]
outputs:
  Xms: {stage: ms, direction: +x}   # motion stage X [m]
  Yms: {stage: ms, direction: +y}   # motion stage Y [m]

operating_point:
  prescribed:
    - {coordinate: ms.x, value: "Xmso*L", held_by: Fx}
    - {coordinate: ms.y, value: "Ymso*L", held_by: Fy}
