# The paper's Figures 5-6: Theorem 2 against the H-infinity tracking law on Case 2, same seed,
# same disturbance. The paper's ref 25 law is not printed; robtrack's `hinf` (Chen, Lee & Feng
# 1994) stands in for it (docs/baseline-hinf.md). Run with: robtrack compare configs/compare_case2.yaml
name: compare_case2
base: case2.yaml
variants:
  theorem2: {controller.type: theorem2}
  hinf: {controller.type: hinf, controller.beta: 0.01, controller.nominal_load: 1}
seeds: [16]
