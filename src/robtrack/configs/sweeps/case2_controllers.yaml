# Case 2 with Theorem 2, the H-infinity baseline (stand-in for the paper's ref 25) and the PD
# ablation, 50 switching seeds each. hinf's nominal model is the unloaded arm (load 1).
name: case2_controllers
base: ../case2.yaml
variants:
  theorem2: {controller.type: theorem2}
  hinf: {controller.type: hinf, controller.beta: 0.01, controller.nominal_load: 1}
  pd: {controller.type: pd}
seeds: 50
