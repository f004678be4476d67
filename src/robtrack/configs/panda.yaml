# Franka Emika Panda (7 joints, src/robtrack/robots/panda.yaml) under Theorem 1 with the
# high-gain observer, switching among three payloads at the flange (0, 1 and 2.5 kg; the arm's
# rated payload is 3 kg).
name: panda
description: "Franka Panda, Theorem 1 with the high-gain observer, payloads 0 / 1 / 2.5 kg switching"
robot:
  model: serial_chain
  description: panda
  # Friction per joint in the paper's form (eq. 2): α0 = φ1/2, the Coulomb level of Gaz et al.'s
  # identified sigmoid φ1 / (1 + exp(−φ2 (q̇ + φ3))) (its offset φ3 and slope φ2 have no
  # counterpart in eq. 2 and are left out), α1 = α2 = 0. The payloads do not change it.
  loads:
    - name: no payload
      alpha: [0.273, 0.0, 0.0, 0.436, 0.0, 0.0, 0.320, 0.0, 0.0, 0.640, 0.0, 0.0, 0.420, 0.0, 0.0, 0.152, 0.0, 0.0, 0.282, 0.0, 0.0]
    - name: 1 kg
      payload: {mass: 1.0, com: [0.0, 0.0, 0.05], inertia: {xx: 1.0e-3, yy: 1.0e-3, zz: 1.0e-3}}
      alpha: [0.273, 0.0, 0.0, 0.436, 0.0, 0.0, 0.320, 0.0, 0.0, 0.640, 0.0, 0.0, 0.420, 0.0, 0.0, 0.152, 0.0, 0.0, 0.282, 0.0, 0.0]
    - name: 2.5 kg
      payload: {mass: 2.5, com: [0.0, 0.0, 0.08], inertia: {xx: 4.0e-3, yy: 4.0e-3, zz: 2.5e-3}}
      alpha: [0.273, 0.0, 0.0, 0.436, 0.0, 0.0, 0.320, 0.0, 0.0, 0.640, 0.0, 0.0, 0.420, 0.0, 0.0, 0.152, 0.0, 0.0, 0.282, 0.0, 0.0]
initial:
  q: [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]   # rad, inside every joint limit
trajectory:          # q_d,j = q0_j + 0.3 sin(ω_j t): inside the limits at all times
  joints:
    - {constant: 0.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.0}]}
    - {constant: -0.3, terms: [{kind: sin, amplitude: 0.3, frequency: 0.8}]}
    - {constant: 0.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.2}]}
    - {constant: -2.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.5}]}
    - {constant: 0.0, terms: [{kind: sin, amplitude: 0.3, frequency: 1.1}]}
    - {constant: 1.8, terms: [{kind: sin, amplitude: 0.3, frequency: 1.3}]}
    - {constant: 0.8, terms: [{kind: sin, amplitude: 0.3, frequency: 0.9}]}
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
  kp: [900.0, 900.0, 900.0, 900.0, 900.0, 900.0, 900.0]   # ω_n = 30 rad/s, ζ = 1
  kv: [60.0, 60.0, 60.0, 60.0, 60.0, 60.0, 60.0]
  # M0 = M(q0) of the bare robot, the whole matrix [kg·m²]: its diagonal alone (the wrist's
  # 0.005 kg·m² against 1.9 on joint 2, condition number ≈ 500) leaves the wrist unstable
  M0:
    - [0.7978, -0.0304, 0.9061, -0.0011, 0.0106, 0.0017, -0.0085]
    - [-0.0304, 1.9315, -0.0263, -0.8499, -0.0194, -0.0815, 0.0005]
    - [0.9061, -0.0263, 1.1439, -0.0073, 0.0038, 0.0015, -0.0089]
    - [-0.0011, -0.8499, -0.0073, 0.804, 0.023, 0.1008, -0.0016]
    - [0.0106, -0.0194, 0.0038, 0.023, 0.0253, 0.0004, 0.0005]
    - [0.0017, -0.0815, 0.0015, 0.1008, 0.0004, 0.0326, -0.0016]
    - [-0.0085, 0.0005, -0.0089, -0.0016, 0.0005, -0.0016, 0.0049]
  # Measured (docs/robots.md): with the paper's regressor W(q, q̇_d + ŝ, v) the law diverges
  # within 0.5 s at any γ ≥ 0.001 (v carries kp e with kp = 900, and M0⁻¹ amplifies it 200-fold
  # on the wrist); on the desired trajectory's regressor it tracks for γ ≤ 0.01, and diverges
  # at γ = 0.5 (2.9 s). The robust term stays small: this is close to the PD ablation.
  regressor: desired
  gamma: 0.01
  delta: 0.5
  upsilon: 0.1
  boundary_floor: 0.05
  # φ̂ stops at 0.2: without it φ̂ keeps rising (0.11 at 20 s, 2.2 at 100 s) and the run
  # diverges at 146.9 s (Theorem 1 and 2 alike); with it both finish 300 s (docs/robots.md)
  projection: 0.2
  rho: 0.7
  r: 0.5
  P: solve
  estimate0: 0.005
simulation:
  t_final: 20.0
  dt: 2.0e-4
  record_dt: 1.0e-3
