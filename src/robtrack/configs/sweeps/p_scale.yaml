# The scale of a solved P acts as a gain (z = B'P[e; s_hat]): the paper's P against solve-p's
# default (objective max_margin, lambda_max(P) <= 3) and a smaller cap, case 1, 10 seeds, 20 s.
# The same variants over 300 s: configs/sweeps/p_scale_long.yaml.
name: p_scale
base: ../case1.yaml
variants:
  paper: {}
  solved_cap3: {controller.P: solve}
  solved_cap2.5: {controller.P: solve, controller.lmi.max_eigenvalue: 2.5}
seeds: 10
