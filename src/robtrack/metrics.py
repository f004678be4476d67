"""Summary metrics of a run (the keys of ``summary.json``, see docs/interfaces.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from robtrack.simulation import SimulationResult


def _rms(x: np.ndarray) -> list[float]:
    if x.shape[0] == 0:
        return [float("nan")] * x.shape[1]
    return np.sqrt(np.mean(x**2, axis=0)).tolist()


def _max_abs(x: np.ndarray) -> list[float]:
    if x.shape[0] == 0:
        return [float("nan")] * x.shape[1]
    return np.max(np.abs(x), axis=0).tolist()


def summarize(result: SimulationResult, final_window: float = 5.0) -> dict[str, Any]:
    """The summary of a run.

    ``*_final`` metrics are over the recorded samples with t ≥ t_end − ``final_window`` [s] (the
    whole run if it is shorter). ``wall_time_s`` is the kernel's own time.
    """
    trace, steps, t_end, wall_time_s = result.trace, result.steps, result.t_end, result.wall_time_s
    final = trace.time >= t_end - final_window - 1e-12
    summary: dict[str, Any] = {
        "final_window_s": float(final_window),
        "max_abs_error_final": _max_abs(trace.e[final]),
        "rms_error": _rms(trace.e),
        "rms_error_final": _rms(trace.e[final]),
        "peak_torque": _max_abs(trace.tau),
        "rms_torque": _rms(trace.tau),
        "torque_range": (
            (trace.tau.max(axis=0) - trace.tau.min(axis=0)).tolist()
            if trace.tau.shape[0]
            else [float("nan")] * trace.tau.shape[1]
        ),
        "final_estimate": float(trace.estimate[-1]) if trace.estimate.size else float("nan"),
        "switches": int(trace.switch_times.size),
        "diverged": bool(trace.diverged),
        "divergence_reason": trace.divergence_reason or None,
        "divergence_time": trace.divergence_time if trace.diverged else None,
        "divergence_detail": trace.divergence_detail or None,
        "t_end": float(t_end),
        "steps": int(steps),
        "wall_time_s": float(wall_time_s),
    }
    return summary
