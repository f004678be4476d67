# Theorem 1 (case 1) over the observer's epsilon and the adaptation gain gamma, 10 seeds each.
name: eps_gamma
base: ../case1.yaml
grid:
  observer.eps: [0.0025, 0.005, 0.01]
  controller.gamma: [0.35, 0.7, 1.4]
seeds: 10
