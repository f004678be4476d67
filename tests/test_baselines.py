"""The nominal-model baselines (hinf, computed_torque) and the second robot model (chen1994)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.conftest import (
    CHEN_LOADS,
    CONFIGS,
    TABLE1,
    chen1994_numpy,
    free_motion_energies,
    planar2_numpy,
)
from tests.test_cli import robtrack

from robtrack.compiled import dynamics
from robtrack.controllers import build_controller
from robtrack.controllers.evaluate import evaluate_control_law
from robtrack.lmi import PAPER_P
from robtrack.metrics import summarize
from robtrack.models import build_plant, parameter_table
from robtrack.scenario import read_yaml, scenario_from_dict
from robtrack.simulation import simulate

vec2 = st.lists(st.floats(-3, 3, allow_nan=False), min_size=2, max_size=2).map(np.array)
CHEN_ID = 2
THETA, _ = parameter_table("chen1994", CHEN_LOADS)


def nominal_numpy(model, q, dq, load):
    if model == "planar2":
        M, C, _, _, _ = planar2_numpy(q, dq, np.zeros(2), load)
        return M, C, np.zeros(2)
    return chen1994_numpy(q, dq, load)


@settings(max_examples=200, deadline=None)
@given(
    kind=st.sampled_from(["hinf", "computed_torque"]),
    model=st.sampled_from(["planar2", "chen1994"]),
    q=vec2,
    e=vec2,
    s=vec2,
    qd=vec2,
    dqd=vec2,
    ddqd=vec2,
    beta=st.floats(0.002, 1.0),
    rate=st.floats(0.5, 5.0),
    nominal=st.sampled_from([1, 2, "switched"]),
    load=st.sampled_from([1, 2]),
    limit=st.sampled_from([None, 20.0]),
)
def test_baseline_laws_match_numpy(
    kind, model, q, e, s, qd, dqd, ddqd, beta, rate, nominal, load, limit
):
    loads = TABLE1 if model == "planar2" else CHEN_LOADS
    kp, kv = np.diag([12.0, 9.0]), np.diag([8.0, 3.0])
    tree = {
        "robot": {"model": model, "loads": loads},
        "initial": {"q": [0, 0]},
        "trajectory": {"joints": [{}, {}]},
        "controller": {
            "type": kind,
            "kp": kp.tolist(),
            "kv": kv.tolist(),
            "beta": beta,
            "hinf_rate": rate,
            "nominal_load": nominal,
            "torque_limit": limit,
        },
    }
    sc = scenario_from_dict(tree)
    tau, d_est = evaluate_control_law(
        build_plant(sc), build_controller(sc, PAPER_P), 1.0, q, e, s, qd, dqd, ddqd, 0.0, load=load
    )
    nominal_load = loads[(load if nominal == "switched" else nominal) - 1]
    dq_hat = dqd + s
    M, C, G = nominal_numpy(model, q, dq_hat, nominal_load)
    if kind == "hinf":
        ref = M @ (ddqd - rate * s) + C @ (dqd - rate * e) + G - (s + rate * e) / beta
    else:
        ref = M @ (ddqd - kp @ e - kv @ s) + C @ dq_hat + G
    if limit is not None:
        ref = np.clip(ref, -limit, limit)
    np.testing.assert_allclose(tau, ref, rtol=1e-10, atol=1e-10)
    assert d_est.size == 0  # no states of their own


@settings(max_examples=100, deadline=None)
@given(q=vec2, dq=vec2, ddq=vec2, k=st.sampled_from([0, 1]))
def test_chen1994_model_identities(q, dq, ddq, k):
    M = dynamics.mass_matrix(CHEN_ID, q, THETA[k])
    C = dynamics.coriolis_matrix(CHEN_ID, q, dq, THETA[k])
    G = dynamics.gravity_vector(CHEN_ID, q, THETA[k])
    M_ref, C_ref, G_ref = chen1994_numpy(q, dq, CHEN_LOADS[k])
    np.testing.assert_allclose(M, M_ref, rtol=1e-14)
    np.testing.assert_allclose(C, C_ref, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(G, G_ref, rtol=1e-14, atol=1e-13)
    assert np.linalg.eigvalsh(M).min() > 0
    h = 1e-6
    Mdot = (
        dynamics.mass_matrix(CHEN_ID, q + h * dq, THETA[k])
        - dynamics.mass_matrix(CHEN_ID, q - h * dq, THETA[k])
    ) / (2 * h)
    S = Mdot - 2 * C
    np.testing.assert_allclose(S + S.T, 0, atol=1e-6 * (1 + np.abs(Mdot).max()))
    W = dynamics.regressor_matrix(CHEN_ID, q, dq, ddq, 5)
    phi = np.concatenate([THETA[k], np.zeros(6)])
    np.testing.assert_allclose(W @ phi, M @ ddq + C @ dq + G, rtol=1e-12, atol=1e-11)


def test_chen1994_energy_with_gravity_is_conserved():
    m1, m2, l1, l2, g = 1.0, 10.0, 1.0, 1.0, 9.8
    theta = THETA[0]

    def energy(q, dq):
        # G = ∂V/∂q for V = (m1+m2) l1 g cos q1 + m2 l2 g cos q2
        potential = (m1 + m2) * l1 * g * np.cos(q[0]) + m2 * l2 * g * np.cos(q[1])
        return 0.5 * dq @ dynamics.mass_matrix(CHEN_ID, q, theta) @ dq + potential

    # near the stable equilibrium q = [π, π] (V = … cos q), so the swing stays gentle
    energies, _ = free_motion_energies(CHEN_ID, theta, [np.pi - 0.4, np.pi + 0.3], [0.5, -0.5],
                                       energy, 1e-3, 3000)  # 3 s  # fmt: skip
    assert np.abs(energies - energies[0]).max() < 1e-8 * np.abs(energies).max()


@pytest.mark.parametrize("model", ["planar2", "chen1994"])
@pytest.mark.parametrize("kind", ["computed_torque", "hinf"])
def test_exact_model_tracks_to_1e6_within_10s(model, kind):
    config = "chen1994.yaml" if model == "chen1994" else "case1.yaml"
    tree = read_yaml(CONFIGS / config)
    tree["robot"]["loads"] = [{**load, "alpha": [0.0] * 6} for load in tree["robot"]["loads"]]
    tree.update(
        {
            "disturbance": [],
            "switching": {"type": "none"},
            "observer": {"type": "none"},
            "simulation": {"t_final": 10.0, "dt": 5e-4, "record_dt": 1e-3, "error_bound": 10.0},
        }
    )
    tree["controller"] = {
        "type": kind,
        "kp": [25.0, 25.0],
        "kv": [10.0, 10.0],
        "beta": 0.01,
        "hinf_rate": 3.0,
        "nominal_load": 1,
    }
    res = simulate(scenario_from_dict(tree))
    assert not res.diverged
    late = res.trace.time >= 9.0
    assert np.abs(res.trace.e[late]).max() < 1e-6


def test_chen1994_error_falls_across_the_four_cases():
    cases = [(None, 0.09), (1.0, 0.04), (0.2, 0.01), (0.05, 0.002)]
    errors = []
    for gamma_h, beta in cases:
        sc = scenario_from_dict(
            read_yaml(CONFIGS / "chen1994.yaml"),
            overrides=[
                f"controller.gamma_h={'null' if gamma_h is None else gamma_h}",
                f"controller.beta={beta}",
            ],
        )
        errors.append(max(summarize(simulate(sc))["max_abs_error_final"]))
    assert all(b < a for a, b in itertools.pairwise(errors)), errors


def test_hinf_needs_beta_below_gamma_squared():
    proc = robtrack(
        "run",
        CONFIGS / "chen1994.yaml",
        "--set",
        "controller.gamma_h=0.05",
        "--set",
        "controller.beta=0.01",
    )
    assert proc.returncode == 2
    assert "beta < gamma_h**2" in proc.stderr
