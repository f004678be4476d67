"""Summary metrics of a run (the keys of ``summary.json``, see docs/interfaces.md)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from robtrack.drift import joint_max_abs

# the schema owns every default, and does not depend on the metrics
from robtrack.scenario.simulation import DEFAULT_CHATTER_FREQUENCY
from robtrack.summation import least_squares_slope, sequential_sum

if TYPE_CHECKING:
    from robtrack.simulation import SimulationResult


# Per-joint metrics are (n,) arrays; they become lists only where JSON or CSV is written.


# The helpers take joint rows, (n, samples) C-ordered: numpy reduces a (samples, n) array along
# its first axis some 50 times slower than the transposed copy along its last.


def _rows(x: np.ndarray) -> np.ndarray:
    """(samples, n) → (n, samples), contiguous."""
    return np.ascontiguousarray(x.T)


def _rms(rows: np.ndarray) -> np.ndarray:
    if rows.shape[1] == 0:
        return np.full(rows.shape[0], np.nan)
    return np.sqrt(sequential_sum(rows * rows) / rows.shape[1])


def _max_abs(rows: np.ndarray) -> np.ndarray:
    if rows.shape[1] == 0:
        return np.full(rows.shape[0], np.nan)
    return np.abs(rows).max(axis=1)


def window_maxima(values: np.ndarray, width: int) -> np.ndarray:
    """``out[b] = max(values[b : b + width])`` for every window that fits (NaN ignored), in
    O(len) by the van Herk–Gil–Werman running maxima within blocks of ``width``."""
    count = values.size - width + 1
    if count < 1:
        return np.zeros(0)
    blocks = -(-values.size // width)
    padded = np.full(blocks * width, -np.inf)
    padded[: values.size] = values
    rows = padded.reshape(blocks, width)
    prefix = np.fmax.accumulate(rows, axis=1).ravel()
    suffix = np.fmax.accumulate(rows[:, ::-1], axis=1)[:, ::-1].ravel()
    # window [b, b + width) spans the tail of b's block and the head of the next one
    return np.fmax(suffix[:count], prefix[width - 1 : width - 1 + count])


def best_window(time: np.ndarray, error: np.ndarray, window: float) -> tuple[float, float]:
    """The best tracking a run achieved: min over t of max_j max over [t − window, t] |e_j(s)|
    [rad], and the t [s] where it occurs (NaN, NaN for a run shorter than the window)."""
    if time.size < 2 or time[-1] - time[0] < window:
        return float("nan"), float("nan")
    # recorded samples are uniform except a divergence's last one, which never is the best
    width = max(1, round(window / (time[1] - time[0])) + 1)
    worst = joint_max_abs(error)
    ends = window_maxima(worst, width)
    best = int(np.argmin(ends))
    return float(ends[best]), float(time[best + width - 1])


def _slope(time: np.ndarray, values: np.ndarray) -> float:
    if time.size < 2 or time[-1] == time[0]:
        return float("nan")
    return least_squares_slope(time - time[-1], values)


def _range(rows: np.ndarray) -> np.ndarray:
    if rows.shape[1] == 0:
        return np.full(rows.shape[0], np.nan)
    return rows.max(axis=1) - rows.min(axis=1)


def torque_variation_rate(time: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Per joint, the total variation of τ per second, Σ_k |τ_{k+1} − τ_k| / duration [N·m/s],
    over the given samples (NaN for fewer than two).

    A smooth torque of amplitude A at frequency f scores about 4 A f; a chattering one scores its
    switching amplitude times its switching rate. It is measured on the recorded samples, so it
    counts chattering up to the Nyquist frequency 1/(2 record_dt) and compares runs of one
    ``record_dt``.
    """
    if time.size < 2 or time[-1] == time[0]:
        return np.full(tau.shape[1], np.nan)
    return sequential_sum(np.abs(np.diff(_rows(tau), axis=1))) / (time[-1] - time[0])


def torque_high_frequency_share(time: np.ndarray, tau: np.ndarray, cutoff: float) -> np.ndarray:
    """Per joint, the share of τ's power (its variance) at frequencies above ``cutoff`` [Hz],
    from the periodogram of the given uniformly recorded samples (NaN for fewer than 8).

    The centred samples are padded with zeros to the next length that factors into small
    primes (``scipy.fft.next_fast_len``): the periodogram then samples the same spectrum on a
    grid at most a few per cent finer, its total is still the samples' energy (Parseval), and
    the FFT of a steady-state window such as case 1's 18,001 samples (47 × 383) costs 0.2 ms
    instead of 4 (Bluestein's algorithm for the large prime factor). The share differs from
    the unpadded one only by where the cutoff falls between bins.
    """
    if time.size < 8:
        return np.full(tau.shape[1], np.nan)
    from scipy import fft

    dt = (time[-1] - time[0]) / (time.size - 1)
    rows = _rows(tau)
    centred = rows - rows.mean(axis=1, keepdims=True)
    length = fft.next_fast_len(time.size, real=True)
    power = np.abs(fft.rfft(centred, n=length, axis=1)) ** 2
    # one-sided: every bin but DC and (for an even length) Nyquist stands for two
    power[:, 1 : (length + 1) // 2] *= 2.0
    frequencies = fft.rfftfreq(length, dt)
    total = power[:, 1:].sum(axis=1)
    high = power[:, frequencies > cutoff].sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0.0, high / total, 0.0)


def summarize(
    result: SimulationResult,
    final_window: float | None = None,
    transient: float | None = None,
    chatter_frequency: float | None = None,
    drift_horizons: Sequence[float] | None = None,
) -> dict[str, Any]:
    """The summary of a run: numbers, and (n,) arrays for the per-joint metrics.

    ``*_final`` metrics are over the recorded samples with t ≥ t_end − ``final_window`` [s] (the
    whole run if it is shorter); ``*_after_transient`` over t ≥ ``transient`` [s],
    ``*_transient`` over t < ``transient`` (the start-up from the initial error; ``rms_error``
    is the whole run's, both together); the share of
    torque power above ``chatter_frequency`` [Hz]. Each defaults to the run's scenario
    (``output.final_window``, ``output.transient``, ``output.chatter_frequency``), as
    ``robtrack run`` uses them; so do ``drift_horizons`` [s] (``output.drift_horizons``), the
    shorter horizons at which the run's drift verdict is also given
    (:func:`robtrack.drift.verdicts_at`). ``wall_time_s`` is the kernel's own time.
    """
    trace, steps, t_end, wall_time_s = result.trace, result.steps, result.t_end, result.wall_time_s
    if final_window is None or transient is None or chatter_frequency is None:
        output = trace.scenario.get("output", {})  # parses the trace's YAML: only when needed
        if final_window is None:
            final_window = output.get("final_window", 5.0)
        if transient is None:
            transient = output.get("transient", 2.0)
        if chatter_frequency is None:
            chatter_frequency = output.get("chatter_frequency", DEFAULT_CHATTER_FREQUENCY)
    # the recorded times increase: each window is a slice (a view), found by bisection
    time = trace.time
    final = slice(int(np.searchsorted(time, t_end - final_window - 1e-12)), None)
    late_start = int(np.searchsorted(time, transient))
    late = slice(late_start, None)
    # chattering is judged after the transient on the regular samples (a diverged run's last
    # sample is off the grid)
    steady = slice(late_start, time.size - 1 if trace.diverged and time.size else time.size)
    best_error, best_end = best_window(time, trace.e, final_window)
    dq_d = result.desired_velocity
    if dq_d is None:
        from robtrack.signals import evaluate_trajectory

        _, dq_d, _ = evaluate_trajectory(result.system.trajectory, time)
    error, tau = _rows(trace.e), _rows(trace.tau)
    velocity_error = _rows(trace.de_hat - (trace.dq - dq_d))
    # the window the *_final metrics really cover: a run shorter than the window (or one that
    # diverged early) covers only its own length
    covered = min(float(final_window), float(t_end - time[0])) if time.size else 0.0
    summary: dict[str, Any] = {
        "final_window_s": covered,
        "max_abs_error_final": _max_abs(error[:, final]),
        "rms_error": _rms(error),
        "rms_error_final": _rms(error[:, final]),
        "rms_error_transient": _rms(error[:, :late_start]),
        "peak_torque": _max_abs(tau),
        "rms_torque": _rms(tau),
        "torque_range": _range(tau),
        "transient_s": float(transient),
        "torque_range_after_transient": _range(tau[:, late]),
        "chatter_frequency_hz": float(chatter_frequency),
        "torque_variation_rate": torque_variation_rate(time[steady], trace.tau[steady]),
        "torque_high_frequency_share": torque_high_frequency_share(
            time[steady], trace.tau[steady], chatter_frequency
        ),
        "velocity_estimate_error_rms": _rms(velocity_error[:, late]),
        "best_window_error": best_error,
        "best_window_end": best_end,
        "final_estimate": float(trace.estimate[-1]) if trace.estimate.size else float("nan"),
        "estimate_slope_final": _slope(time[final], trace.estimate[final]),
        "switches": int(trace.switch_times.size),
        "diverged": bool(trace.diverged),
        "divergence_reason": trace.divergence_reason or None,
        "divergence_time": trace.divergence_time if trace.diverged else None,
        "divergence_detail": trace.divergence_detail or None,
        "t_end": float(t_end),
        "steps": int(steps),
        "wall_time_s": float(wall_time_s),
        # first-class time to divergence, censored at the horizon when the run did not diverge
        "time_to_divergence": float(trace.divergence_time if trace.diverged else t_end),
        "divergence_censored": not bool(trace.diverged),
    }
    from robtrack.drift import drift_summary, verdicts_at

    series = {"error": trace.e, "torque": trace.tau, "estimate": trace.estimate,
              "velocity_error": velocity_error.T}  # fmt: skip
    summary.update(drift_summary(time, series, transient, float(t_end), bool(trace.diverged)))
    if drift_horizons is None:
        drift_horizons = trace.scenario.get("output", {}).get("drift_horizons") or ()
    divergence = float(trace.divergence_time) if trace.diverged else None
    summary["drift_verdict_at"] = verdicts_at(time, series, transient, float(t_end), divergence,
                                              drift_horizons)  # fmt: skip
    return summary
