"""Realistic sensing and actuation (issue 14): the quantizer, the counter-based noise, sampled
control with a zero-order hold and the exactly discretised observer, delay, rate and torque
limits, and the consistency of every new path with today's ideal loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from tests.conftest import CONFIGS

from robtrack.errors import InputError
from robtrack.scenario import load_scenario, read_yaml, scenario_from_dict
from robtrack.sensing import (
    IDEAL,
    SAMPLED,
    SENSED,
    noise_key,
    normal_draws,
    quantize_values,
    splitmix64,
)
from robtrack.simulation import build_system, simulate

CASE1 = read_yaml(CONFIGS / "case1.yaml")


def case1(t_final: float = 1.0, record_dt: float = 2e-4, **sections) -> object:
    tree = {key: (dict(value) if isinstance(value, dict) else value)
            for key, value in CASE1.items()}  # fmt: skip
    tree["simulation"] = {**tree.get("simulation", {}), "t_final": t_final,
                          "record_dt": record_dt}  # fmt: skip
    for key, value in sections.items():
        tree[key] = {**tree.get(key, {}), **value}
    return scenario_from_dict(tree, "case1.yaml")


# --- the generator -----------------------------------------------------------------------------


def splitmix64_sequence(seed: int, count: int) -> list[int]:
    """SplitMix64 as Steele, Lea & Flood (2014) state it, sequentially, in Python integers."""
    mask, state, out = (1 << 64) - 1, seed, []
    for _ in range(count):
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        out.append(z ^ (z >> 31))
    return out


@pytest.mark.parametrize("seed", [0, 1, 12345, noise_key(7)])
def test_the_counter_based_generator_is_splitmix64_indexed_by_position(seed):
    expected = splitmix64_sequence(seed, 50)
    assert [int(splitmix64(seed, i)) for i in range(50)] == expected


def test_normal_draws_have_zero_mean_unit_variance_and_no_memory():
    count = 200_000
    draws = normal_draws(noise_key(3), np.arange(count))
    assert abs(draws.mean()) < 4.0 / math.sqrt(count)
    assert abs(draws.std() - 1.0) < 0.01
    assert abs(np.corrcoef(draws[:-1], draws[1:])[0, 1]) < 4.0 / math.sqrt(count)
    # a normal's tails: about 4.55 % beyond 2σ
    assert abs(np.mean(np.abs(draws) > 2.0) - 0.0455) < 0.003
    other = normal_draws(noise_key(4), np.arange(count))
    assert abs(np.corrcoef(draws, other)[0, 1]) < 4.0 / math.sqrt(count)


def test_a_draw_depends_on_its_counter_only_not_on_the_order_of_evaluation():
    counters = np.arange(1000)
    shuffled = np.random.default_rng(0).permutation(counters)
    key = noise_key(11)
    np.testing.assert_array_equal(normal_draws(key, counters)[shuffled],
                                  normal_draws(key, shuffled))  # fmt: skip


# --- the quantizer -----------------------------------------------------------------------------


def test_the_quantizer_rounds_to_the_nearest_count_ties_upward():
    values = [0.0, 0.04, 0.05, 0.051, -0.05, -0.051, 0.149, 0.151, -0.26, 1.0]
    expected = [0.0, 0.0, 0.1, 0.1, 0.0, -0.1, 0.1, 0.2, -0.3, 1.0]
    np.testing.assert_allclose(quantize_values(np.array(values), 0.1), expected, atol=1e-15)
    np.testing.assert_array_equal(quantize_values(np.array(values), 0.0), values)


@given(value=st.floats(-50.0, 50.0), counts=st.integers(16, 1 << 20))
def test_a_quantized_angle_is_a_whole_count_within_half_a_count(value, counts):
    quantum = 2.0 * math.pi / counts
    y = float(quantize_values(np.array([value]), quantum)[0])
    assert abs(y - value) <= 0.5 * quantum * (1 + 1e-9)
    assert abs(y / quantum - round(y / quantum)) < 1e-6


# --- the ideal keys change nothing -------------------------------------------------------------


def test_ideal_sensing_keys_keep_todays_loop_bit_for_bit():
    plain = case1()
    spelled = case1(sensing={"noise_std": 0.0, "bias": 0.0}, control={"period": None},
                    actuator={"torque_limit": None})  # fmt: skip
    assert build_system(spelled).sensing.mode == IDEAL
    a, b = simulate(plain).trace, simulate(spelled).trace
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_the_sensed_path_with_exact_measurement_equals_the_ideal_loop():
    # the SENSED kernel (measurement model and actuator in every stage) on an exact sensor and
    # an unlimited actuator must reproduce the IDEAL kernel's arithmetic
    scenario = case1()
    system = build_system(scenario)
    forced = system._replace(sensing=system.sensing._replace(mode=SENSED))
    a, b = simulate(scenario, system).trace, simulate(scenario, forced).trace
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.de_hat, b.de_hat)
    np.testing.assert_array_equal(a.tau, b.tau)


# --- sampled control ---------------------------------------------------------------------------


def test_the_torque_is_held_constant_inside_every_sample_period():
    result = simulate(case1(control={"period": 1e-3}, sensing={"counts_per_revolution": 4096}))
    assert result.system.sensing.mode == SAMPLED
    tau = result.trace.tau  # recorded every RK4 step, 5 per sample
    blocks = tau[: tau.shape[0] // 5 * 5].reshape(-1, 5, tau.shape[1])
    np.testing.assert_array_equal(blocks, np.repeat(blocks[:, :1], 5, axis=1))
    assert np.abs(np.diff(blocks[:, 0], axis=0)).max() > 0.0  # and it does change at samples


def test_sampled_control_converges_to_the_continuous_loop_at_first_order_in_the_period():
    """ZOH holds τ across the RK4 stages, so period = dt cannot equal the continuous run to
    round-off; its gap to the continuous run must shrink like the period."""
    gaps = []
    for dt in (4e-4, 2e-4, 1e-4):
        grid = {"dt": dt, "record_dt": 4e-4}
        continuous = simulate(case1(simulation=grid))
        sampled = simulate(case1(simulation=grid, control={"period": dt}))
        gaps.append(np.abs(sampled.trace.q - continuous.trace.q).max())
    ratios = [gaps[0] / gaps[1], gaps[1] / gaps[2]]
    assert all(1.7 < r < 2.3 for r in ratios), (gaps, ratios)
    assert gaps[-1] < 3e-4  # rad, after 1 s


def test_the_discretised_observer_matches_the_continuous_one_under_held_input():
    from robtrack.observers.high_gain import sampled_params

    observer = load_scenario(CONFIGS / "case1.yaml").observer
    period = 1e-3
    f11, f12, f21, f22, g1, g2 = sampled_params(observer, 2, period)
    k1, k2 = observer.kappa1 / observer.eps, observer.kappa2 / observer.eps**2
    state, held = np.array([0.3, -2.0]), 0.1

    def rhs(x):
        return np.array([x[1] + k1 * (held - x[0]), k2 * (held - x[0])])

    x, h = state.copy(), period / 2000  # RK4 of the continuous observer over one period
    for _ in range(2000):
        a = rhs(x)
        b = rhs(x + h / 2 * a)
        c = rhs(x + h / 2 * b)
        d = rhs(x + h * c)
        x = x + h / 6 * (a + 2 * b + 2 * c + d)
    exact = np.array([[f11, f12], [f21, f22]]) @ state + np.array([g1, g2]) * held
    np.testing.assert_allclose(exact, x, rtol=1e-10, atol=1e-10)


def test_noise_and_bias_reach_the_law_with_their_mean_and_std():
    # with the true-velocity reference sampled at record_dt, the observer's first state at a
    # sample is the error measured at the one before: ê1[k] − e[k−1] = b + ν[k−1]
    std, bias = 2e-3, 5e-4
    result = simulate(case1(t_final=4.0, record_dt=1e-3, observer={"type": "none"},
                            control={"period": 1e-3},
                            sensing={"noise_std": std, "bias": bias}))  # fmt: skip
    offsets = result.trace.e_hat[1:] - result.trace.e[:-1]
    count = offsets.shape[0]
    assert np.abs(offsets.mean(axis=0) - bias).max() < 4 * std / math.sqrt(count)
    assert np.abs(offsets.std(axis=0) / std - 1.0).max() < 0.06
    # the two joints draw independently
    assert abs(np.corrcoef(offsets[:, 0], offsets[:, 1])[0, 1]) < 4 / math.sqrt(count)


def test_the_encoder_quantizes_what_the_law_sees():
    counts = 1024
    result = simulate(case1(record_dt=1e-3, observer={"type": "none"}, control={"period": 1e-3},
                            sensing={"counts_per_revolution": counts}))  # fmt: skip
    measured = result.trace.e_hat[1:] + result.trace.q_d[:-1]
    quantum = 2 * math.pi / counts
    np.testing.assert_allclose(measured / quantum, np.round(measured / quantum), atol=1e-6)
    assert np.abs(measured - result.trace.q[:-1]).max() <= 0.5 * quantum * (1 + 1e-9)


def test_noise_is_reproducible_and_follows_the_seed():
    sensing = {"noise_std": 1e-3}
    a = simulate(case1(control={"period": 1e-3}, sensing=sensing)).trace
    b = simulate(case1(control={"period": 1e-3}, sensing=sensing)).trace
    c = simulate(case1(control={"period": 1e-3}, sensing={**sensing, "seed": 99})).trace
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, c.tau)


def test_a_delay_of_k_samples_shifts_the_torque_by_exactly_k_samples():
    # the PD ablation without feedback gains commands τ = M0 q̈_d(t): a function of time only,
    # so the delayed run's torque is the undelayed one's, k samples later, and 0 before
    law = {"type": "pd", "kp": 0.0, "kv": 0.0}
    delay, steps = 3, 5
    plain = simulate(case1(controller=law, control={"period": 1e-3})).trace.tau
    late = simulate(case1(controller=law, control={"period": 1e-3, "delay": delay})).trace.tau
    shift = delay * steps
    np.testing.assert_array_equal(late[shift:], plain[:-shift])
    np.testing.assert_array_equal(late[:shift], 0.0)


def test_rate_and_torque_limits_hold_at_the_plant():
    rate, limit, period = 500.0, 40.0, 1e-3
    actuator = {"rate_limit": rate, "torque_limit": [limit, 30.0]}
    result = simulate(case1(control={"period": period}, actuator=actuator))
    tau = result.trace.tau[::5]  # one row per sample
    assert np.abs(np.diff(tau, axis=0)).max() <= rate * period * (1 + 1e-12)
    assert np.abs(tau[:, 0]).max() <= limit and np.abs(tau[:, 1]).max() <= 30.0
    assert np.abs(np.diff(tau, axis=0)).max() == pytest.approx(rate * period)  # it binds


def test_the_actuator_torque_limit_also_applies_to_continuous_control():
    result = simulate(case1(actuator={"torque_limit": 20.0}))
    assert build_system(case1(actuator={"torque_limit": 20.0})).sensing.mode == SENSED
    assert np.abs(result.trace.tau).max() == pytest.approx(20.0)


# --- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sections", "needle"),
    [
        ({"control": {"period": 0.0}}, "control.period"),
        ({"control": {"period": -1e-3}}, "control.period"),
        ({"control": {"period": 3e-4}}, "is not a multiple of simulation.dt"),
        ({"control": {"period": 1e-3, "delay": 1000}}, "is not shorter than the run"),
        ({"control": {"period": 1e-3, "delay": -1}}, "control.delay"),
        ({"control": {"delay": 2}}, "control.delay: needs sampled control"),
        ({"actuator": {"rate_limit": 10.0}}, "actuator.rate_limit: needs sampled control"),
        ({"actuator": {"torque_limit": [1.0, 2.0, 3.0]}}, "actuator.torque_limit: needs one"),
        ({"actuator": {"torque_limit": 0.0}}, "actuator.torque_limit"),
        ({"sensing": {"counts_per_revolution": 0}}, "sensing.counts_per_revolution"),
        ({"sensing": {"quantum": -0.001}}, "sensing.quantum"),
        ({"sensing": {"quantum": 0.001, "counts_per_revolution": 10}}, "not both"),
        ({"sensing": {"noise_std": -1.0}}, "sensing.noise_std"),
        ({"sensing": {"bias": [0.0]}}, "sensing.bias: needs one value or 2"),
        ({"sensing": {"noise_std": float("nan")}}, "sensing.noise_std"),
    ],
)
def test_bad_sensing_control_and_actuator_input_is_refused_by_field(sections, needle):
    with pytest.raises(InputError) as info:
        case1(**sections)
    message = str(info.value)
    assert needle in message and "\n" not in message and message.startswith("case1.yaml"), message


def test_the_velocity_estimate_error_is_zero_with_true_velocity_and_not_with_the_observer():
    from robtrack.metrics import summarize

    reference = summarize(simulate(case1(t_final=3.0, observer={"type": "none"})))
    observed = summarize(simulate(case1(t_final=3.0)))
    assert np.abs(reference["velocity_estimate_error_rms"]).max() < 1e-12
    assert np.all(observed["velocity_estimate_error_rms"] > 1e-3)
