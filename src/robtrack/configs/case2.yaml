# Case 2 of the paper's simulation study: Theorem 2 (adaptive bound), bounded but not
# square-integrable disturbance d = 1 + sin 5t on both joints, random load switching.
name: case2
description: "Paper, Case 2: Theorem 2 with the high-gain observer, d = 1 + sin 5t"
robot:
  model: planar2
  loads:   # Table 1 (OCR-corrected): sigma = 1 (no load), sigma = 2 (load)
    - {name: no load, m1: 1.0, r1: 1.0, l1: 2.0, m2: 1.0, r2: 1.0, alpha: [1.0, 0.2, 0.1, 0.8, 0.1, 0.06]}
    - {name: load, m1: 1.0, r1: 1.0, l1: 2.0, m2: 2.0, r2: 1.5, alpha: [2.0, 0.3, 0.15, 1.9, 0.27, 0.1]}
initial:
  q: [0.5, 0.2]      # rad
  dq: [0.0, 0.0]     # rad/s (the paper does not say)
trajectory:          # q_d = [0.5 sin t, sin 3t]
  joints:
    - terms: [{kind: sin, amplitude: 0.5, frequency: 1.0}]
    - terms: [{kind: sin, amplitude: 1.0, frequency: 3.0}]
disturbance:
  - {kind: constant, value: 1.0}
  - {kind: sine, amplitude: 1.0, frequency: 5.0}
switching:
  type: random
  mean_dwell: 0.5
  seed: 16         # the median run of configs/sweeps/case1_seeds.yaml (100 seeds), not a lucky one
  order: alternate
observer:
  type: hgo
  kappa1: 2.0
  kappa2: 1.0
  eps: 0.005
controller:
  type: theorem2
  kp: [12.0, 12.0]
  kv: [12.0, 12.0]   # the text prints diag(12, 2); see configs/case1_kv12-2.yaml and docs/errata.md
  M0: identity
  gamma: 0.7
  delta: 0.5
  upsilon: 0.1
  rho: 0.7
  r: 0.5
  P: paper
  estimate0: 0.7
simulation:
  t_final: 20.0
  dt: 2.0e-4
  record_dt: 1.0e-3
