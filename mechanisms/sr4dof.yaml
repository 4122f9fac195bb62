# yaml-language-server: $schema=../flexnet.schema.json
# SR4DOF: the simple representative 4-DOF flexure mechanism (paper Fig. 3).
# Stage 1 (motion stage) is joined to intermediate stages 4 and 5 by two DPFMs
# with secondary stages 2 and 3; 4 and 5 ride on X bearings with springs k4, k5.
name: sr4dof
description: Simple representative 4-DOF XY flexure mechanism (Cui, Okwudire, Awtar 2017, Fig. 3)

parameters:
  L: 47.5 mm            # beam length (Table 3)
  H: 25 mm              # beam height
  T: 0.625 mm           # beam thickness
  E: 69 GPa             # Young's modulus, aluminium
  nu: 0.33              # Poisson's ratio
  I: 0.509 mm^4         # second moment of area of one beam, H*T^3/12 (Table 3)
  # Transverse stiffness of a parallelogram (two beams) with the plate modulus
  # E/(1-nu^2): 8826 N/m (docs/theory.md, section 2, the bending modulus).
  k: "24*E/(1-nu**2)*I/L**3"
  rho: 0                # beam density [kg/m^3]: 0 is the paper's massless beams,
                        # 2700 aluminium (4.0 g per parallelogram, docs/theory.md)
  m_secondary: 0.018    # nominal secondary stage mass [kg]
  Y1o: 0.05             # operating point: Y displacement of stage 1 as a fraction of L
  dm23: 0.0             # mass asymmetry m2/m3 - 1

stages:
  "1": {mass: 0.284, position: [0, 0], label: motion stage}
  "2": {mass: "m_secondary*(1+dm23)", position: ["-1.285*L", "-0.37*L"], label: secondary}
  "3": {mass: m_secondary, position: ["1.285*L", "-0.37*L"], label: secondary}
  "4": {mass: 0.177, fixed: [y], position: ["-0.5*L", "-0.74*L"], label: intermediate}
  "5": {mass: 0.177, fixed: [y], position: ["0.5*L", "-0.74*L"], label: intermediate}

elements:
  # DPFM 1-2-4: stage 1 -> secondary 2 along -x, 2 -> intermediate 4 along +x
  - {type: parallelogram, name: "12", from: "1", to: "2", direction: -x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: parallelogram, name: "24", from: "2", to: "4", direction: +x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  # DPFM 1-3-5: stage 1 -> secondary 3 along +x, 3 -> intermediate 5 along -x
  - {type: parallelogram, name: "13", from: "1", to: "3", direction: +x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: parallelogram, name: "35", from: "3", to: "5", direction: -x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}
  - {type: spring, name: k4, from: "4", axis: x, stiffness: 4.4 kN/m}
  - {type: spring, name: k5, from: "5", axis: x, stiffness: 4.4 kN/m}

inputs:
  P: {stage: "4", direction: +x}      # X force on stage 4 [N]
outputs:
  X1: {stage: "1", direction: +x}     # X displacement of stage 1 [m]

operating_point:
  prescribed:
    - {coordinate: 1.y, value: "Y1o*L"}   # held by a force on 1.y (F_Y1o)

independent: [1.x, 1.y, 2.y, 3.y]
