# "No velocity measurement is needed" under realistic sensing (issue 14): case 1 (Theorem 1, the
# high-gain observer) over 300 s, for the observer's epsilon x the encoder's resolution x the
# control's sample period. null is the ideal value of a key: an exact measurement, continuous
# control. 4096 counts per revolution is a 12-bit encoder (1.5e-3 rad), 65536 a 16-bit one
# (9.6e-5 rad), 1024 a 10-bit one (6.1e-3 rad). The report (`robtrack report`, section 10) runs
# this grid and computes its verdict from it; the observer's velocity-estimate error is the
# velocity_estimate_error_rms column.
name: eps_sensing
base: ../case1.yaml
overrides:
  simulation.t_final: 300.0
grid:
  observer.eps: [0.001, 0.0025, 0.005]
  sensing.counts_per_revolution: [null, 65536, 4096, 1024]
  control.period: [null, 0.001]
seeds: 3
