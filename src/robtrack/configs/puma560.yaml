# PUMA 560 (6 joints, src/robtrack/robots/puma560.yaml) under Theorem 1 with the high-gain
# observer, switching among three payloads at the flange (0, 1 and 2.5 kg).
name: puma560
description: "PUMA 560, Theorem 1 with the high-gain observer, payloads 0 / 1 / 2.5 kg switching"
robot:
  model: serial_chain
  description: puma560
  # Friction per joint in the paper's form (eq. 2), derived from the same source's motor-side
  # values: α0 = |G| (|Tc+| + |Tc−|)/2 (Coulomb) and α2 = G² B (viscous), α1 = 0 (no Stribeck
  # term published). The payloads do not change the friction.
  loads:
    - name: no payload
      alpha: [26.0, 0.0, 5.8, 10.6, 0.0, 9.5, 6.4, 0.0, 4.0, 1.07, 0.0, 0.41, 0.85, 0.0, 0.43, 0.55, 0.0, 0.22]
    - name: 1 kg
      payload: {mass: 1.0, com: [0.0, 0.0, 0.05], inertia: {xx: 1.0e-3, yy: 1.0e-3, zz: 1.0e-3}}
      alpha: [26.0, 0.0, 5.8, 10.6, 0.0, 9.5, 6.4, 0.0, 4.0, 1.07, 0.0, 0.41, 0.85, 0.0, 0.43, 0.55, 0.0, 0.22]
    - name: 2.5 kg
      payload: {mass: 2.5, com: [0.0, 0.0, 0.08], inertia: {xx: 4.0e-3, yy: 4.0e-3, zz: 2.5e-3}}
      alpha: [26.0, 0.0, 5.8, 10.6, 0.0, 9.5, 6.4, 0.0, 4.0, 1.07, 0.0, 0.41, 0.85, 0.0, 0.43, 0.55, 0.0, 0.22]
initial:
  q: [0.0, 0.5, -1.5, 0.0, 0.5, 0.0]   # rad, inside every joint limit
trajectory:          # q_d,j = q0_j + 0.3 sin(ω_j t): inside the limits at all times
  joints:
    - {constant: 0.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.0}]}
    - {constant: 0.5, terms: [{kind: sin, amplitude: 0.3, frequency: 0.8}]}
    - {constant: -1.5, terms: [{kind: sin, amplitude: 0.3, frequency: 1.2}]}
    - {constant: 0.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.5}]}
    - {constant: 0.5, terms: [{kind: sin, amplitude: 0.3, frequency: 1.1}]}
    - {constant: 0.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.3}]}
disturbance:
  - {kind: decaying_sine, amplitude: 2.0, decay: 0.5, frequency: 5.0}
switching:
  type: random
  mean_dwell: 2.0
  seed: 1
  order: alternate
observer:
  type: hgo
  kappa1: 2.0
  kappa2: 1.0
  eps: 0.005
controller:
  type: theorem1
  # ω_n = 30 rad/s, ζ = 1 per joint: with the paper's kp = kv = 12 and M0 = I the arm sags
  # under gravity (G_2 ≈ 40 N·m) and γ = 0.7 drives the wrist unstable (see docs/robots.md)
  kp: [900.0, 900.0, 900.0, 900.0, 900.0, 900.0]
  kv: [60.0, 60.0, 60.0, 60.0, 60.0, 60.0]
  M0: [4.4, 5.2, 0.94, 0.19, 0.17, 0.19]   # diag M(q0) of the bare robot [kg·m²]
  gamma: 0.05
  delta: 0.5
  upsilon: 0.1
  boundary_floor: 0.05
  # φ̂ stops at 0.2: without it φ̂ keeps rising (0.07 at 20 s, 0.42 at 235 s) and the run
  # diverges at 235.7 s (Theorem 1 and 2 alike: the wrist's torque passes 10⁴ N·m); with it
  # both finish 300 s (docs/robots.md)
  projection: 0.2
  rho: 0.7
  r: 0.5
  P: solve
  estimate0: 0.05
simulation:
  t_final: 20.0
  dt: 2.0e-4
  record_dt: 1.0e-3
