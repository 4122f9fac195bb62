# The simple representative 4-DOF flexure mechanism, SR4DOF (flexnet starter;
# Cui, Okwudire & Awtar 2017, Fig. 3).
#
# Motion stage 1 hangs between two DPFMs (secondary stages 2 and 3) whose
# other ends are intermediate stages 4 and 5.  Stages 4 and 5 ride on X
# bearings (their Y is fixed) and are held by springs k4, k5.  A force P on
# stage 4 drives the motion stage in X; at a Y operating point Y1o the beams
# couple X and Y, and the channel P -> X1 can have complex non-minimum-phase
# (CNMP) zeros when the secondary masses differ (dm23 > 0).
# 8 coordinates - 4 constraints = 4 degrees of freedom (x1, y1, y2, y3).
#
# Try:  flexnet modes FILE --set Y1o=0.05
#       flexnet zeros FILE --input P --output X1 --set dm23=0.05
#       flexnet draw FILE --mode 3 --out mode3.png
name: sr4dof
description: Simple representative 4-DOF XY flexure mechanism (starter)

parameters:
  L: 47.5 mm            # beam length
  E: 69 GPa             # Young's modulus (aluminium)
  nu: 0.33              # Poisson's ratio
  I: 0.509 mm^4         # second moment of area of one beam
  k: "24*E/(1-nu**2)*I/L**3"   # parallelogram transverse stiffness, plate modulus [N/m]
  m_secondary: 0.018    # nominal secondary stage mass [kg]
  k_bearing: 4.4 kN/m   # springs on the intermediate stages
  Y1o: 0.05             # operating point: Y of stage 1 as a fraction of L
  dm23: 0.0             # mass asymmetry m2/m3 - 1

stages:                 # positions [m] only place the drawing
  "1": {mass: 0.284, position: [0, 0], label: motion stage}
  "2": {mass: "m_secondary*(1+dm23)", position: ["-1.285*L", "-0.37*L"], label: secondary}
  "3": {mass: m_secondary, position: ["1.285*L", "-0.37*L"], label: secondary}
  "4": {mass: 0.177, fixed: [y], position: ["-0.5*L", "-0.74*L"], label: intermediate}
  "5": {mass: 0.177, fixed: [y], position: ["0.5*L", "-0.74*L"], label: intermediate}

elements:
  # DPFM 1-2-4: stage 1 -> secondary 2 along -x, then 2 -> stage 4 along +x
  - {type: parallelogram, name: "12", from: "1", to: "2", direction: -x, length: L, stiffness: k}
  - {type: parallelogram, name: "24", from: "2", to: "4", direction: +x, length: L, stiffness: k}
  # DPFM 1-3-5: stage 1 -> secondary 3 along +x, then 3 -> stage 5 along -x
  - {type: parallelogram, name: "13", from: "1", to: "3", direction: +x, length: L, stiffness: k}
  - {type: parallelogram, name: "35", from: "3", to: "5", direction: -x, length: L, stiffness: k}
  # springs from the intermediate stages to ground, acting along x
  - {type: spring, name: k4, from: "4", axis: x, stiffness: k_bearing}
  - {type: spring, name: k5, from: "5", axis: x, stiffness: k_bearing}

inputs:
  P: {stage: "4", direction: +x}     # X force on stage 4 [N]
outputs:
  X1: {stage: "1", direction: +x}    # X displacement of stage 1 [m]

operating_point:
  prescribed:
    - {coordinate: 1.y, value: "Y1o*L"}   # held by a force on 1.y

independent: [1.x, 1.y, 2.y, 3.y]
