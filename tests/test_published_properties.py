"""Each baseline checked against what its own source proves about it, not against numbers
measured on this code.

- ADRC (Gao 2003, "Scaling and bandwidth-parameterization based controller tuning", ACC): on
  q̈ = b τ with b0 = b and nothing else acting, the controller's poles are −ω_c (double) and the
  extended state observer's −ω_o (triple), and the closed loop is linear: robtrack's trace must
  equal the exact solution of that 5-state linear system (scipy's matrix exponential).
- computed torque: with the exact model and the true velocity, ë + kv ė + kp e = 0.
- Slotine–Li (Slotine & Li 1987, "On the adaptive control of robot manipulators", IJRR): with
  the true velocity and friction in the regressor, V = ½ sᵀ M(q) s + ½ φ̃ᵀ Γ⁻¹ φ̃ has
  V̇ = −sᵀ K_D s ≤ 0: V must never increase along the trace, and must fall by ∫ sᵀ K_D s dt.

Neither source's own simulation figure is reproduced: Gao's example plant is not a manipulator,
and Slotine & Li's arm carries a load at an angle that robtrack's planar2 model does not
express; docs/control-law.md says so.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from robtrack.scenario import scenario_from_dict
from robtrack.simulation import simulate


def test_adrc_is_the_bandwidth_parameterised_linear_loop():
    mass, omega_o, omega_c, q0, qd = 2.0, 40.0, 6.0, 0.3, -0.1
    tree = {
        "robot": {"model": "point_masses", "loads": [{"masses": [mass], "alpha": [0.0] * 3}]},
        "initial": {"q": [q0]},
        "trajectory": {"joints": [{"constant": qd}]},
        "switching": {"type": "none"},
        "observer": {"type": "none"},
        "controller": {"type": "adrc", "kp": [1.0], "kv": [1.0], "omega_o": omega_o,
                       "omega_c": omega_c},
        "simulation": {"t_final": 3.0, "dt": 1e-3, "record_dt": 1e-2, "error_bound": 10.0},
        "output": {"plots": False},
    }  # fmt: skip
    result = simulate(scenario_from_dict(tree))
    b = 1.0 / mass
    # x = [q, q̇, z1, z2, z3], τ = (ω_c² (q_d − z1) − 2 ω_c z2 − z3) / b
    tau = np.array([0.0, 0.0, -(omega_c**2), -2 * omega_c, -1.0]) / b
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1] = b * tau
    A[2] = [3 * omega_o, 0.0, -3 * omega_o, 1.0, 0.0]
    A[3] = [3 * omega_o**2, 0.0, -3 * omega_o**2, 0.0, 1.0] + b * tau
    A[4] = [omega_o**3, 0.0, -(omega_o**3), 0.0, 0.0]
    forcing = np.array([0.0, omega_c**2 * qd, 0.0, omega_c**2 * qd, 0.0])  # b τ's q_d part
    # the published parameterisation: poles −ω_c (twice) and −ω_o (three times)
    poles = np.sort(np.linalg.eigvals(A).real)
    np.testing.assert_allclose(poles, [-omega_o] * 3 + [-omega_c] * 2, rtol=1e-4)
    x0 = np.array([q0, 0.0, q0, 0.0, 0.0])
    equilibrium = -np.linalg.solve(A, forcing)
    exact = np.array([equilibrium + expm(A * t) @ (x0 - equilibrium)
                      for t in result.trace.time])  # fmt: skip
    np.testing.assert_allclose(result.trace.q[:, 0], exact[:, 0], atol=1e-9)
    eso = result.trace.controller_state
    np.testing.assert_allclose(eso, exact[:, 2:], atol=1e-7)


def test_slotine_li_never_increases_its_lyapunov_function():
    from tests.conftest import CONFIGS

    from robtrack.compiled import dynamics
    from robtrack.models import build_plant
    from robtrack.scenario import load_scenario

    overrides = ["controller.type=slotine_li", "observer.type=none", "disturbance=[]",
                 "switching.type=none", "simulation.t_final=4.0", "simulation.record_dt=0.001",
                 "controller.slotine_lambda=4.0", "controller.slotine_kd=30.0",
                 "controller.slotine_gamma=2.0"]  # fmt: skip
    scenario = load_scenario(CONFIGS / "case1.yaml", overrides)
    result = simulate(scenario)
    trace, plant = result.trace, build_plant(scenario)
    phi = np.concatenate([plant.theta[0], plant.alpha[0]])  # the true [θ; α] of load 1
    lam, kd, gamma = 4.0, 30.0, 2.0
    values, dissipation = [], []
    from robtrack.signals import evaluate_trajectory

    _, dqd, _ = evaluate_trajectory(result.system.trajectory, trace.time)
    for k in range(trace.time.size):
        q, dq = trace.q[k], trace.dq[k]
        s = (dq - dqd[k]) + lam * trace.e[k]
        M = dynamics.mass_matrix(plant.model_id, q, plant.theta[0])
        error = trace.controller_state[k] - phi
        values.append(0.5 * s @ M @ s + 0.5 * error @ error / gamma)
        dissipation.append(kd * s @ s)
    values, dissipation = np.array(values), np.array(dissipation)
    steps = np.diff(values)
    assert steps.max() <= 1e-9 * values[0], steps.max()
    # and it falls by exactly ∫ sᵀ K_D s dt (trapezoid on the 1 ms records)
    dt = np.diff(trace.time)
    falls = -steps
    expected = 0.5 * (dissipation[1:] + dissipation[:-1]) * dt
    np.testing.assert_allclose(falls.sum(), expected.sum(), rtol=1e-3)


def test_computed_torque_on_the_exact_model_is_the_linear_error_loop():
    """With the exact model, the true velocity and nothing unmodelled, computed torque makes
    ë + kv ė + kp e = 0 on every joint (the textbook property): the trace's e equals its closed
    form."""
    from tests.conftest import CONFIGS

    from robtrack.scenario import read_yaml

    tree = read_yaml(CONFIGS / "case1.yaml")
    tree["robot"]["loads"] = [{**tree["robot"]["loads"][0], "alpha": [0.0] * 6}]
    tree.update({"disturbance": [], "switching": {"type": "none"}, "observer": {"type": "none"},
                 "controller": {"type": "computed_torque", "kp": [25.0, 16.0],
                                "kv": [6.0, 10.0], "nominal_load": 1},
                 "simulation": {"t_final": 3.0, "dt": 1e-4, "record_dt": 1e-3}})  # fmt: skip
    result = simulate(scenario_from_dict(tree))
    trace = result.trace
    from robtrack.signals import evaluate_trajectory

    _, dqd, _ = evaluate_trajectory(result.system.trajectory, trace.time)
    e0, de0 = trace.e[0], trace.dq[0] - dqd[0]
    for j, (kp, kv) in enumerate(((25.0, 6.0), (16.0, 10.0))):
        A = np.array([[0.0, 1.0], [-kp, -kv]])
        exact = np.array([(expm(A * t) @ [e0[j], de0[j]])[0] for t in trace.time])
        np.testing.assert_allclose(trace.e[:, j], exact, atol=1e-8)
