"""Contracts over every registry entry: a model or controller is tested the moment it is
registered, and one registered without an independent numpy reference here fails.

Models: M symmetric positive definite and equal to the reference; Ṁ − 2C skew-symmetric (Ṁ by
central differences along q̇) and C(q, a) b = C(q, b) a (Christoffel symbols);
W(q, q̇, q̈) φ = M q̈ + C q̇ + G + F; the registry's id has its
own branch in the compiled dispatch. Controllers: the compiled law equals the reference.
"""

from __future__ import annotations

import importlib
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.conftest import (
    CHEN_LOADS,
    RELATIVE_GRAVITY_LOADS,
    RELATIVE_LOADS,
    TABLE1,
    chen1994_numpy,
    planar2_numpy,
    relative2_gravity_numpy,
    relative2_numpy,
)
from tests.test_controllers import reference_law

from robtrack import controllers as ctl
from robtrack.compiled import chain_code, dynamics
from robtrack.compiled.state_layout import controller_state_size
from robtrack.controllers import build_controller
from robtrack.controllers.evaluate import evaluate_control_law
from robtrack.errors import InputError
from robtrack.lmi import PAPER_P
from robtrack.models import MODELS, build_plant, parameter_table
from robtrack.scenario import scenario_from_dict

POINT_LOADS = [{"masses": [2.0, 0.5, 1.5], "alpha": [0.3, 0.1, 0.2] * 3}]


def point_masses_numpy(q, dq, load):
    n = len(q)
    return np.diag(load["masses"]), np.zeros((n, n)), np.zeros(n)


def planar2_mcg(q, dq, load):
    M, C, _, _, _ = planar2_numpy(q, dq, np.zeros(2), load)
    return M, C, np.zeros(2)


def _serial_chain_case():
    """The PUMA 560 with and without a flange payload, pinocchio's (M, C, G) as the reference."""
    from tests.test_serial_chain import FLANGE_LOAD, pinocchio_reference

    from robtrack.chain import load_chain, resolve_description

    chain = load_chain(resolve_description("puma560"))
    loads = [{"payload": None, "alpha": [0.5, 0.1, 0.2] * 6},
             {"payload": FLANGE_LOAD, "alpha": [0.7, 0.2, 0.1] * 6}]  # fmt: skip
    theta, _ = parameter_table("serial_chain", loads, chain)
    rows = {id(load): row for row, load in enumerate(loads)}

    def reference(q, dq, load):
        M, C, G, _, _ = pinocchio_reference(chain, theta[rows[id(load)]], q, dq, np.zeros(len(q)))
        return M, C, G

    return loads, reference, chain


#: model name → (loads to test with, independent (M, C, G) of (q, q̇, load), the chain or None);
#: the serial chain's reference is pinocchio
MODEL_REFERENCES = {
    "planar2": (TABLE1, planar2_mcg, None),
    "chen1994": (CHEN_LOADS, chen1994_numpy, None),
    "point_masses": (POINT_LOADS, point_masses_numpy, None),
    "relative2": (RELATIVE_LOADS, relative2_numpy, None),
    "relative2_gravity": (RELATIVE_GRAVITY_LOADS, relative2_gravity_numpy, None),
    "serial_chain": _serial_chain_case(),
}


def friction_numpy(dq, alpha):
    alpha = np.asarray(alpha).reshape(-1, 3)
    a = np.abs(dq)
    return np.sign(dq) * (alpha[:, 0] - alpha[:, 1] * np.sqrt(a) + alpha[:, 2] * a)


def test_every_registered_model_has_a_reference_and_a_compiled_branch():
    assert set(MODELS) == set(MODEL_REFERENCES)
    ids = [spec.model_id for spec in MODELS.values()]
    assert len(set(ids)) == len(ids)
    registered = {spec.model_id: name for name, spec in MODELS.items()}
    for name, spec in MODELS.items():
        if spec.generated_id is not None:
            registered[spec.generated_id] = f"{name}, generated code"
    assert dynamics.COMPILED_MODELS == registered
    for spec in MODELS.values():
        assert spec.module.__name__ == spec.module_name
        if not spec.described:  # the module's θ and its declared fields are the registry's
            assert callable(spec.module.theta_from_load), spec.name
            assert spec.module.LOAD_FIELDS == spec.load_fields, spec.name
            # the θ count validation sizes per-parameter settings with, without the module
            for load in MODEL_REFERENCES[spec.name][0]:
                assert spec.parameters(load) == spec.module.theta_from_load(load).size, spec.name


def test_an_id_outside_the_compiled_dispatch_stops_with_an_error():
    with pytest.raises(ValueError, match="unknown model id"):
        dynamics.mass_matrix(max(dynamics.COMPILED_MODELS) + 1, np.zeros(2), np.ones(3))


state = st.floats(-3.0, 3.0, allow_nan=False)


@pytest.mark.parametrize("name", sorted(MODEL_REFERENCES))
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_model_contract(name, data):
    loads, reference, chain = MODEL_REFERENCES[name]
    spec = MODELS[name]
    k = data.draw(st.integers(0, len(loads) - 1))
    load = loads[k]
    n = chain.n if spec.described else spec.joints(load)
    md = None
    if chain is not None:  # either code of a serial chain: the generic model or generated C
        generated = data.draw(st.booleans(), label="generated C")
        md = chain.model_data(chain_code.addresses(chain) if generated else None)
    q, dq, ddq = (np.array(data.draw(st.lists(state, min_size=n, max_size=n))) for _ in range(3))
    theta, alpha = parameter_table(name, loads, chain)
    theta, alpha = theta[k], alpha[k]
    M = dynamics.mass_matrix(spec.model_id, q, theta, md)
    C = dynamics.coriolis_matrix(spec.model_id, q, dq, theta, md)
    G = dynamics.gravity_vector(spec.model_id, q, theta, md)
    M_ref, C_ref, G_ref = reference(q, dq, load)
    scale = max(1.0, np.abs(M_ref).max(), np.abs(G_ref).max())  # the PUMA's are ~100
    np.testing.assert_allclose(M, M.T, atol=1e-12 * scale)
    assert np.linalg.eigvalsh(M).min() > 0
    np.testing.assert_allclose(M, M_ref, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(C, C_ref, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(G, G_ref, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(dynamics.velocity_torque(spec.model_id, q, dq, theta, md),
                               C @ dq, rtol=1e-12, atol=1e-12 * scale)  # fmt: skip
    h = 1e-6
    M_dot = (dynamics.mass_matrix(spec.model_id, q + h * dq, theta, md)
             - dynamics.mass_matrix(spec.model_id, q - h * dq, theta, md)) / (2 * h)  # fmt: skip
    N = M_dot - 2 * C
    np.testing.assert_allclose(N, -N.T, atol=1e-6 * scale)
    # C from the Christoffel symbols: C(q, a) b = C(q, b) a, which Slotine–Li's regressor needs
    other = np.array(data.draw(st.lists(state, min_size=n, max_size=n)))
    C_other = dynamics.coriolis_matrix(spec.model_id, q, other, theta, md)
    np.testing.assert_allclose(C @ other, C_other @ dq, rtol=1e-10, atol=1e-10 * scale)
    W = dynamics.regressor_matrix(spec.model_id, q, dq, ddq, len(theta), md)
    F = friction_numpy(dq, alpha)
    np.testing.assert_allclose(W @ np.concatenate([theta, alpha]), M @ ddq + C @ dq + G + F,
                               rtol=1e-10, atol=1e-10 * scale)  # fmt: skip
    # the adaptive laws' products, which a model may compute without forming W
    y = np.array(data.draw(st.lists(state, min_size=n, max_size=n)))
    g, u = dynamics.regressor_products(spec.model_id, q, dq, ddq, y, len(theta), md)
    np.testing.assert_allclose(g, W.T @ y, rtol=1e-10, atol=1e-10 * scale)
    np.testing.assert_allclose(u, W @ (W.T @ y), rtol=1e-10, atol=1e-10 * scale**2)
    # the model's C statement (robtrack.compiled.c_kernel) agrees with its numba statement to the
    # bit; a serial chain has one for its generated code only
    if chain is None or generated:
        from robtrack.compiled.c_kernel import evaluate_model

        model_id = spec.generated_id if chain is not None else spec.model_id
        torque = dynamics.velocity_torque(spec.model_id, q, dq, theta, md)
        numba = {"M": M, "C": C, "G": G, "W": W, "g": g, "u": u, "velocity_torque": torque}
        statement = evaluate_model(model_id, q, dq, ddq, theta, y, md)
        for name, value in numba.items():
            np.testing.assert_array_equal(statement[name], value, name)


def two_joint_scenario(kind: str, model: str = "planar2"):
    loads = TABLE1 if model == "planar2" else CHEN_LOADS
    return scenario_from_dict({
        "robot": {"model": model, "loads": loads},
        "initial": {"q": [0.0, 0.0]},
        "trajectory": {"joints": [{}, {}]},
        "controller": {"type": kind, "kp": [[12.0, 1.0], [0.0, 10.0]], "kv": [12.0, 3.0],
                       "M0": [[1.3, 0.1], [0.1, 1.0]], "beta": 0.05, "hinf_rate": 2.0},
    })  # fmt: skip


ADAPTIVE_OPTIONS = {
    "gamma": 0.7, "delta": 0.5, "upsilon": 0.1, "rho": 0.7, "r": 0.5, "boundary_floor": 0.0,
    "leakage": 0.0, "e_modification": 0.0, "dead_zone": 0.0, "projection": None,
    "regressor": "estimated", "linear_gain": "rho", "torque_limit": None,
}  # fmt: skip


def adaptive_reference(kind):
    def law(sc, t, q, e, s, qd, dqd, ddqd, est):
        c = sc.controller
        M0, kp, kv = np.asarray(c.M0), np.asarray(c.kp), np.diag(c.kv)
        return reference_law(kind, ADAPTIVE_OPTIONS, t, q, e, s, qd, dqd, ddqd, est, PAPER_P,
                             M0, kp, kv)  # fmt: skip

    return law


def nominal_reference(kind):
    def law(sc, t, q, e, s, qd, dqd, ddqd, est):
        c = sc.controller
        M, C, G = planar2_mcg(q, dqd + s, TABLE1[0])
        if kind == "hinf":
            rate = c.hinf_rate
            tau = M @ (ddqd - rate * s) + C @ (dqd - rate * e) + G - (s + rate * e) / c.beta
        else:
            v = ddqd - np.asarray(c.kp) @ e - np.diag(c.kv) @ s
            tau = M @ v + C @ (dqd + s) + G
        return tau, 0.0

    return law


def adrc_reference(sc, t, q, e, s, qd, dqd, ddqd, state):
    c = sc.controller
    M, _, _ = planar2_mcg(q, dqd + s, TABLE1[c.nominal_load - 1])
    b0 = 1.0 / np.diag(M)
    z1 = z2 = z3 = np.full(2, state)
    tau = (c.omega_c**2 * (qd - z1) + 2 * c.omega_c * (dqd - z2) + ddqd - z3) / b0
    innovation = q - z1
    d_state = np.concatenate([z2 + 3 * c.omega_o * innovation,
                              z3 + 3 * c.omega_o**2 * innovation + b0 * tau,
                              c.omega_o**3 * innovation])  # fmt: skip
    return tau, d_state


def pd_gravity_dirty_reference(sc, t, q, e, s, qd, dqd, ddqd, state):
    c = sc.controller
    M0, kp, kv = np.asarray(c.M0), np.asarray(c.kp), np.diag(c.kv)
    _, _, G = planar2_mcg(q, dqd, TABLE1[c.nominal_load - 1])
    rate = c.dirty_pole * (q - np.full(2, state))  # ϑ = a (q − χ)
    return M0 @ (-kp @ e - kv @ (rate - dqd)) + G, rate


def slotine_li_reference(sc, t, q, e, s, qd, dqd, ddqd, state):
    # planar2's regressor of M q̈_r + C(q, q̇) q̇_r + F(q̇) written out (C from the Christoffel
    # symbols: C = a sin(q2 − q1) [[0, −q̇2], [q̇1, 0]]), φ = [J1, J2, a, α]
    c = sc.controller
    lam, kd, gamma = c.slotine_lambda, c.slotine_kd, c.slotine_gamma
    dq_hat, dq_r, ddq_r = dqd + s, dqd - lam * e, ddqd - lam * s
    sliding = s + lam * e
    cos, sin = np.cos(q[1] - q[0]), np.sin(q[1] - q[0])
    Y = np.array([[ddq_r[0], 0.0, cos * ddq_r[1] - sin * dq_hat[1] * dq_r[1]],
                  [0.0, ddq_r[1], cos * ddq_r[0] + sin * dq_hat[0] * dq_r[0]]])  # fmt: skip
    f = np.zeros((2, 6))
    for j in range(2):
        sg = np.sign(dq_hat[j])
        f[j, 3 * j : 3 * j + 3] = sg * np.array([1.0, -np.sqrt(abs(dq_hat[j])), abs(dq_hat[j])])
    W = np.hstack([Y, f])
    theta_hat = np.full(W.shape[1], state)
    return W @ theta_hat - kd * sliding, -gamma * W.T @ sliding


def dcal_reference(sc, t, q, e, s, qd, dqd, ddqd, state):
    # Burg–Dawson–Vedagarbha's DCAL in its source's error ẽ = q_d − q, on planar2's [Y, f] at
    # the desired motion; the harness's trajectory is zero (q_d(t ± h) = 0, where W vanishes),
    # so the law's Ẏ_d is 0 here: tests/test_dcal.py holds Ẏ_d to the source example
    c = sc.controller
    k, gamma = c.dcal_k, c.dcal_gamma
    *_, W, _ = planar2_numpy(qd, dqd, ddqd, TABLE1[0])
    if not isinstance(gamma, list):  # one Γ: θ's and the viscous columns only
        m = W.shape[1] - 6
        smooth = [col < m or (col - m) % 3 == 2 for col in range(W.shape[1])]
        gamma = np.where(smooth, gamma, 0.0)
    error = -e
    filt, integral = np.full(2, state), np.full(W.shape[1], state)
    estimate = integral + gamma * (W.T @ error)
    filtered = -k * error + filt
    tau = W @ estimate - k * filtered + error
    d_state = np.concatenate([-(k + 1) * filt + (k**2 + 1) * error,
                              gamma * (W.T @ (error + filtered))])  # fmt: skip
    return tau, d_state


def gsopd_reference(sc, t, q, e, s, qd, dqd, ddqd, state):
    # the saturated output-feedback PD on planar2's nominal model, with C(q, q̇_d) q̇_d (the
    # reading docs/control-law.md states); K_P, K_D the scenario's kp and kv as matrices
    c = sc.controller
    M, C, G = planar2_mcg(q, dqd, TABLE1[c.nominal_load - 1])
    r = np.full(2, state) - c.gsopd_k0 * e
    kp, kv = np.asarray(c.kp), np.diag(c.kv)
    tau = M @ ddqd + C @ dqd + G + kv @ r - kp @ np.tanh(e)
    rate = c.gsopd_alpha * c.gsopd_k0
    return tau, -rate * np.tanh(e) - (rate + c.gsopd_k1) * r


def loria_reference(sc, t, q, e, s, qd, dqd, ddqd, state):
    # Loría's PD+ on a dirty derivative, planar2's nominal model with C(q, q̇_d) q̇_d
    c = sc.controller
    M, C, G = planar2_mcg(q, dqd, TABLE1[c.nominal_load - 1])
    rate = np.full(2, state) + c.loria_b * e
    tau = M @ ddqd + C @ dqd + G - np.asarray(c.kp) @ e - np.diag(c.kv) @ rate
    return tau, -c.loria_a * rate


#: controller type → numpy law (scenario, t, q, e, ŝ, q_d, q̇_d, q̈_d, state) → (τ, state'),
#: with every one of the law's states set to the number ``state``
CONTROLLER_REFERENCES = {
    "adrc": adrc_reference,
    "dcal": dcal_reference,
    "gsopd": gsopd_reference,
    "loria": loria_reference,
    "pd_gravity_dirty": pd_gravity_dirty_reference,
    "slotine_li": slotine_li_reference,
    "theorem1": adaptive_reference("theorem1"),
    "theorem2": adaptive_reference("theorem2"),
    "pd": adaptive_reference("pd"),
    "hinf": nominal_reference("hinf"),
    "computed_torque": nominal_reference("computed_torque"),
}


# a plug-in's law brings its own independent statement (its entry's ``reference``)
for _name, _spec in ctl.CONTROLLERS.items():
    if _spec.reference is not None and _name not in CONTROLLER_REFERENCES:
        _module, _function = _spec.reference.split(":")
        CONTROLLER_REFERENCES[_name] = getattr(importlib.import_module(_module), _function)


def test_every_registered_controller_has_a_reference():
    assert set(ctl.CONTROLLER_KINDS) == set(CONTROLLER_REFERENCES)
    kinds = list(ctl.CONTROLLER_KINDS.values())
    assert len(set(kinds)) == len(kinds)


vec2 = st.lists(state, min_size=2, max_size=2).map(np.array)


#: the two statements of every shipped law, observer and hand-written model: numba's and the
#: generated C's (robtrack.compiled.c_kernel), each held to the same numpy reference
BACKENDS = ("numba", "c")


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", sorted(CONTROLLER_REFERENCES))
@settings(max_examples=30, deadline=None)
@given(t=st.floats(0, 30), q=vec2, e=vec2, s=vec2, qd=vec2, dqd=vec2, ddqd=vec2,
       est=st.floats(0.0, 10.0))  # fmt: skip
def test_controller_contract(kind, backend, t, q, e, s, qd, dqd, ddqd, est):
    sc = two_joint_scenario(kind)
    P = PAPER_P
    tau, d_est = evaluate_control_law(
        build_plant(sc), build_controller(sc, P), t, q, e, s, qd, dqd, ddqd, est, backend=backend
    )
    tau_ref, d_est_ref = CONTROLLER_REFERENCES[kind](sc, t, q, e, s, qd, dqd, ddqd, est)
    np.testing.assert_allclose(tau, tau_ref, rtol=1e-9, atol=1e-9)
    size = controller_state_size(ctl.CONTROLLERS[kind], 2, build_plant(sc).n_theta)
    assert d_est.shape == (size,)
    np.testing.assert_allclose(d_est, np.broadcast_to(d_est_ref, (size,)), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("kind", sorted(CONTROLLER_REFERENCES))
def test_a_controller_declares_its_states_and_builds_them(kind):
    spec = ctl.CONTROLLERS[kind]
    sc = two_joint_scenario(kind)
    m = build_plant(sc).n_theta
    law = spec.implementation()
    x0 = ctl.initial_state(sc, m, np.zeros(2), np.zeros(2), build_plant(sc))
    assert x0.shape == (controller_state_size(spec, 2, m),)
    names = [segment.name for segment in spec.states]
    assert spec.estimate is None or spec.estimate in names
    assert callable(getattr(law, spec.law)) and callable(law.build_params)
    # the state names do not collide with the plant's or an observer's
    from robtrack.compiled.state_layout import state_segments
    from robtrack.observers import OBSERVERS

    for observer in OBSERVERS:
        all_names = [segment.name for segment in state_segments(observer, kind)]
        assert len(set(all_names)) == len(all_names)


def high_gain_numpy(params, state, e, de, ddq, ddqd):
    kappa1, kappa2, eps, limit = params
    n = len(e)
    e_hat1, e_hat2 = state[:n], state[n:]
    innovation = e - e_hat1
    d_state = np.concatenate([e_hat2 + kappa1 / eps * innovation, kappa2 / eps**2 * innovation])
    return np.clip(e_hat2, -limit, limit), d_state


def true_velocity_numpy(params, state, e, de, ddq, ddqd):
    return de, np.concatenate([de, ddq - ddqd])


#: observer type → (its scenario section, numpy (ŝ, d state/dt) of (params, state, e, ė, q̈, q̈_d))
OBSERVER_REFERENCES = {
    "hgo": ({"type": "hgo", "eps": 0.01, "kappa1": 2.5, "saturation": 4.0}, high_gain_numpy),
    "none": ({"type": "none"}, true_velocity_numpy),
}


def test_every_registered_observer_has_a_reference():
    from robtrack.observers import OBSERVERS

    assert set(OBSERVERS) == set(OBSERVER_REFERENCES)
    kinds = [spec.kind for spec in OBSERVERS.values()]
    assert len(set(kinds)) == len(kinds)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(OBSERVER_REFERENCES))
@settings(max_examples=30, deadline=None)
@given(state4=st.lists(state, min_size=4, max_size=4).map(np.array), e=vec2, de=vec2, ddq=vec2,
       ddqd=vec2)  # fmt: skip
def test_observer_contract(name, backend, state4, e, de, ddq, ddqd):
    from robtrack.observers import OBSERVERS, build_observer
    from robtrack.observers.evaluate import evaluate_observer

    section, reference = OBSERVER_REFERENCES[name]
    tree = yaml_tree(two_joint_scenario("pd"))
    tree["observer"] = section
    sc = scenario_from_dict(tree)
    obs = build_observer(sc)
    assert obs.kind == OBSERVERS[name].kind
    s_hat, d_state = evaluate_observer(obs, state4, e, de, ddq, ddqd, backend=backend)
    s_ref, d_ref = reference(obs.params, state4, e, de, ddq, ddqd)
    np.testing.assert_allclose(s_hat, s_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d_state, d_ref, rtol=1e-12, atol=1e-12)
    x0 = OBSERVERS[name].implementation().initial_state(sc.observer, 2, e, de)
    assert x0.shape == (controller_state_size(OBSERVERS[name], 2, 3),)


#: disturbance kind → (its scenario term, numpy ω(t) on one joint)
DISTURBANCE_REFERENCES = {
    "constant": ({"kind": "constant", "value": 1.5}, lambda t: 1.5 + 0 * t),
    "sine": ({"kind": "sine", "amplitude": 2.0, "frequency": 5.0, "phase": 0.3},
             lambda t: 2.0 * np.sin(5.0 * t + 0.3)),
    "decaying_sine": ({"kind": "decaying_sine", "amplitude": 2.0, "decay": 0.5, "frequency": 5.0},
                      lambda t: 2.0 * np.exp(-0.5 * t) * np.sin(5.0 * t)),
    "square": ({"kind": "square", "amplitude": 0.7, "frequency": 2.0},
               lambda t: 0.7 * np.sign(np.sin(2.0 * t))),
}  # fmt: skip


def test_every_disturbance_kind_has_a_reference():
    from robtrack.signals import DISTURBANCE_KINDS

    assert set(DISTURBANCE_KINDS) == set(DISTURBANCE_REFERENCES)


@pytest.mark.parametrize("kind", sorted(DISTURBANCE_REFERENCES))
def test_disturbance_contract(kind):
    from robtrack.signals import build_disturbance, evaluate_disturbance

    term, reference = DISTURBANCE_REFERENCES[kind]
    sc = two_joint_scenario("pd").model_copy(deep=True)
    tree = yaml_tree(sc)
    tree["disturbance"] = [{**term, "joints": [2]}]
    sc = scenario_from_dict(tree)
    times = np.linspace(0.0, 7.0, 701)
    omega = evaluate_disturbance(build_disturbance(sc), times, 2)
    np.testing.assert_allclose(omega[:, 1], reference(times), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(omega[:, 0], 0.0)  # only on the joints it names


def yaml_tree(scenario):
    import yaml

    return yaml.safe_load(scenario.to_yaml())


def test_an_unknown_disturbance_kind_is_refused_with_the_known_ones():
    from robtrack.errors import InputError

    tree = yaml_tree(two_joint_scenario("pd"))
    tree["disturbance"] = [{"kind": "step", "value": 1.0}]
    with pytest.raises(InputError, match="unknown disturbance kind 'step'; known: constant"):
        scenario_from_dict(tree)


def test_the_controller_registry_drives_validation_and_the_lmi():
    from robtrack.errors import InputError
    from robtrack.lmi import scenario_matrices

    for name, spec in ctl.CONTROLLERS.items():
        sc = two_joint_scenario(name)
        assert scenario_matrices(sc)["inequality"] == (spec.inequality or "13")
        assert (name in ctl.ADAPTIVE) == spec.adaptive
    tree = yaml_tree(two_joint_scenario("pd"))
    tree["controller"]["type"] = "lqr"
    with pytest.raises(InputError, match="unknown controller 'lqr'; known: theorem1, theorem2"):
        scenario_from_dict(tree)


def _ramped_sine_reference(t):
    """0.4 sin(2t + 0.3)(1 − exp(−0.3 t³)) and its derivatives by the complex step (f'(t) =
    Im f(t + ih)/h, exact to round-off for an analytic f): q̇_d from q_d, q̈_d from a closed-form
    q̇_d that is itself held to the complex step of q_d."""
    h = 1e-30

    def position(x):
        return 0.4 * np.sin(2 * x + 0.3) * (1 - np.exp(-0.3 * x**3))

    def velocity(x):  # the product rule, written out
        decay = np.exp(-0.3 * x**3)
        return 0.4 * (2 * np.cos(2 * x + 0.3) * (1 - decay)
                      + np.sin(2 * x + 0.3) * 0.9 * x**2 * decay)  # fmt: skip

    stepped = position(t + 1j * h).imag / h
    np.testing.assert_allclose(velocity(t), stepped, atol=1e-14)
    return position(t), stepped, velocity(t + 1j * h).imag / h


#: trajectory kind → (its scenario term, numpy (q_d, q̇_d, q̈_d)(t))
TRAJECTORY_REFERENCES = {
    "ramped_sin": ({"kind": "ramped_sin", "amplitude": 0.4, "frequency": 2.0, "phase": 0.3,
                    "onset_rate": 0.3, "onset_power": 3}, _ramped_sine_reference),
    "sin": ({"kind": "sin", "amplitude": 0.4, "frequency": 2.0, "phase": 0.3},
            lambda t: (0.4 * np.sin(2 * t + 0.3), 0.8 * np.cos(2 * t + 0.3),
                       -1.6 * np.sin(2 * t + 0.3))),
    "cos": ({"kind": "cos", "amplitude": 0.4, "frequency": 2.0, "phase": 0.3},
            lambda t: (0.4 * np.cos(2 * t + 0.3), -0.8 * np.sin(2 * t + 0.3),
                       -1.6 * np.cos(2 * t + 0.3))),
}  # fmt: skip


def test_every_trajectory_kind_has_a_reference():
    from robtrack.signals import TRAJECTORY_KINDS

    assert set(TRAJECTORY_KINDS) == set(TRAJECTORY_REFERENCES)


@pytest.mark.parametrize("kind", sorted(TRAJECTORY_REFERENCES))
def test_trajectory_contract(kind):
    from robtrack.signals import build_trajectory, evaluate_trajectory

    term, reference = TRAJECTORY_REFERENCES[kind]
    tree = yaml_tree(two_joint_scenario("pd"))
    tree["trajectory"] = {"joints": [{"constant": 0.1}, {"constant": -0.2, "terms": [term]}]}
    times = np.linspace(0.0, 7.0, 701)
    qd, dqd, ddqd = evaluate_trajectory(build_trajectory(scenario_from_dict(tree)), times)
    position, velocity, acceleration = reference(times)
    np.testing.assert_allclose(qd[:, 1], -0.2 + position, atol=1e-12)
    np.testing.assert_allclose(dqd[:, 1], velocity, atol=1e-12)
    np.testing.assert_allclose(ddqd[:, 1], acceleration, atol=1e-12)
    np.testing.assert_allclose(qd[:, 0], 0.1, atol=1e-15)
    with pytest.raises(
        InputError, match="unknown trajectory kind 'tan'; known: sin, cos, ramped_sin"
    ):
        scenario_from_dict({**tree, "trajectory": {"joints": [{}, {"terms": [
            {**term, "kind": "tan"}]}]}})  # fmt: skip


def test_a_ramped_sine_needs_its_onset_and_a_power_of_at_least_two():
    tree = yaml_tree(two_joint_scenario("pd"))
    term = {"kind": "ramped_sin", "amplitude": 0.4, "frequency": 2.0, "onset_rate": 0.3}
    tree["trajectory"] = {"joints": [{}, {"terms": [term]}]}
    with pytest.raises(InputError, match="needs 'onset_power'"):
        scenario_from_dict(tree)
    term["onset_power"] = 1.5
    with pytest.raises(InputError, match="onset_power must be ≥ 2"):
        scenario_from_dict(tree)
    plain = {"kind": "sin", "amplitude": 0.4, "frequency": 2.0, "onset_rate": 0.3}
    with pytest.raises(InputError, match="a sin term takes no 'onset_rate'"):
        scenario_from_dict({**tree, "trajectory": {"joints": [{}, {"terms": [plain]}]}})
    term["onset_power"] = 2
    from robtrack.signals import build_trajectory

    qd0, dqd0 = build_trajectory(scenario_from_dict(tree)).initial()
    assert qd0.tolist() == [0.0, 0.0] and dqd0.tolist() == [0.0, 0.0]


def test_the_model_scratch_room_is_what_the_models_declare(monkeypatch):
    """Each model's declared AUX_SIZE fits the room, and the room follows the declarations (it
    was a hard-coded max(8, …) that a model needing more would silently overrun)."""
    import types

    from robtrack.models import ModelSpec

    for spec in MODELS.values():
        if not spec.described:
            assert spec.module.AUX_SIZE <= dynamics.MODEL_AUX_SIZE, spec.name
    roomy = types.ModuleType("roomy")
    roomy.AUX_SIZE = dynamics.MODEL_AUX_SIZE + 40
    monkeypatch.setitem(sys.modules, "roomy", roomy)
    monkeypatch.setitem(
        MODELS,
        "roomy",
        ModelSpec(
            name="roomy", model_id=99, load_fields=(), joints=lambda load: 1, module_name="roomy"
        ),
    )
    assert dynamics._model_aux_size() == roomy.AUX_SIZE
