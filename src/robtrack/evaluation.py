"""Batch evaluation: many runs and their summaries in one compiled call, no trace in Python.

:func:`evaluate_runs` takes scenarios (a sweep's or a tuning study's runs), builds and packs
each, and hands every run of one kernel variant to the generated C's ``rt_run_batch``
(``csrc/summary.c``): it integrates each run into recording buffers the runs share and writes
the run's summary into one float64 row (:mod:`robtrack.compiled.summary_layout`) as
:func:`robtrack.metrics.summarize` states it: the same samples, windows, sums in the same order
(:mod:`robtrack.summation`), drift envelopes, verdicts and horizon checks, and the error curve a
sweep's curve.npy holds. Only the chattering periodogram is computed after the call, by one FFT
over every run of the call with the same window (numpy's, as a single run's). Python turns each
row into summary.json's dict: it equals the per-run path's bit for bit (tests/test_evaluation.py
checks every shipped config, drift verdicts, divergence, sensing, sampling and the laws'
estimates), apart from when and where it ran and its kernel time.

A run whose variant has no generated C (``ROBTRACK_KERNEL=numba``, a construct the translator
refuses) runs one by one with its trace (:func:`robtrack.experiment.simulate_summarized`), so
every scenario gets its summary.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from robtrack.compiled.summary_layout import (
    MAX_HORIZONS,
    SETTINGS_WIDTH,
    VERDICTS,
    columns,
    width,
)
from robtrack.drift import (
    DRIFT_RATE,
    FLOORS,
    HORIZON_CHECKS,
    MAX_WINDOWS,
    MIN_GROWTH,
    MIN_WINDOW_S,
    QUANTITIES,
)

if TYPE_CHECKING:
    from robtrack.scenario import Scenario

#: the recording buffers of one compiled call stay under this many bytes (more runs: more calls)
CALL_BYTES = 64 * 2**20

_DRIFT_CONSTANTS = np.array(
    [DRIFT_RATE, MIN_GROWTH, MIN_WINDOW_S, MAX_WINDOWS, *(FLOORS[q] for q in QUANTITIES),
     *HORIZON_CHECKS], dtype=float,
)  # fmt: skip

_I64 = ctypes.POINTER(ctypes.c_int64)
_F64 = ctypes.POINTER(ctypes.c_double)
_ARGTYPES = (
    ctypes.c_int64, _F64, _F64, _I64, _I64, _I64, _I64, _I64, _I64, _I64, _I64, _F64, _I64,
    _F64, _I64, _F64, _F64, _F64, ctypes.c_int64, _F64, _F64, _F64, _F64, _F64, _F64, _F64,
    _I64, _F64, _F64, _I64, ctypes.c_int64, _F64,
)  # fmt: skip


@dataclass
class _Prepared:
    """One run, packed for the kernel."""

    index: int
    scenario: Scenario
    system: Any
    variant: tuple[int, ...]
    lay: np.ndarray
    par: np.ndarray
    w: np.ndarray
    horizons: list[float]


@dataclass
class Evaluated:
    """One run of a batch evaluation: summary.json's content and, when asked, its error curve
    (t [s], ‖e‖ [rad]) as the sweep's curve.npy holds it."""

    summary: dict[str, Any]
    curve: np.ndarray | None = None


def error_curve(time: np.ndarray, error: np.ndarray, stride: int) -> np.ndarray:
    """(t, ‖e(t)‖) at every ``stride``-th recorded sample, as a (k, 2) array."""
    return np.column_stack([time[::stride], np.linalg.norm(error[::stride], axis=1)])


def curve_stride(scenario: Scenario, curve_dt: float) -> int:
    """The recorded samples between two points of a ``curve_dt`` [s] curve."""
    return max(1, round(curve_dt / scenario.simulation.record_dt))


def summarize_runs(scenarios: Sequence[Scenario], **options: Any) -> list[dict[str, Any]]:
    """summary.json's content for each scenario (:func:`evaluate_runs`, without curves)."""
    return [found.summary for found in evaluate_runs(scenarios, **options)]


def evaluate_runs(
    scenarios: Sequence[Scenario],
    systems: Sequence[Any] | None = None,
    overrides: Sequence[Sequence[str]] | None = None,
    command: Sequence[str] | None = None,
    extras: Sequence[dict[str, Any] | None] | None = None,
    scenario_yamls: Sequence[str] | None = None,
    curve_dt: float | None = None,
) -> list[Evaluated]:
    """Each scenario's run by batch evaluation: summary.json's content as
    :func:`robtrack.experiment.simulate_summarized` gives it, and with ``curve_dt`` [s] its
    error curve. ``systems[i]`` is ``build_system(scenarios[i])`` when the caller has it
    (otherwise built here: an :class:`robtrack.errors.InputError` is raised before anything
    runs); ``overrides[i]`` and ``command`` go into run i's provenance, ``extras[i]`` keys into
    its summary; ``scenario_yamls[i]`` is the text of its scenario.yaml, which
    ``scenario_sha256`` names (None when no scenario.yaml is written)."""
    from robtrack.compiled import c_kernel
    from robtrack.simulation import build_system, kernel_variant

    count = len(scenarios)
    systems = list(systems) if systems is not None else [build_system(s) for s in scenarios]
    overrides = overrides if overrides is not None else [()] * count
    extras = extras if extras is not None else [None] * count
    yamls = scenario_yamls if scenario_yamls is not None else [""] * count
    found: list[Evaluated | None] = [None] * count
    groups: dict[tuple[int, ...], list[_Prepared]] = {}
    for i, (scenario, system) in enumerate(zip(scenarios, systems, strict=True)):
        variant = kernel_variant(system)
        prepared = _prepare(i, scenario, system, variant)
        if prepared is None or c_kernel.load(variant) is None:
            found[i] = _one_by_one(scenario, system, overrides[i], command, extras[i], yamls[i],
                                   curve_dt)  # fmt: skip
            continue
        groups.setdefault(variant, []).append(prepared)
    for variant, runs in groups.items():
        compiled = c_kernel.load(variant)
        for chunk in _chunks(runs):
            strides = [0 if curve_dt is None else curve_stride(run.scenario, curve_dt)
                       for run in chunk]  # fmt: skip
            rows, torques, curves = _run_chunk(compiled, chunk, strides)
            shares = _high_frequency_shares(chunk, rows, torques)
            col = columns(chunk[0].scenario.robot.joints)
            for k, run in enumerate(chunk):
                i = run.index
                summary = _summary(run, rows[k], shares[k], overrides[i], command, extras[i],
                                   yamls[i])  # fmt: skip
                curve = None
                if strides[k]:
                    records = int(rows[k, col["records"]][0])
                    curve = curves[k, : -(-records // strides[k])].copy()
                found[i] = Evaluated(summary, curve)
    return found  # type: ignore[return-value]


def _one_by_one(scenario: Scenario, system: Any, overrides: Sequence[str],
                command: Sequence[str] | None, extra: dict[str, Any] | None, scenario_yaml: str,
                curve_dt: float | None) -> Evaluated:  # fmt: skip
    """A run the batch cannot take, simulated with its trace and summarised in Python."""
    from robtrack.experiment import simulate_summarized

    result, summary = simulate_summarized(scenario, system, overrides, command, extra,
                                          scenario_yaml=bool(scenario_yaml))  # fmt: skip
    curve = None
    if curve_dt is not None:
        curve = error_curve(result.trace.time, result.trace.e, curve_stride(scenario, curve_dt))
    return Evaluated(summary, curve)


def _prepare(index: int, scenario: Scenario, system: Any,
             variant: tuple[int, ...]) -> _Prepared | None:  # fmt: skip
    """The run packed, or None when a row cannot hold its summary."""
    from robtrack.compiled.packing import pack
    from robtrack.compiled.state_layout import state_slices

    n = scenario.robot.joints
    horizons = sorted(set(float(h) for h in scenario.output.drift_horizons or ()))
    if len(horizons) > MAX_HORIZONS:  # pragma: no cover - the schema allows no more
        return None
    part = state_slices(n, system.plant.n_theta, scenario.observer.type,
                        scenario.controller.type)  # fmt: skip
    if part["e_hat"].start != 2 * n or part["de_hat"].start != 3 * n:  # pragma: no cover
        return None  # csrc/summary.c reads the velocity estimate right after q, q̇ and ê
    lay, par, w = pack(
        system.plant, system.trajectory, system.disturbance, system.observer, system.controller,
        system.x0.size, system.sensing,
    )  # fmt: skip
    return _Prepared(index, scenario, system, variant, lay, par, w, horizons)


def _records(run: _Prepared) -> int:
    sim = run.scenario.simulation
    return int(sim.n_steps) // int(sim.stride) + 2


def _chunks(runs: list[_Prepared]) -> list[list[_Prepared]]:
    """Consecutive runs whose torque records (kept per run for the periodogram) fit
    :data:`CALL_BYTES`."""
    chunks: list[list[_Prepared]] = []
    size = 0
    for run in runs:
        cost = _records(run) * run.scenario.robot.joints * 8
        if chunks and size + cost <= CALL_BYTES:
            chunks[-1].append(run)
            size += cost
        else:
            chunks.append([run])
            size = cost
    return chunks


def _concat(arrays: list[np.ndarray], dtype: Any) -> tuple[np.ndarray, np.ndarray]:
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([a.size for a in arrays])
    joined = (
        np.concatenate([np.asarray(a, dtype=dtype).ravel() for a in arrays])
        if arrays
        else np.zeros(0, dtype=dtype)
    )
    return np.ascontiguousarray(joined, dtype=dtype), offsets


def _run_chunk(compiled: Any, chunk: list[_Prepared],
               curve_every: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """One compiled call over the chunk's runs: their summary rows, (runs, width), their torque
    records, (runs, samples, n), and their curves, every ``curve_every[r]``-th sample (0: none),
    (runs, points, 2)."""
    from robtrack.simulation import divergence_bounds

    function = compiled.library.rt_run_batch
    function.argtypes = _ARGTYPES
    function.restype = ctypes.c_int64
    runs = len(chunk)
    n = chunk[0].scenario.robot.joints
    dim = chunk[0].system.x0.size
    n_rec = max(_records(run) for run in chunk)
    sims = [run.scenario.simulation for run in chunk]
    x0s = np.ascontiguousarray(np.concatenate([run.system.x0 for run in chunk]), dtype=float)
    dts = np.array([sim.dt for sim in sims], dtype=float)
    n_steps = np.array([sim.n_steps for sim in sims], dtype=np.int64)
    strides = np.array([sim.stride for sim in sims], dtype=np.int64)
    switching = [run.system.switching for run in chunk]
    initial = np.array([sw.initial_load for sw in switching], dtype=np.int64)
    switch_steps, switch_offsets = _concat([sw.switch_steps for sw in switching], np.int64)
    switch_loads, _ = _concat([sw.switch_loads for sw in switching], np.int64)
    lays, lay_offsets = _concat([run.lay for run in chunk], np.int64)
    pars, par_offsets = _concat([run.par for run in chunk], np.float64)
    ws, w_offsets = _concat([run.w for run in chunk], np.float64)
    bounds = np.ascontiguousarray(
        np.concatenate([divergence_bounds(run.scenario) for run in chunk]), dtype=float
    )
    settings = np.zeros((runs, SETTINGS_WIDTH))
    for k, run in enumerate(chunk):
        output = run.scenario.output
        settings[k, :3] = (output.final_window, output.transient, len(run.horizons))
        settings[k, 3 : 3 + len(run.horizons)] = run.horizons
    increment = np.empty(dim)
    times = np.empty(n_rec)
    states = np.empty((n_rec, dim))
    desired = np.empty((n_rec, n))
    velocities = np.empty((n_rec, n))
    torques = np.empty((runs, n_rec, n))
    disturbances = np.empty((n_rec, n))
    loads = np.empty(n_rec, dtype=np.int64)
    worst = np.empty(6 * n_rec)
    rows = np.empty((runs, width(n)))
    curve_strides = np.array(curve_every, dtype=np.int64)
    curve_rows = max([-(-n_rec // k) for k in curve_every if k] or [0])
    curves = np.empty((runs, curve_rows, 2))
    f, i = _F64, _I64

    def p(array: np.ndarray, kind: Any) -> Any:
        return array.ctypes.data_as(kind)

    function(
        runs, p(x0s, f), p(dts, f), p(n_steps, i), p(strides, i), p(initial, i),
        p(switch_steps, i), p(switch_loads, i), p(switch_offsets, i), p(lays, i),
        p(lay_offsets, i), p(pars, f), p(par_offsets, i), p(ws, f), p(w_offsets, i),
        p(bounds, f), p(settings, f), p(_DRIFT_CONSTANTS, f), n_rec, p(increment, f),
        p(times, f), p(states, f), p(desired, f), p(velocities, f), p(torques, f),
        p(disturbances, f), p(loads, i), p(worst, f), p(rows, f), p(curve_strides, i),
        curve_rows, p(curves, f),
    )  # fmt: skip
    return rows, torques, curves


def _high_frequency_shares(chunk: list[_Prepared], rows: np.ndarray,
                           torques: np.ndarray) -> list[np.ndarray]:  # fmt: skip
    """:func:`robtrack.metrics.torque_high_frequency_share` of every run of the chunk, one FFT
    per group of runs with the same steady-state window (bit-equal to the single-run
    statement: the same centring, padding and sums along the last axis)."""
    from scipy import fft

    n = chunk[0].scenario.robot.joints
    col = columns(n)
    shares: list[np.ndarray] = [np.full(n, np.nan) for _ in chunk]
    groups: dict[tuple[int, int, float, float, float], list[int]] = {}
    for k, run in enumerate(chunk):
        start, stop = int(rows[k, col["steady_start"]][0]), int(rows[k, col["steady_stop"]][0])
        size = stop - start
        if size < 8:
            continue
        first, last = (float(v) for v in rows[k, col["steady_span"]])
        cutoff = float(run.scenario.output.chatter_frequency)
        groups.setdefault((start, stop, first, last, cutoff), []).append(k)
    for (start, stop, first, last, cutoff), members in groups.items():
        size = stop - start
        dt = (last - first) / (size - 1)
        # (runs, n, samples), each joint's samples contiguous as metrics._rows makes them
        block = np.ascontiguousarray(torques[members, start:stop, :].transpose(0, 2, 1))
        centred = block - block.mean(axis=2, keepdims=True)
        length = fft.next_fast_len(size, real=True)
        power = np.abs(fft.rfft(centred, n=length, axis=2)) ** 2
        power[:, :, 1 : (length + 1) // 2] *= 2.0
        frequencies = fft.rfftfreq(length, dt)
        total = power[:, :, 1:].sum(axis=2)
        high = power[:, :, frequencies > cutoff].sum(axis=2)
        with np.errstate(invalid="ignore", divide="ignore"):
            found = np.where(total > 0.0, high / total, 0.0)
        for g, k in enumerate(members):
            shares[k] = found[g]
    return shares


def _verdict(code: float) -> str:
    return VERDICTS[int(code)]


def _number(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def _summary(run: _Prepared, row: np.ndarray, share: np.ndarray, overrides: Sequence[str],
             command: Sequence[str] | None, extra: dict[str, Any] | None,
             scenario_yaml: str) -> dict[str, Any]:  # fmt: skip
    """A row as summary.json's dict, in :func:`robtrack.metrics.summarize`'s key order, plus
    :func:`robtrack.experiment.run_description`'s keys."""
    from robtrack.compiled import c_kernel
    from robtrack.compiled.kernel import DIVERGENCE_REASONS
    from robtrack.experiment import KERNEL_KEYS, run_description
    from robtrack.lmi.for_scenario import run_notes
    from robtrack.provenance import run_provenance
    from robtrack.simulation import _model_code, describe_divergence, non_realizable_labels

    scenario, system = run.scenario, run.system
    output = scenario.output
    n = scenario.robot.joints
    col = columns(n)

    def vector(name: str) -> np.ndarray:
        return row[col[name]].copy()

    def scalar(name: str) -> float:
        return float(row[col[name]][0])

    steps = int(scalar("steps"))
    t_end = steps * scenario.simulation.dt
    reason = int(scalar("reason"))
    diverged = reason != 0
    summary: dict[str, Any] = {
        "final_window_s": scalar("final_window_s"),
        "max_abs_error_final": vector("max_abs_error_final"),
        "rms_error": vector("rms_error"),
        "rms_error_final": vector("rms_error_final"),
        "rms_error_transient": vector("rms_error_transient"),
        "peak_torque": vector("peak_torque"),
        "rms_torque": vector("rms_torque"),
        "torque_range": vector("torque_range"),
        "transient_s": float(output.transient),
        "torque_range_after_transient": vector("torque_range_after_transient"),
        "chatter_frequency_hz": float(output.chatter_frequency),
        "torque_variation_rate": vector("torque_variation_rate"),
        "torque_high_frequency_share": share,
        "velocity_estimate_error_rms": vector("velocity_estimate_error_rms"),
        "best_window_error": scalar("best_window_error"),
        "best_window_end": scalar("best_window_end"),
        "final_estimate": scalar("final_estimate"),
        "estimate_slope_final": scalar("estimate_slope_final"),
        "switches": int(scalar("switches")),
        "diverged": diverged,
        "divergence_reason": DIVERGENCE_REASONS[reason] if diverged else None,
        "divergence_time": float(t_end) if diverged else None,
        "divergence_detail": None,
        "t_end": float(t_end),
        "steps": steps,
        "wall_time_s": scalar("wall_time_s"),
        "time_to_divergence": float(t_end),
        "divergence_censored": not diverged,
    }
    if diverged:
        last = _LastSample(vector("last_q")[None, :], vector("last_e")[None, :],
                           vector("last_tau")[None, :],
                           np.array([scalar("last_estimate")]))  # fmt: skip
        summary["divergence_detail"] = describe_divergence(
            summary["divergence_reason"],
            last,
            scenario,
            float(t_end),  # type: ignore[arg-type]
        )
    verdict = _verdict(scalar("drift_verdict"))
    checks = {f"{fraction:g}": _verdict(code)
              for fraction, code in zip(HORIZON_CHECKS, row[col["drift_checks"]], strict=True)
              if code >= 0}  # fmt: skip
    windows = int(scalar("drift_windows"))
    rates = row[col["drift_rates"]]
    growing = row[col["drift_growing"]]
    envelopes = row[col["drift_envelopes"]].reshape(len(QUANTITIES), MAX_WINDOWS)[:, :windows]
    summary.update({
        "drift_verdict": verdict,
        "drift_verdict_checks": checks,
        "drift_growing": [name for name, flag in zip(QUANTITIES, growing, strict=True) if flag],
        "drift_window_s": _number(scalar("drift_window_s")),
        **{f"drift_rate_{name}": float(rates[q]) for q, name in enumerate(QUANTITIES)},
        "drift_envelopes": {"time": row[col["drift_mids"]][:windows].tolist(),
                            **{name: envelopes[q].tolist() for q, name in enumerate(QUANTITIES)}},
    })  # fmt: skip
    at = row[col["verdict_at"]]
    summary["drift_verdict_at"] = {f"{h:g}": _verdict(at[k]) for k, h in enumerate(run.horizons)
                                   if at[k] >= 0}  # fmt: skip
    chain = system.plant.chain
    kernel = c_kernel.provenance(run.variant)
    provenance = run_provenance(overrides, command, _model_code(system.plant),
                                {k: kernel[k] for k in KERNEL_KEYS if k in kernel})  # fmt: skip
    summary.update(run_description(
        scenario, n, None if chain is None else [joint.name for joint in chain.joints],
        None if chain is None else [joint.kind for joint in chain.joints],
        non_realizable_labels(scenario), run_notes(scenario, system.p_check), system.P,
        diverged, scenario_yaml, provenance,
    ))  # fmt: skip
    summary.update(extra or {})
    return summary


@dataclass
class _LastSample:
    """A run's last sample, as :func:`robtrack.simulation.describe_divergence` reads a trace."""

    q: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    estimate: np.ndarray
