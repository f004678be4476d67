# configs/sweeps/p_scale.yaml over 300 s: every variant diverges (the realizable loop with
# eps = 0.005 does), and the larger P diverges sooner. Divergence is the expected outcome here.
name: p_scale_long
base: ../case1.yaml
overrides: {simulation.t_final: 300.0}
variants:
  paper: {}
  solved_cap3: {controller.P: solve}
  solved_cap2.5: {controller.P: solve, controller.lmi.max_eigenvalue: 2.5}
seeds: 10
expect_divergence: true
