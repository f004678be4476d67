# Unimation PUMA 560, standard DH (Paul's convention: link twists as in ARCL; q = 0 is the
# "L"-shaped pose, arm horizontal). Written for robtrack from published parameters:
#
# - kinematics, masses, centres of mass and inertias: P. Corke and B. Armstrong-Hélouvry,
#   "A search for consensus among model parameters reported for the PUMA 560 robot",
#   Proc. IEEE ICRA 1994, pp. 1608–1613, as tabulated in Corke's Robotics Toolbox
#   (roboticstoolbox-python, models/DH/Puma560.py: d3 = 0.15005 m, base height 0.672 m);
# - joint limits: Wang & Chen, IEEE Trans. Robotics and Automation 7(4), 1991 (same file);
# - armature: the motor inertia Jm reflected through the gear ratio G, Jm G² (same file:
#   Jm = 200e-6 kg·m² on joints 1–3 and 33e-6 on joints 4–6; G = −62.6111, 107.815, −53.7063,
#   76.0364, 71.923, 76.686).
#
# m1 is 0, as in the source (Armstrong found no value; it does not enter τ1 once link 1's inertia
# is taken about its axis). Inertias are about each link's centre of mass in its DH frame [kg·m²].
# Motor friction is not here: it is per load in the scenario (the paper's friction form), see
# configs/puma560.yaml for the values derived from the same source.
#
# The measured inertias break the triangle inequality of a rigid body's principal moments on
# link 3 (0.066 + 0.0125 < 0.086 kg·m²), as the consensus table has them; robtrack checks them
# as positive semi-definite only (docs/robots.md).
name: PUMA 560
physical_consistency: semidefinite
convention: standard
gravity: [0.0, 0.0, -9.81]
links:
  - {name: waist, a: 0.0, d: 0.672, alpha: 1.5707963267948966, limits: [-2.792526803190927, 2.792526803190927],
     mass: 0.0, com: [0.0, 0.0, 0.0], inertia: {xx: 0.0, yy: 0.35, zz: 0.0}, armature: 0.78403}
  - {name: shoulder, a: 0.4318, d: 0.0, alpha: 0.0, limits: [-0.7853981633974483, 3.9269908169872414],
     mass: 17.4, com: [-0.3638, 0.006, 0.2275], inertia: {xx: 0.13, yy: 0.524, zz: 0.539}, armature: 2.32481}
  - {name: elbow, a: 0.0203, d: 0.15005, alpha: -1.5707963267948966, limits: [-3.9269908169872414, 0.7853981633974483],
     mass: 4.8, com: [-0.0203, -0.0141, 0.070], inertia: {xx: 0.066, yy: 0.086, zz: 0.0125}, armature: 0.57687}
  - {name: wrist 1, a: 0.0, d: 0.4318, alpha: 1.5707963267948966, limits: [-1.9198621771937625, 2.9670597283903604],
     mass: 0.82, com: [0.0, 0.019, 0.0], inertia: {xx: 1.8e-3, yy: 1.3e-3, zz: 1.8e-3}, armature: 0.19079}
  - {name: wrist 2, a: 0.0, d: 0.0, alpha: -1.5707963267948966, limits: [-1.7453292519943295, 1.7453292519943295],
     mass: 0.34, com: [0.0, 0.0, 0.0], inertia: {xx: 0.3e-3, yy: 0.4e-3, zz: 0.3e-3}, armature: 0.17071}
  - {name: wrist 3, a: 0.0, d: 0.0, alpha: 0.0, limits: [-4.642575810304916, 4.642575810304916],
     mass: 0.09, com: [0.0, 0.0, 0.032], inertia: {xx: 0.15e-3, yy: 0.15e-3, zz: 0.04e-3}, armature: 0.19406}
