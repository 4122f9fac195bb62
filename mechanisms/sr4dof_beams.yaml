# yaml-language-server: $schema=../flexnet.schema.json
# SR4DOF built from real beams: the paper's Fig. 3 mechanism (mechanisms/sr4dof.yaml)
# with every parallelogram made of two beams (`model: beams`) that stretch, bend at
# large deflection and let the stages rotate.  docs/theory.md ("Beams") has the model.
#
# Layout (all positions at rest, stage 1 at the origin).  Each DPFM is nested about
# the x axis: stage 1 reaches the secondary stage (2, 3) through the outer pair of
# beams (separation `s_out`), the secondary stage reaches the intermediate stage
# (4, 5) through the inner pair (`s_in`), all beams L long, so the intermediate
# stages sit at x = ±L/2 inside stage 1's frame and the secondary bars at ±3L/2.
# Stage inertias are those of a 100 mm × 100 mm motion-stage frame (0.284 kg) and of
# 50 mm × 8 mm secondary bars (18 g); stages 4 and 5 ride on X bearings that also
# hold their rotation.
name: sr4dof_beams
description: SR4DOF (Cui, Okwudire, Awtar 2017, Fig. 3) with parallelograms of real beams

parameters:
  L: 47.5 mm            # beam length (Table 3)
  H: 25 mm              # beam height
  T: 0.625 mm           # beam thickness
  E: 69 GPa             # Young's modulus, aluminium
  nu: 0.33              # Poisson's ratio
  # Wide beams (H/T = 40) bend and stretch with the plate modulus E/(1-nu^2); it gives
  # the ideal model's k = 24 E' I / L^3 = 8826 N/m per pair (docs/theory.md).
  Ep: "E/(1-nu**2)"
  rho: 0                # beam density [kg/m^3]; 2700 for aluminium beams
  s_out: 40 mm          # separation of the beams from stage 1 to a secondary stage
  s_in: 20 mm           # separation of the beams from a secondary to an intermediate stage
  m_secondary: 0.018    # nominal secondary stage mass [kg]
  J_motion: "0.284*(0.1**2 + 0.1**2)/12"       # motion stage, 100 mm x 100 mm [kg m^2]
  a_secondary: 50 mm    # secondary bar, 50 mm x 8 mm in the plane
  b_secondary: 8 mm
  J_secondary: "m_secondary*(a_secondary**2 + b_secondary**2)/12"  # [kg m^2]
  Y1o: 0.05             # operating point: Y displacement of stage 1 as a fraction of L
  dm23: 0.0             # mass asymmetry m2/m3 - 1

stages:
  "1": {mass: 0.284, inertia: J_motion, position: [0, 0], label: motion stage}
  "2": {mass: "m_secondary*(1+dm23)", inertia: "J_secondary*(1+dm23)", position: ["-1.5*L", 0], label: secondary}
  "3": {mass: m_secondary, inertia: J_secondary, position: ["1.5*L", 0], label: secondary}
  "4": {mass: 0.177, fixed: [y], position: ["-0.5*L", 0], label: intermediate}
  "5": {mass: 0.177, fixed: [y], position: ["0.5*L", 0], label: intermediate}

elements:
  # DPFM 1-2-4: stage 1 -> secondary 2 along -x (outer beams), 2 -> intermediate 4 along +x (inner)
  - {type: parallelogram, name: "12", model: beams, from: "1", to: "2", direction: -x, length: L,
     separation: s_out, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: "24", model: beams, from: "2", to: "4", direction: +x, length: L,
     separation: s_in, thickness: T, height: H, modulus: Ep, density: rho}
  # DPFM 1-3-5: stage 1 -> secondary 3 along +x, 3 -> intermediate 5 along -x
  - {type: parallelogram, name: "13", model: beams, from: "1", to: "3", direction: +x, length: L,
     separation: s_out, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: parallelogram, name: "35", model: beams, from: "3", to: "5", direction: -x, length: L,
     separation: s_in, thickness: T, height: H, modulus: Ep, density: rho}
  - {type: spring, name: k4, from: "4", axis: x, stiffness: 4.4 kN/m}
  - {type: spring, name: k5, from: "5", axis: x, stiffness: 4.4 kN/m}

inputs:
  P: {stage: "4", direction: +x}      # X force on stage 4 [N]
outputs:
  X1: {stage: "1", direction: +x}     # X displacement of stage 1 [m]
  theta1: {stage: "1", direction: theta}  # yaw of the motion stage [rad]

operating_point:
  prescribed:
    - {coordinate: 1.y, value: "Y1o*L"}   # held by a force on 1.y

independent: [1.x, 1.y, 2.y, 3.y]
