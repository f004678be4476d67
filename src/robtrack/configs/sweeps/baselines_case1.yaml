# Case 1 against the baselines a reviewer asks for, 50 switching seeds each: the paper's two
# laws, the H-infinity stand-in for ref 25, computed torque, and the three that need no velocity
# sensor either (ADRC with its own extended state observer, Slotine-Li on the high-gain observer's
# velocity, PD + gravity with a dirty derivative). Nominal models are the unloaded arm (load 1).
# Chattering is in the torque_variation_rate and torque_high_frequency_share columns.
name: baselines_case1
base: ../case1.yaml
variants:
  theorem1: {controller.type: theorem1}
  theorem2: {controller.type: theorem2}
  hinf: {controller.type: hinf, controller.beta: 0.01, controller.nominal_load: 1}
  computed_torque: {controller.type: computed_torque, controller.nominal_load: 1}
  adrc: {controller.type: adrc, controller.nominal_load: 1}
  slotine_li: {controller.type: slotine_li, controller.nominal_load: 1}
  pd_gravity_dirty: {controller.type: pd_gravity_dirty, controller.nominal_load: 1}
seeds: 50
