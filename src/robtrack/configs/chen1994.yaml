# The example of Chen, Lee & Feng (1994), the H-infinity baseline's own paper: a point-mass
# 2-link arm with gravity whose load drops from 10 kg to 5 kg, a square-wave disturbance of
# amplitude 2 and the trajectory q_d = [1.5 cos t + 0.5, cos t + 1]. That paper uses state
# feedback, so this scenario feeds the true velocity (labelled non-realizable in the outputs).
# Not printed there, chosen here: the drop at t = 10 s, the square wave's period 2*pi s.
name: chen1994
description: "Chen, Lee & Feng (1994) example: nonlinear H-infinity tracking, load drop 10 -> 5 kg"
robot:
  model: chen1994
  loads:
    - {name: "m2 = 10 kg", m1: 1.0, m2: 10.0, l1: 1.0, l2: 1.0, g: 9.8, alpha: [0, 0, 0, 0, 0, 0]}
    - {name: "m2 = 5 kg", m1: 1.0, m2: 5.0, l1: 1.0, l2: 1.0, g: 9.8, alpha: [0, 0, 0, 0, 0, 0]}
initial:
  q: [-2.0, -2.0]
  dq: [0.0, 0.0]
trajectory:
  joints:
    - {constant: 0.5, terms: [{kind: cos, amplitude: 1.5, frequency: 1.0}]}
    - {constant: 1.0, terms: [{kind: cos, amplitude: 1.0, frequency: 1.0}]}
disturbance:
  - {kind: square, amplitude: 2.0, frequency: 1.0}
switching:
  type: schedule
  times: [10.0]
  loads: [2]
observer:
  type: none
controller:
  type: hinf
  gamma_h: 0.2       # the four cases of the 1994 paper: (inf, 0.09), (1, 0.04), (0.2, 0.01), (0.05, 0.002)
  beta: 0.01
  nominal_load: 1    # the controller's model has the 10 kg load throughout
simulation:
  t_final: 20.0
  dt: 5.0e-4
  record_dt: 1.0e-3
  # the example starts 4 rad from the trajectory: the default |e| bound (π rad) would stop it
  error_bound: 10.0
