"""Drift: whether a run has settled, is drifting slowly, or diverged, measured on windowed
envelopes rather than glimpsed from the last few seconds.

A loop that "converges" has envelopes (the largest |e|, |τ|, |estimate| and observer velocity
error over successive windows) that stop growing; a loop that drifts has some envelope that keeps
growing, however slowly, and a slope over the last 5 s of a 300 s run cannot tell the two apart
(ε = 0.001 of case 1 survives 300 s with a small slope and diverges near 2,100 s). So every run's
summary carries:

- the envelopes over successive windows of :func:`window_length` after the transient, aligned to
  end at the run's end;
- for each envelope its growth rate [1/s]: the least-squares slope of log(envelope) against the
  windows' mid-times, over the windows of the last third of the run (at least two);
- a verdict: ``diverged`` (the run passed a divergence bound), ``drifting`` (some envelope grows
  at more than :data:`DRIFT_RATE` per second and by more than :data:`MIN_GROWTH` over the
  fitted windows), ``settled`` (none does), ``borderline`` (the run's verdict and the verdicts
  of its prefixes ending within 5 % before its end, :data:`HORIZON_CHECKS`, disagree: a verdict
  that so small a change of horizon reverses is noise, not a finding) or ``undetermined``
  (fewer than two windows fit after the transient: too short a run to judge).

A rate of 2e-4 /s is a doubling in about an hour. An envelope whose fitted windows all stay below
its noise floor (:data:`FLOORS`) counts as not growing (a law without an estimate has none).
"Bounded" and "converges" in robtrack's report and docs need ``settled`` at every horizon run.
One long run also answers for its shorter horizons: :func:`verdicts_at` judges the run as if it
had ended at each horizon of ``output.drift_horizons`` (its prefix is that shorter run: the
loop is causal and the switching signal is drawn in time order).
Pure functions of arrays; :func:`robtrack.metrics.summarize` calls :func:`drift_summary`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: the envelopes judged, in this order
QUANTITIES = ("error", "torque", "estimate", "velocity_error")
#: growth faster than this [1/s] is drift (ln 2 / 2e-4 s ≈ 58 min to double)
DRIFT_RATE = 2e-4
#: and it must add up to at least this relative growth over the fitted windows (1 %), so that
#: round-off on a constant envelope is not drift
MIN_GROWTH = 0.01
#: envelopes whose fitted windows stay below these are noise, not growth: [rad], [N·m], [1],
#: [rad/s]
FLOORS = {"error": 1e-6, "torque": 1e-6, "estimate": 1e-9, "velocity_error": 1e-6}
#: the windows: at least this long [s], at most this many after the transient
MIN_WINDOW_S, MAX_WINDOWS = 5.0, 12
#: a settled or drifting verdict stands only if the run's prefixes ending at these fractions of
#: its horizon get it too (otherwise ``borderline``): within 5 %, as the standard asks of a
#: verdict ("a verdict a 2 % change of horizon reverses is noise")
HORIZON_CHECKS = (0.95, 0.975)


def window_length(span: float) -> float:
    """The window [s] for ``span`` seconds after the transient: span / 12, at least 5 s."""
    return max(MIN_WINDOW_S, span / MAX_WINDOWS)


def windowed_envelopes(
    time: np.ndarray, series: dict[str, np.ndarray], start: float, end: float
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(window mid-times [s], each series' envelope per window): the largest |value| over the
    samples of each window of :func:`window_length`, windows aligned to end at ``end`` and
    starting at or after ``start``. A series is (samples,) or (samples, n) (max over joints)."""
    length = window_length(end - start)
    count = math.floor((end - start) / length + 1e-9)
    if count < 1:
        return np.zeros(0), {name: np.zeros(0) for name in series}
    edges = end - length * np.arange(count, -1, -1)
    cut = np.searchsorted(time, edges, side="left")
    cut[-1] = time.size
    mids = 0.5 * (edges[:-1] + edges[1:])
    empty = cut[1:] <= cut[:-1]
    envelopes = {}
    for name, values in series.items():
        # np.maximum.reduceat takes each window's max from its start to the next start; the
        # appended −inf gives a start at the end of the samples a valid index (an empty
        # window's envelope is then set to NaN)
        worst = np.append(joint_max_abs(values[: time.size]), -np.inf)
        envelope = np.maximum.reduceat(worst, cut[:-1])
        envelope[empty] = np.nan
        envelopes[name] = envelope
    return mids, envelopes


def joint_max_abs(values: np.ndarray) -> np.ndarray:
    """max_j |values[:, j]| per sample of a (samples, n) array, or |values| of a (samples,) one,
    a column at a time (numpy reduces along a short last axis some 20 times slower)."""
    if values.ndim == 1:
        return np.abs(values)
    worst = np.abs(values[:, 0])
    for j in range(1, values.shape[1]):
        np.maximum(worst, np.abs(values[:, j]), out=worst)
    return worst


def growth_rate(mids: np.ndarray, envelope: np.ndarray, floor: float) -> tuple[float, float]:
    """(rate [1/s], relative growth over the span) of an envelope's windows: the least-squares
    slope of log(envelope) against the mid-times, and exp(slope · span) − 1; (0, 0) when every
    window is below ``floor``, NaN for fewer than two finite windows."""
    keep = np.isfinite(envelope)
    mids, envelope = mids[keep], envelope[keep]
    if mids.size < 2:
        return math.nan, math.nan
    if envelope.max() < floor:
        return 0.0, 0.0
    from robtrack.summation import least_squares_slope

    # the C library's log, as the batch evaluation's compiled summary takes it (numpy's SIMD
    # log may differ in the last bit)
    logs = np.array([math.log(v) for v in np.maximum(envelope, floor)])
    slope = least_squares_slope(mids - mids[-1], logs)
    return slope, math.expm1(slope * float(mids[-1] - mids[0]))


def drift_summary(
    time: np.ndarray, series: dict[str, np.ndarray], transient: float, t_end: float,
    diverged: bool,
) -> dict[str, Any]:  # fmt: skip
    """The drift keys of a run's summary (see docs/interfaces.md): ``drift_verdict``,
    ``drift_verdict_checks`` (the verdicts of the prefixes ending at :data:`HORIZON_CHECKS` of
    the horizon, which a settled or drifting verdict must agree with), ``drift_window_s``,
    ``drift_rate_<quantity>`` [1/s] and ``drift_envelopes`` (the window mid-times and each
    envelope)."""
    summary = _single_horizon(time, series, transient, t_end, diverged)
    checks: dict[str, str] = {}
    if summary["drift_verdict"] in ("settled", "drifting"):
        for fraction in HORIZON_CHECKS:
            horizon = float(t_end) * fraction
            stop = int(np.searchsorted(time, horizon, side="right"))
            prefix = {name: values[:stop] for name, values in series.items()}
            verdict = _single_horizon(time[:stop], prefix, transient, horizon, False)
            checks[f"{fraction:g}"] = verdict["drift_verdict"]
        if any(v != summary["drift_verdict"] for v in checks.values()):
            summary["drift_verdict"] = "borderline"
    return {"drift_verdict": summary.pop("drift_verdict"), "drift_verdict_checks": checks,
            **summary}  # fmt: skip


def _single_horizon(
    time: np.ndarray, series: dict[str, np.ndarray], transient: float, t_end: float,
    diverged: bool,
) -> dict[str, Any]:  # fmt: skip
    """:func:`drift_summary` at the one horizon ``t_end``, without the horizon checks."""
    start = min(float(transient), float(t_end))
    mids, envelopes = windowed_envelopes(time, series, start, float(t_end))
    # the last third of the judged span, but at least two windows
    last = mids >= t_end - (t_end - start) / 3.0
    if last.sum() < 2:
        last = np.zeros(mids.size, dtype=bool)
        last[-2:] = True
    rates, growing = {}, []
    for name in QUANTITIES:
        rate, growth = growth_rate(mids[last], envelopes[name][last], FLOORS[name])
        rates[name] = rate
        if rate > DRIFT_RATE and growth > MIN_GROWTH:
            growing.append(name)
    if diverged:
        verdict = "diverged"
    elif mids.size < 2 or any(math.isnan(r) for r in rates.values()):
        verdict = "undetermined"
    else:
        verdict = "drifting" if growing else "settled"
    return {
        "drift_verdict": verdict,
        "drift_growing": growing,
        "drift_window_s": window_length(t_end - start) if mids.size else None,
        **{f"drift_rate_{name}": rates[name] for name in QUANTITIES},
        "drift_envelopes": {"time": mids.tolist(),
                            **{name: envelopes[name].tolist() for name in QUANTITIES}},
    }  # fmt: skip


def verdicts_at(
    time: np.ndarray, series: dict[str, np.ndarray], transient: float, t_end: float,
    divergence_time: float | None, horizons: Sequence[float],
) -> dict[str, str]:  # fmt: skip
    """The drift verdict the run would have had, had it ended at each of ``horizons`` [s]:
    ``diverged`` from the divergence on, otherwise :func:`drift_summary`'s verdict on the
    samples up to the horizon. Horizons past a run that did not diverge are left out (it never
    got there). Keys are the horizons as ``f"{h:g}"``."""
    found: dict[str, str] = {}
    for horizon in sorted(set(float(h) for h in horizons)):
        if divergence_time is not None and divergence_time <= horizon:
            found[f"{horizon:g}"] = "diverged"
        elif horizon <= t_end + 1e-9:
            stop = int(np.searchsorted(time, horizon, side="right"))
            prefix = {name: values[:stop] for name, values in series.items()}
            verdict = drift_summary(time[:stop], prefix, transient, horizon, False)
            found[f"{horizon:g}"] = verdict["drift_verdict"]
    return found
