"""The baselines that need no velocity sensor (adrc, slotine_li, pd_gravity_dirty), the
chattering metrics, and a controller's own states in the trace.

The compiled laws equal their numpy statements in tests/test_contracts.py; here each tracks a
known case (planar2 with one load, no friction, no disturbance, the high-gain observer's
measurements) to a tolerance measured on this code (stated with each).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from tests.conftest import CONFIGS

from robtrack.metrics import torque_high_frequency_share, torque_variation_rate
from robtrack.scenario import read_yaml, scenario_from_dict
from robtrack.simulation import simulate

#: controller → (tolerance on max |e| over t ∈ [9, 10] s [rad], what was measured)
KNOWN_CASE = {
    # the ESO lags the coupling torques it estimates: 0.0091 rad measured
    "adrc": (0.02, "tracking a sinusoid"),
    # θ̂(0) is the true φ; adaptation drifts it during the start-up: 0.0027 rad measured
    "slotine_li": (0.01, "tracking a sinusoid"),
    # no q̈_d feedforward, so a constant q_d (regulation): 2.6e-5 rad measured
    "pd_gravity_dirty": (1e-4, "regulation"),
}


@functools.cache
def known_case(kind: str):
    tree = read_yaml(CONFIGS / "case1.yaml")
    tree["robot"]["loads"] = [{**tree["robot"]["loads"][0], "alpha": [0.0] * 6}]
    tree.update({"disturbance": [], "switching": {"type": "none"},
                 "simulation": {"t_final": 10.0, "dt": 2e-4, "record_dt": 1e-3}})  # fmt: skip
    if kind == "pd_gravity_dirty":
        tree["trajectory"] = {"joints": [{"constant": 0.5}, {"constant": -0.3}]}
    tree["controller"] = {"type": kind, "kp": [25.0, 25.0], "kv": [10.0, 10.0]}
    return simulate(scenario_from_dict(tree))


@pytest.mark.parametrize("kind", sorted(KNOWN_CASE))
def test_each_baseline_tracks_a_known_case(kind):
    tolerance, _ = KNOWN_CASE[kind]
    result = known_case(kind)
    assert not result.diverged
    late = result.trace.time >= 9.0
    assert np.abs(result.trace.e[late]).max() < tolerance


def test_a_controllers_own_states_are_in_the_trace_and_trace_h5(tmp_path):
    from robtrack.io import load_trace, read_trace, write_trace

    trace = known_case("adrc").trace
    assert trace.controller_state.shape == (trace.time.size, 6)
    assert trace.controller_state_names[:2] == ["eso_position_1 [rad]", "eso_position_2 [rad]"]
    # z1 estimates q, z2 estimates q̇ once the ESO has converged
    late = trace.time >= 5.0
    np.testing.assert_allclose(trace.controller_state[late, :2], trace.q[late], atol=1e-3)
    np.testing.assert_allclose(trace.controller_state[late, 2:4], trace.dq[late], atol=0.05)
    np.testing.assert_array_equal(trace.estimate, 0.0)  # ADRC has no adaptive estimate
    write_trace(tmp_path / "trace.h5", trace)
    back = read_trace(tmp_path / "trace.h5")
    np.testing.assert_array_equal(back.controller_state, trace.controller_state)
    assert back.controller_state_names == trace.controller_state_names
    ds = load_trace(tmp_path / "trace.h5")
    assert ds["controller_state"].dims == ("time", "controller_state_index")
    assert str(ds["controller_state_name"].values[2]) == "eso_velocity_1"
    assert str(ds["controller_state_units"].values[4]) == "rad/s²"
    assert "eso_disturbance_2 [rad/s²]" in trace.to_pandas().columns


def test_slotine_li_records_its_parameter_vector_and_judges_it():
    trace = known_case("slotine_li").trace
    # θ̂ = [J1, J2, a, α (6)]: 9 states; the trace's estimate is max_k |θ̂_k|
    assert trace.controller_state.shape[1] == 9
    np.testing.assert_allclose(trace.estimate, np.abs(trace.controller_state).max(axis=1))


def test_the_variation_rate_of_a_sine_is_four_amplitudes_per_period():
    time = np.linspace(0.0, 10.0, 10_001)
    tau = np.column_stack([3.0 * np.sin(2 * np.pi * 2.0 * time), np.zeros_like(time)])
    rate = torque_variation_rate(time, tau)
    np.testing.assert_allclose(rate, [4 * 3.0 * 2.0, 0.0], rtol=1e-3)


def test_the_high_frequency_share_splits_power_at_the_cutoff():
    time = np.arange(0.0, 10.0, 1e-3)
    slow, fast = (
        np.sin(2 * np.pi * 1.0 * time),
        0.5 * np.sign(np.sin(2 * np.pi * 100.0 * time + 0.3)),
    )
    tau = np.column_stack([slow, slow + fast, fast])
    share = torque_high_frequency_share(time, tau, 20.0)
    # the two lie in separate bands, so the mixed joint's share is the fast part's variance share
    expected = fast.var() / (slow.var() + fast.var())  # about 1/3
    np.testing.assert_allclose(share, [0.0, expected, 1.0], atol=2e-3)
    assert np.isnan(torque_high_frequency_share(time[:4], tau[:4], 20.0)).all()


def test_the_padded_periodogram_keeps_the_unpadded_share():
    # case 1's steady-state window: 18,001 samples (47 × 383), padded to a fast FFT length
    rng = np.random.default_rng(3)
    time = np.arange(18_001) * 1e-3
    tau = np.column_stack([
        np.sin(2 * np.pi * 0.7 * time) + 0.05 * rng.standard_normal(time.size),
        np.sign(np.sin(2 * np.pi * 35.0 * time)) + np.cumsum(rng.standard_normal(time.size)) * 1e-2,
    ])  # fmt: skip
    centred = tau - tau.mean(axis=0)
    power = np.abs(np.fft.rfft(centred, axis=0)) ** 2  # unpadded, numpy's own FFT
    power[1 : (time.size + 1) // 2] *= 2.0
    frequencies = np.fft.rfftfreq(time.size, 1e-3)
    unpadded = power[frequencies > 20.0].sum(axis=0) / power[1:].sum(axis=0)
    np.testing.assert_allclose(torque_high_frequency_share(time, tau, 20.0), unpadded, rtol=0.02)


def test_the_paper_laws_chatter_where_the_baselines_do_not():
    # the shipped case 1 (20 s): Theorem 1's τ2 oscillates at high frequency once b(t) has
    # decayed (issue 15); hinf, with no switching term, does not
    from robtrack.metrics import summarize
    from robtrack.scenario import load_scenario

    summaries = {kind: summarize(simulate(load_scenario(
        CONFIGS / "case1.yaml", [f"controller.type={kind}"])))
        for kind in ("theorem1", "hinf")}  # fmt: skip
    assert summaries["theorem1"]["torque_high_frequency_share"][1] > 0.05
    assert summaries["hinf"]["torque_high_frequency_share"][1] < 0.01
    assert (summaries["theorem1"]["torque_variation_rate"][1]
            > 3 * summaries["hinf"]["torque_variation_rate"][1])  # fmt: skip


def test_a_law_that_ignores_the_observer_is_not_labelled_by_it():
    from robtrack.scenario import load_scenario
    from robtrack.simulation import non_realizable_labels

    def labels(kind):
        return non_realizable_labels(load_scenario(
            CONFIGS / "case1.yaml", [f"controller.type={kind}", "observer.type=none"]))  # fmt: skip

    assert labels("adrc") == labels("pd_gravity_dirty") == []
    assert labels("slotine_li") and labels("theorem1")  # these use the (true) velocity
