"""The drift diagnostic (robtrack.drift, issue 28): it tells settled from drifting slowly, on
synthetic envelopes with known rates and on the runs the issue names."""

from __future__ import annotations

import numpy as np
import pytest
from tests.conftest import CONFIGS

from robtrack.drift import DRIFT_RATE, drift_summary, verdicts_at


def _series(time, error, torque, estimate=None):
    zeros = np.zeros((time.size, 2))
    return {"error": np.column_stack([error, 0.5 * error]),
            "torque": np.column_stack([torque, torque]),
            "estimate": np.zeros(time.size) if estimate is None else estimate,
            "velocity_error": zeros}  # fmt: skip


TIME = np.arange(0.0, 300.0, 0.01)
OSCILLATION = np.abs(np.sin(2.0 * TIME))  # a periodic steady state: its envelope is flat


def test_a_periodic_steady_state_is_settled():
    s = drift_summary(TIME, _series(TIME, 0.01 * OSCILLATION, 20.0 * OSCILLATION), 2.0, 300.0,
                      False)  # fmt: skip
    assert s["drift_verdict"] == "settled" and s["drift_growing"] == []
    assert abs(s["drift_rate_torque"]) < 1e-9


@pytest.mark.parametrize("rate", [1e-3, 5 * DRIFT_RATE])
def test_slow_exponential_growth_is_drift_and_its_rate_is_measured(rate):
    growth = np.exp(rate * TIME)
    s = drift_summary(TIME, _series(TIME, 0.01 * OSCILLATION, 20.0 * OSCILLATION * growth), 2.0,
                      300.0, False)  # fmt: skip
    assert s["drift_verdict"] == "drifting" and s["drift_growing"] == ["torque"]
    assert s["drift_rate_torque"] == pytest.approx(rate, rel=0.05)


def test_growth_below_the_documented_rate_and_decay_are_settled():
    s = drift_summary(TIME, _series(TIME, 0.01 * np.exp(-0.01 * TIME) * OSCILLATION,
                                    20.0 * OSCILLATION * np.exp(0.2 * DRIFT_RATE * TIME)),
                      2.0, 300.0, False)  # fmt: skip
    assert s["drift_verdict"] == "settled" and s["drift_rate_error"] < 0


def test_a_run_too_short_to_judge_and_a_diverged_run():
    short = np.arange(0.0, 8.0, 0.01)
    s = drift_summary(short, _series(short, short, short), 2.0, 8.0, False)
    assert s["drift_verdict"] == "undetermined"
    assert drift_summary(TIME, _series(TIME, TIME, TIME), 2.0, 300.0, True)["drift_verdict"] == (
        "diverged"
    )


def test_the_runs_of_the_issue_eps_0001_drifts_at_300_s_and_a_converging_loop_settles():
    """ε = 0.001 of case 1 survives 300 s, and its old criterion (the estimate's slope over the
    last 5 s) glossed it as converging; it diverges near 2,100 s. The diagnostic calls it
    drifting at 300 s. A PD loop with true velocity and no switching converges to a periodic
    steady state: settled."""
    from robtrack.metrics import summarize
    from robtrack.scenario import load_scenario
    from robtrack.simulation import simulate

    case1 = CONFIGS / "case1.yaml"
    common = ["observer.eps=0.001", "switching.seed=37", "simulation.record_dt=0.01"]
    slow = summarize(simulate(load_scenario(case1, [
        *common, "simulation.t_final=300", "output.drift_horizons=[100, 1000]"])))  # fmt: skip
    assert not slow["diverged"] and slow["drift_verdict"] == "drifting"
    # its first 100 s are the run of 100 s (causal loop, switching drawn in time order): the
    # verdict at 100 s is that run's, and 1,000 s, never reached, is left out
    shorter = summarize(simulate(load_scenario(case1, [*common, "simulation.t_final=100"])))
    assert slow["drift_verdict_at"] == {"100": shorter["drift_verdict"]}
    assert {"torque", "estimate"} <= set(slow["drift_growing"])
    assert slow["time_to_divergence"] == 300.0 and slow["divergence_censored"]
    steady = summarize(simulate(load_scenario(case1, [
        "controller.type=pd", "observer.type=none", "switching.type=none",
        "simulation.t_final=60", "disturbance=[]",
        "robot.loads=[{m1: 1.0, r1: 1.0, l1: 2.0, m2: 1.0, r2: 1.0, alpha: [0, 0, 0, 0, 0, 0]}]",
    ])))  # fmt: skip
    assert steady["drift_verdict"] == "settled", steady["drift_growing"]


def test_the_time_to_divergence_fit_recovers_a_known_exponent():
    from robtrack.report import divergence_fit

    rng = np.random.default_rng(1)
    eps = np.repeat([0.002, 0.003, 0.005, 0.01], 5)
    times = 4.0 * eps**-1.2 * np.exp(0.05 * rng.standard_normal(eps.size))
    fit = divergence_fit(list(zip(eps, times, strict=True)))
    assert fit["low"] < -1.2 < fit["high"] and fit["high"] - fit["low"] < 0.2
    assert divergence_fit([(0.005, 190.0), (0.005, 185.0), (0.005, 200.0)]) is None  # one ε


def test_the_verdict_at_each_shorter_horizon_is_judged_on_that_prefix():
    # flat for 150 s, then the torque's envelope grows at 5x the drift rate; diverged at 280 s
    growth = np.exp(5 * DRIFT_RATE * np.maximum(TIME - 150.0, 0.0))
    series = _series(TIME, 0.01 * OSCILLATION, 20.0 * OSCILLATION * growth)
    at = verdicts_at(TIME, series, 2.0, 300.0, None, [100.0, 300.0, 120.0, 3000.0])
    assert at == {"100": "settled", "120": "settled", "300": "drifting"}
    at = verdicts_at(TIME, series, 2.0, 280.0, 280.0, [100.0, 280.0, 1000.0])
    assert at == {"100": "settled", "280": "diverged", "1000": "diverged"}
    prefix = {k: v[TIME <= 100.0] for k, v in series.items()}
    assert (
        at["100"] == drift_summary(TIME[TIME <= 100.0], prefix, 2.0, 100.0, False)["drift_verdict"]
    )


def _envelopes_by_loop(time, series, start, end):
    """windowed_envelopes' definition, one window at a time (the reference)."""
    from robtrack.drift import window_length

    length = window_length(end - start)
    count = int(np.floor((end - start) / length + 1e-9))
    edges = end - length * np.arange(count, -1, -1)
    found = {}
    for name, values in series.items():
        worst = np.abs(values) if values.ndim == 1 else np.abs(values).max(axis=1)
        rows = []
        for k in range(count):
            inside = (time >= edges[k]) & ((time < edges[k + 1]) | (k == count - 1))
            rows.append(worst[inside].max() if inside.any() else np.nan)
        found[name] = np.array(rows)
    return found


@pytest.mark.parametrize("samples", [0, 1, 3, 400, 2001])
def test_windowed_envelopes_equal_a_window_by_window_maximum(samples):
    # a run that ends early (a divergence) leaves its last windows empty: NaN
    from robtrack.drift import windowed_envelopes

    rng = np.random.default_rng(samples)
    time = np.linspace(2.0, 2.0 + 0.01 * max(samples - 1, 0), samples)
    series = {"error": rng.normal(size=(samples, 3)), "estimate": rng.normal(size=samples)}
    _, found = windowed_envelopes(time, series, 2.0, 40.0)
    expected = _envelopes_by_loop(time, series, 2.0, 40.0)
    for name in series:
        np.testing.assert_array_equal(found[name], expected[name])
    if samples == 2001:  # samples over 2–22 s: the windows over 5–40 s end empty
        assert np.isfinite(found["error"][0]) and np.isnan(found["error"][-1])


def test_a_verdict_that_a_change_of_horizon_within_5_percent_reverses_is_borderline():
    """Issue 42: two stationary runs got drifting/settled verdicts that flipped when the horizon
    moved by 5–10 s. A verdict stands only if the prefixes ending at 95 % and 97.5 % of the
    horizon get it too."""
    t = np.arange(0.0, 300.0, 0.01)

    def verdict(error):
        series = {"error": error, "torque": np.ones_like(t), "estimate": np.ones_like(t),
                  "velocity_error": np.full_like(t, 1e-3)}  # fmt: skip
        return drift_summary(t, series, 2.0, 300.0, False)

    flat = 0.05 * (1 + 0.01 * np.sin(37 * t))
    growing = 0.05 * np.exp(1e-3 * t)
    late_step = flat * np.where(t > 292.0, 1.10, 1.0)  # a step in the last 3 % only
    assert verdict(flat)["drift_verdict"] == "settled"
    assert verdict(growing)["drift_verdict"] == "drifting"
    judged = verdict(late_step)
    assert judged["drift_verdict"] == "borderline"
    # the run's own horizon alone would have called it drifting, the 95 % prefix settled
    assert judged["drift_verdict_checks"] == {"0.95": "settled", "0.975": "drifting"}
    assert verdict(flat)["drift_verdict_checks"] == {"0.95": "settled", "0.975": "settled"}


def test_a_curved_eps_law_is_told_from_a_power_law():
    """Issue 42: one exponent with a ±0.07 interval was the wrong model for a law whose local
    exponent moves across the decade; the quadratic term's interval tells the two apart."""
    from robtrack.report.sections import divergence_curvature

    rng = np.random.default_rng(3)
    eps = np.repeat([0.001, 0.002, 0.003, 0.005, 0.01], 5)
    noise = np.exp(0.02 * rng.standard_normal(eps.size))
    power = divergence_curvature(list(zip(eps, 4.0 * eps**-1.6 * noise, strict=True)))
    assert not power["curved"] and power["low"] < 0.0 < power["high"]
    assert all(abs(c["exponent"] + 1.6) < 0.05 for c in power["local"])
    # local exponent −1.6 + 2c log(ε/0.003): about −1.2 at ε = 0.001, −2.1 at 0.01, as measured
    x = np.log(eps / 0.003)
    times = np.exp(6.0 - 1.6 * x - 0.2 * x * x) * noise
    curved = divergence_curvature(list(zip(eps, times, strict=True)))
    assert curved["curved"] and curved["high"] < 0.0
    exponents = [c["exponent"] for c in curved["local"]]
    assert exponents == sorted(exponents, reverse=True)  # steeper as ε grows
    assert divergence_curvature([(0.005, 190.0), (0.01, 50.0), (0.01, 48.0)]) is None
