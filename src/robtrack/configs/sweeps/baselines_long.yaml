# The baselines over the long horizon (300 s, 10 switching seeds, case 1), where the paper's
# laws diverge (docs/results.md): does any baseline stay bounded, and which tracks best?
name: baselines_long
base: ../case1.yaml
overrides:
  simulation.t_final: 300.0
  simulation.record_dt: 0.01
  output.final_window: 20.0
variants:
  theorem1: {controller.type: theorem1}
  hinf: {controller.type: hinf, controller.beta: 0.01, controller.nominal_load: 1}
  computed_torque: {controller.type: computed_torque, controller.nominal_load: 1}
  adrc: {controller.type: adrc, controller.nominal_load: 1}
  slotine_li: {controller.type: slotine_li, controller.nominal_load: 1}
  pd_gravity_dirty: {controller.type: pd_gravity_dirty, controller.nominal_load: 1}
seeds: 10
expect_divergence: true
