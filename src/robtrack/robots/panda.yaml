# Franka Emika Panda, modified (Craig) DH. Written for robtrack from published parameters:
#
# - kinematics (a, d, α, flange 0.107 m): Franka Emika's published DH table (Franka Control
#   Interface documentation, "Robot and interface specifications"), as also used by Gaz et al.
#   (FrankaEmikaPandaDynModel, matlab/utils/Load_Franka_DH.m);
# - joint limits: the same Franka specification (q_min, q_max);
# - masses, centres of mass (in each link's DH frame) and inertias about the centre of mass:
#   C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic identification of
#   the Franka Emika Panda robot with retrieval of feasible parameters using penalty-based
#   optimization", IEEE RA-L 4(4), 2019, supplementary material Tables VIII–IX (as listed in
#   FrankaEmikaPandaDynModel, matlab/ConvertDynPars2VREP/DynPars2VREP.m).
#
# Armature: 0 (the identified model has no separate rotor inertia; it is part of the identified
# link parameters). Friction is per load in the scenario; see configs/panda.yaml.
name: Franka Emika Panda
convention: modified
gravity: [0.0, 0.0, -9.81]
flange: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, 0.0]}
links:
  - {name: joint 1, a: 0.0, d: 0.333, alpha: 0.0, limits: [-2.8973, 2.8973], mass: 4.970684,
     com: [3.875e-3, 2.081e-3, 0.0],
     inertia: {xx: 7.0337e-01, xy: -1.3900e-04, xz: 6.7720e-03, yy: 7.0661e-01, yz: 1.9169e-02, zz: 9.1170e-03}}
  - {name: joint 2, a: 0.0, d: 0.0, alpha: -1.5707963267948966, limits: [-1.7628, 1.7628], mass: 0.646926,
     com: [-3.141e-3, -2.872e-2, 3.495e-3],
     inertia: {xx: 7.9620e-03, xy: -3.9250e-03, xz: 1.0254e-02, yy: 2.8110e-02, yz: 7.0400e-04, zz: 2.5995e-02}}
  - {name: joint 3, a: 0.0, d: 0.316, alpha: 1.5707963267948966, limits: [-2.8973, 2.8973], mass: 3.228604,
     com: [2.7518e-2, 3.9252e-2, -6.6502e-2],
     inertia: {xx: 3.7242e-02, xy: -4.7610e-03, xz: -1.1396e-02, yy: 3.6155e-02, yz: -1.2805e-02, zz: 1.0830e-02}}
  - {name: joint 4, a: 0.0825, d: 0.0, alpha: 1.5707963267948966, limits: [-3.0718, -0.0698], mass: 3.587895,
     com: [-5.317e-2, 1.04419e-1, 2.7454e-2],
     inertia: {xx: 2.5853e-02, xy: 7.7960e-03, xz: -1.3320e-03, yy: 1.9552e-02, yz: 8.6410e-03, zz: 2.8323e-02}}
  - {name: joint 5, a: -0.0825, d: 0.384, alpha: -1.5707963267948966, limits: [-2.8973, 2.8973], mass: 1.225946,
     com: [-1.1953e-2, 4.1065e-2, -3.8437e-2],
     inertia: {xx: 3.5549e-02, xy: -2.1170e-03, xz: -4.0370e-03, yy: 2.9474e-02, yz: 2.2900e-04, zz: 8.6270e-03}}
  - {name: joint 6, a: 0.0, d: 0.0, alpha: 1.5707963267948966, limits: [-0.0175, 3.7525], mass: 1.666555,
     com: [6.0149e-2, -1.4117e-2, -1.0517e-2],
     inertia: {xx: 1.9640e-03, xy: 1.0900e-04, xz: -1.1580e-03, yy: 4.3540e-03, yz: 3.4100e-04, zz: 5.4330e-03}}
  - {name: joint 7, a: 0.088, d: 0.0, alpha: 1.5707963267948966, limits: [-2.8973, 2.8973], mass: 0.735522,
     com: [1.0517e-2, -4.252e-3, 6.1597e-2],
     inertia: {xx: 1.2516e-02, xy: -4.2800e-04, xz: -1.1960e-03, yy: 1.0027e-02, yz: -7.4100e-04, zz: 4.8150e-03}}
