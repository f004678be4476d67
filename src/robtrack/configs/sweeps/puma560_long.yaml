# configs/puma560.yaml over the long horizon: Theorem 1 and 2, 300 s, 4 switching seeds each.
# Without the estimate's projection (controller.projection) these runs diverged (docs/robots.md).
name: puma560_long
base: ../puma560.yaml
overrides: {simulation.t_final: 300.0}
variants:
  theorem1: {}
  theorem2: {controller.type: theorem2}
seeds: 4
