# yaml-language-server: $schema=../flexnet.schema.json
# SR4DOF in space: the mechanism of mechanisms/sr4dof_beams.yaml (paper Fig. 3, its
# parallelograms made of real beams) with every beam a spatial leaf that bends about
# both section axes, twists (Saint-Venant torsion) and stretches, and every stage
# that rotates free to turn about x, y and z (docs/theory.md, section 16).
#
# Layout: that of sr4dof_beams in the plane z = 0 (stage 1 at the origin, the
# secondary stages at x = -/+1.5 L, the intermediate stages at -/+0.5 L); the leaves'
# height H lies along z (`height_axis`, the default +z) and is centred on z = 0, so
# every stage's centre of mass is on the leaves' mid-height plane.  A parallelogram's
# two leaves lie side by side along their thickness, z x direction = y here, s_out
# or s_in apart, as in the plane.
#
# Material: sr4dof_beams' aluminium with its plate modulus Ep = E/(1-nu^2) for the
# bending and stretching (so that the in-plane modes are the planar twin's, see
# below), and `poisson: nu` for the torsion: G = Ep/(2(1+nu)) = 29.1 GPa, 12 % above
# aluminium's E/(2(1+nu)) = 25.9 GPa.  Ep also stiffens the bending across the
# height, for which a real leaf has E: the out-of-plane modes are therefore up to
# ~6 % high; `--set Ep=E` gives E throughout (docs/beyond-the-paper.md,
# "Is out-of-plane motion negligible?", quotes both).
#
# Stage inertias [kg m^2]: each body a uniform box of its stated mass, its in-plane
# sides those sr4dof_beams states (so that Izz is its planar inertia) and its depth
# along z the leaves' height H = 25 mm: the stages of a monolithic flexure stage are
# cut from the plate its leaves are cut from, and a body that clamps a leaf over its
# full height is at least H deep.  A box a (x) by b (y) by c (z) of mass m has
#   Ixx = m (b^2 + c^2)/12,  Iyy = m (a^2 + c^2)/12,  Izz = m (a^2 + b^2)/12.
# - stage 1, the motion stage: 0.284 kg, 100 mm x 100 mm x 25 mm:
#   Ixx = Iyy = 0.284*(0.1^2 + 0.025^2)/12 = 2.515e-4, Izz = 0.284*(2*0.1^2)/12 = 4.733e-4;
# - stages 2, 3, the secondary bars: 18 g, 8 mm along x (between the two pairs of
#   leaves), 50 mm along y (spanning the outer pair, s_out = 40 mm apart), 25 mm deep:
#   Ixx = 0.018*(0.05^2 + 0.025^2)/12 = 4.688e-6, Iyy = 0.018*(0.008^2 + 0.025^2)/12
#   = 1.034e-6, Izz = 0.018*(0.008^2 + 0.05^2)/12 = 3.846e-6 (sr4dof_beams' J_secondary);
# - stages 4, 5 ride on X bearings that hold their y, z and every rotation (as in the
#   plane, where they do not turn): no inertia, `fixed: [y, z]`.
#
# The X bearings' springs k4 = k5 = 4.4 kN/m (a `spring` acts only in the plane) are
# each a leaf from ground to the intermediate stage along +y, bending along x:
# clamped at both ends (the stage does not turn), it has k = 12 E I/l^3, its thickness
# T_k chosen for 4.4 kN/m exactly; its stiffness along y and z and in rotation acts on
# coordinates the bearing holds.  It bends by the intermediate stage's x motion alone, a
# fraction of a millimetre (under 1 % of l_k at Y1o = 10 %), where its cubic sub-elements
# are all but exact: `segments: 4` gives the frequencies of 24 sub-elements to 2e-10
# over Y1o = 0 ... 10 % (the leaves of the parallelograms keep the default 24).
#
# In-plane modes against sr4dof_beams (Y1o = 5 %, dm23 = 0, massless beams; the
# numbers of docs/beyond-the-paper.md, "Is out-of-plane motion negligible?"):
#   sr4dof_beams (8 sub-elements per beam): 18.1838, 27.6258, 155.7694, 157.3552, 641.01 ... Hz;
#   this file (24 sub-elements per leaf):   18.1838, 27.6258, 155.7693, 157.3551, 640.97 ... Hz:
#   the first four within 9.2e-7, all eleven within 7.7e-5 (the modes above 600 Hz
#   stretch the beams, and the chain of sub-elements converges as 1/N^2); with
#   `segments: 8` on every leaf the two agree to 3.2e-10 (the planar sub-element exactly).
# The nine out-of-plane modes start at 414.9 Hz (the motion stage's roll, 1.rx), then
# 971.9 and 1474.8 Hz.
space: 3d
name: sr4dof_3d
description: SR4DOF (Cui, Okwudire, Awtar 2017, Fig. 3) of spatial leaves; stages turn about x, y, z

parameters:
  L: 47.5 mm            # beam length (Table 3)
  H: 25 mm              # beam height, along z (Table 3)
  T: 0.625 mm           # beam thickness, along y (Table 3)
  E: 69 GPa             # Young's modulus, aluminium
  nu: 0.33              # Poisson's ratio: the leaves' torsion, G = Ep/(2(1+nu))
  Ep: "E/(1-nu**2)"     # plate modulus of the wide beams, as sr4dof_beams (docs/theory.md)
  rho: 0                # beam density [kg/m^3]; 2700 for aluminium beams
  s_out: 40 mm          # separation of the beams from stage 1 to a secondary stage
  s_in: 20 mm           # separation of the beams from a secondary to an intermediate stage
  m_motion: 0.284       # motion stage mass [kg]
  m_secondary: 0.018    # nominal secondary stage mass [kg]
  depth: 25 mm          # every body's extent along z: the leaves' height H (see above)
  a_motion: 100 mm      # motion stage, 100 mm x 100 mm in the plane
  a_secondary: 8 mm     # secondary bar along x
  b_secondary: 50 mm    # secondary bar along y
  Ixx_motion: "m_motion*(a_motion**2 + depth**2)/12"
  Izz_motion: "m_motion*(2*a_motion**2)/12"
  Ixx_secondary: "m_secondary*(b_secondary**2 + depth**2)/12"
  Iyy_secondary: "m_secondary*(a_secondary**2 + depth**2)/12"
  Izz_secondary: "m_secondary*(a_secondary**2 + b_secondary**2)/12"
  k_bearing: 4.4 kN/m   # X spring of each intermediate stage (paper Table 3)
  l_k: 40 mm            # length of the leaf that makes it
  H_k: 10 mm            # its height, along z
  T_k: "(k_bearing*l_k**3/(E*H_k))**(1/3)"   # its thickness: 12 E (H_k T_k^3/12)/l_k^3 = k_bearing
  Y1o: 0.05             # operating point: Y displacement of stage 1 as a fraction of L
  dm23: 0.0             # mass asymmetry m2/m3 - 1

stages:
  "1": {mass: m_motion, inertia: [Ixx_motion, Ixx_motion, Izz_motion], position: [0, 0, 0], label: motion stage}
  "2": {mass: "m_secondary*(1+dm23)",
        inertia: ["Ixx_secondary*(1+dm23)", "Iyy_secondary*(1+dm23)", "Izz_secondary*(1+dm23)"],
        position: ["-1.5*L", 0, 0], label: secondary}
  "3": {mass: m_secondary, inertia: [Ixx_secondary, Iyy_secondary, Izz_secondary],
        position: ["1.5*L", 0, 0], label: secondary}
  "4": {mass: 0.177, fixed: [y, z], position: ["-0.5*L", 0, 0], label: intermediate}
  "5": {mass: 0.177, fixed: [y, z], position: ["0.5*L", 0, 0], label: intermediate}

elements:
  # DPFM 1-2-4: stage 1 -> secondary 2 along -x (outer leaves), 2 -> intermediate 4 along +x (inner)
  - {type: parallelogram, name: "12", model: beams, from: "1", to: "2", direction: -x, length: L,
     separation: s_out, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: "24", model: beams, from: "2", to: "4", direction: +x, length: L,
     separation: s_in, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # DPFM 1-3-5: stage 1 -> secondary 3 along +x, 3 -> intermediate 5 along -x
  - {type: parallelogram, name: "13", model: beams, from: "1", to: "3", direction: +x, length: L,
     separation: s_out, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  - {type: parallelogram, name: "35", model: beams, from: "3", to: "5", direction: -x, length: L,
     separation: s_in, thickness: T, height: H, modulus: Ep, poisson: nu, density: rho}
  # the X springs of the bearings: a leaf from ground along +y to each intermediate stage
  - {type: beam, name: k4, from: ground, to: "4", start: ["-0.5*L", "-l_k", 0], end: ["-0.5*L", 0, 0],
     thickness: T_k, height: H_k, modulus: E, poisson: nu, segments: 4}
  - {type: beam, name: k5, from: ground, to: "5", start: ["0.5*L", "-l_k", 0], end: ["0.5*L", 0, 0],
     thickness: T_k, height: H_k, modulus: E, poisson: nu, segments: 4}

inputs:
  P: {stage: "4", direction: +x}      # X force on stage 4 [N]
outputs:
  X1: {stage: "1", direction: +x}     # X displacement of stage 1 [m]
  theta1: {stage: "1", direction: rz} # yaw of the motion stage [rad]
  Z1: {stage: "1", direction: +z}     # heave of the motion stage [m]
  rx1: {stage: "1", direction: rx}    # roll of the motion stage [rad]
  ry1: {stage: "1", direction: ry}    # pitch of the motion stage [rad]

operating_point:
  prescribed:
    - {coordinate: 1.y, value: "Y1o*L"}   # held by a force on 1.y

independent: [1.x, 1.y, 2.y, 3.y]
