"""The planar2 model against independent identities and an independent numpy statement."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.conftest import TABLE1, planar2_numpy

from robtrack.compiled import dynamics
from robtrack.models import parameter_table

angles = st.floats(-10, 10, allow_nan=False)
rates = st.floats(-20, 20, allow_nan=False)
loads = st.sampled_from([0, 1])
THETA, ALPHA = parameter_table("planar2", TABLE1)


def test_table1_derived_parameters():
    np.testing.assert_allclose(THETA[:, 0], [16 / 3, 28 / 3], rtol=1e-12)  # J1 = 5.333 / 9.333
    np.testing.assert_allclose(THETA[:, 1], [4 / 3, 6.0], rtol=1e-12)  # J2 = 1.333 / 6
    np.testing.assert_allclose(THETA[:, 2], [2.0, 6.0], rtol=1e-12)  # a = m2 r2 l1
    norms = np.linalg.norm(np.hstack([THETA, ALPHA]), axis=1)
    np.testing.assert_allclose(norms, [5.99, 12.92], atol=5e-3)


@settings(max_examples=200, deadline=None)
@given(q1=angles, q2=angles, k=loads)
def test_inertia_symmetric_positive_definite(q1, q2, k):
    M = dynamics.mass_matrix(0, np.array([q1, q2]), THETA[k])
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0


@settings(max_examples=200, deadline=None)
@given(q1=angles, q2=angles, d1=rates, d2=rates, k=loads)
def test_mdot_minus_2c_is_skew_symmetric(q1, q2, d1, d2, k):
    q, dq = np.array([q1, q2]), np.array([d1, d2])
    h = 1e-6
    Mdot = (
        dynamics.mass_matrix(0, q + h * dq, THETA[k])
        - dynamics.mass_matrix(0, q - h * dq, THETA[k])
    ) / (2 * h)
    S = Mdot - 2 * dynamics.coriolis_matrix(0, q, dq, THETA[k])
    np.testing.assert_allclose(S + S.T, 0.0, atol=1e-6 * (1 + np.abs(Mdot).max()))


@settings(max_examples=300, deadline=None)
@given(q1=angles, q2=angles, d1=rates, d2=rates, a1=rates, a2=rates, k=loads)
def test_regressor_reproduces_dynamics(q1, q2, d1, d2, a1, a2, k):
    q, dq, ddq = np.array([q1, q2]), np.array([d1, d2]), np.array([a1, a2])
    M = dynamics.mass_matrix(0, q, THETA[k])
    C = dynamics.coriolis_matrix(0, q, dq, THETA[k])
    F = dynamics.friction_torque(dq, ALPHA[k])
    W = dynamics.regressor_matrix(0, q, dq, ddq, 3)
    phi = np.concatenate([THETA[k], ALPHA[k]])
    lhs, rhs = W @ phi, M @ ddq + C @ dq + F
    np.testing.assert_allclose(lhs, rhs, rtol=1e-13, atol=1e-12 * (1 + np.abs(rhs).max()))
    # ... and matches an independent statement of the spec's formulas
    M_ref, C_ref, F_ref, W_ref, phi_ref = planar2_numpy(q, dq, ddq, TABLE1[k])
    np.testing.assert_allclose(M, M_ref, rtol=1e-14)
    np.testing.assert_allclose(C, C_ref, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(F, F_ref, rtol=1e-14)
    np.testing.assert_allclose(W, W_ref, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(phi, phi_ref, rtol=1e-14)


def test_friction_sign_at_rest_is_zero():
    np.testing.assert_array_equal(dynamics.friction_torque(np.zeros(2), ALPHA[1]), 0.0)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(0.1, 10), min_size=2, max_size=2),
    st.lists(st.floats(-5, 5), min_size=2, max_size=2),
)
def test_solve_spd_matches_numpy(diag, b):
    A = np.array([[diag[0] + 1.0, 0.5], [0.5, diag[1] + 1.0]])
    x = dynamics.solve_spd_system(A, np.array(b))
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)


def test_solve_spd_refuses_an_indefinite_matrix():
    with pytest.raises(ValueError):
        dynamics.solve_spd_system(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2))


@pytest.mark.parametrize("k", [0, 1])
def test_kinetic_energy_conserved_without_input_or_friction(k):
    from robtrack.scenario import scenario_from_dict
    from robtrack.simulation import simulate

    load = {**TABLE1[k], "alpha": [0.0] * 6}
    sc = scenario_from_dict(
        {
            "robot": {"model": "planar2", "loads": [load]},
            "initial": {"q": [0.3, -1.1], "dq": [1.5, -2.0]},
            "trajectory": {"joints": [{"constant": 0.0}, {"constant": 0.0}]},
            "switching": {"type": "none"},
            "observer": {"type": "none"},
            # pd with zero gains and a constant q_d applies τ = M0 q̈_d = 0
            "controller": {"type": "pd", "kp": [0.0, 0.0], "kv": [0.0, 0.0]},
            "simulation": {"t_final": 5.0, "dt": 1e-3, "record_dt": 1e-2},
        }
    )
    tr = simulate(sc).trace
    assert np.abs(tr.tau).max() == 0.0
    energy = np.array(
        [
            0.5 * dq @ dynamics.mass_matrix(0, q, THETA[k]) @ dq
            for q, dq in zip(tr.q, tr.dq, strict=True)
        ]
    )
    assert np.abs(energy / energy[0] - 1).max() < 1e-8
