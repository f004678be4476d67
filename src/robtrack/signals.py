"""Time signals of a scenario: desired trajectory, disturbance torque, switching signal.

Trajectories and disturbances are packed into small arrays (see :class:`Trajectory`,
:class:`Disturbance`) that the compiled kernel evaluates with analytic derivatives; the switching
signal is drawn here, in Python, once per run, from the scenario's seed, and handed to the kernel
as the grid steps where the active load changes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

#: disturbance term kinds (column 0 of Disturbance.terms)
SMOOTH_TERM = 0  # offset + amplitude · exp(−decay t) · sin(frequency t + phase)
SQUARE_TERM = 1  # offset + amplitude · sgn(sin(frequency t + phase))


class Trajectory(NamedTuple):
    """q_d,j(t) = offset_j + Σ_k amplitude_jk sin(frequency_jk t + phase_jk) [rad].

    Frequencies in [rad/s], phases in [rad].
    """

    offset: np.ndarray  # (n,)
    amplitude: np.ndarray  # (n, K)
    frequency: np.ndarray  # (n, K)
    phase: np.ndarray  # (n, K)


class Disturbance(NamedTuple):
    """ω(t) [N·m]: a sum of terms, each applied to the joints where ``mask`` is 1."""

    terms: np.ndarray  # (T, 6): kind, offset, amplitude, decay, frequency, phase
    mask: np.ndarray  # (T, n)


@nb.njit(cache=True)
def desired(traj, t, qd, dqd, ddqd):
    """Evaluate q_d, q̇_d, q̈_d at time t [s] into the given (n,) arrays."""
    n = traj.offset.shape[0]
    for j in range(n):
        p = traj.offset[j]
        v = 0.0
        a = 0.0
        for k in range(traj.amplitude.shape[1]):
            amp = traj.amplitude[j, k]
            w = traj.frequency[j, k]
            arg = w * t + traj.phase[j, k]
            s = math.sin(arg)
            p += amp * s
            v += amp * w * math.cos(arg)
            a -= amp * w * w * s
        qd[j] = p
        dqd[j] = v
        ddqd[j] = a


@nb.njit(cache=True)
def disturbance(dist, t, out):
    """Evaluate ω(t) [N·m] into ``out`` (n,)."""
    out[:] = 0.0
    for k in range(dist.terms.shape[0]):
        kind = dist.terms[k, 0]
        offset = dist.terms[k, 1]
        amp = dist.terms[k, 2]
        decay = dist.terms[k, 3]
        s = math.sin(dist.terms[k, 4] * t + dist.terms[k, 5])
        if kind == SQUARE_TERM:
            value = offset + amp * (1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0))
        else:
            value = offset + amp * math.exp(-decay * t) * s
        for j in range(out.shape[0]):
            out[j] += dist.mask[k, j] * value


def evaluate_trajectory(
    traj: Trajectory, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_d, q̇_d, q̈_d at each time, as (len(times), n) arrays (for Python callers and plots)."""
    n = traj.offset.shape[0]
    out = [np.empty((len(times), n)) for _ in range(3)]
    buf = [np.empty(n) for _ in range(3)]
    for i, t in enumerate(np.asarray(times, dtype=float)):
        desired(traj, float(t), *buf)
        for o, b in zip(out, buf, strict=True):
            o[i] = b
    return out[0], out[1], out[2]


def evaluate_disturbance(dist: Disturbance, times: np.ndarray, n: int) -> np.ndarray:
    """ω at each time, as a (len(times), n) array."""
    out = np.empty((len(times), n))
    buf = np.empty(n)
    for i, t in enumerate(np.asarray(times, dtype=float)):
        disturbance(dist, float(t), buf)
        out[i] = buf
    return out


class SwitchingSignal(NamedTuple):
    """σ(t) on the integration grid: right-continuous, piecewise constant, 1-based loads."""

    initial_load: int
    switch_steps: np.ndarray  # (K,) int64, grid steps k where σ changes (at t = k·dt)
    switch_loads: np.ndarray  # (K,) int64, the load active from that step on (1-based)

    def switching_times(self, dt: float) -> np.ndarray:
        """The switch instants [s]."""
        return self.switch_steps.astype(float) * dt

    def load_at(self, times: np.ndarray, dt: float) -> np.ndarray:
        """σ at the given times [s] (1-based)."""
        steps = np.floor(np.asarray(times, dtype=float) / dt + 1e-9).astype(np.int64)
        idx = np.searchsorted(self.switch_steps, steps, side="right")
        loads = np.concatenate([[self.initial_load], self.switch_loads])
        return loads[idx]


def snap_schedule(
    times: np.ndarray, loads: np.ndarray, initial_load: int, dt: float, n_steps: int
) -> SwitchingSignal:
    """Snap switch instants [s] to the grid, dropping those past the horizon or changing nothing.

    Two instants that land on the same step keep the later load. Step 0 may switch (σ(0) is then
    that load).
    """
    last_load_at_step: dict[int, int] = {}
    for step, load in zip(
        np.rint(np.asarray(times, dtype=float) / dt).astype(np.int64), loads, strict=True
    ):
        if 0 <= step <= n_steps:
            last_load_at_step[int(step)] = int(load)
    kept_steps: list[int] = []
    kept_loads: list[int] = []
    current = int(initial_load)
    for step in sorted(last_load_at_step):
        load = last_load_at_step[step]
        if load == current:
            continue
        if step == 0:
            initial_load = load
        else:
            kept_steps.append(step)
            kept_loads.append(load)
        current = load
    return SwitchingSignal(
        int(initial_load),
        np.array(kept_steps, dtype=np.int64),
        np.array(kept_loads, dtype=np.int64),
    )


def random_switching(
    n_loads: int,
    mean_dwell: float,
    t_final: float,
    seed: int,
    order: str = "alternate",
    initial_load: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Switch instants [s] and loads for i.i.d. exponential dwell times with the given mean [s].

    ``order='alternate'`` cycles 1 → 2 → … → N → 1; ``'uniform'`` draws the next load uniformly
    among the other loads. Every draw comes from ``numpy.random.default_rng(seed)``.
    """
    rng = np.random.default_rng(seed)
    times: list[float] = []
    loads: list[int] = []
    t = 0.0
    current = initial_load
    while True:
        t += float(rng.exponential(mean_dwell))
        if t > t_final:
            break
        if order == "alternate":
            current = current % n_loads + 1
        else:
            others = [k for k in range(1, n_loads + 1) if k != current]
            current = int(others[rng.integers(len(others))])
        times.append(t)
        loads.append(current)
    return np.array(times, dtype=float), np.array(loads, dtype=np.int64)
