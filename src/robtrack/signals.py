"""Time signals of a scenario: desired trajectory, disturbance torque, switching signal.

Trajectories and disturbances are packed into small arrays (see :class:`TrajectoryArrays`,
:class:`DisturbanceArrays`) that the compiled kernel evaluates with analytic derivatives; the
switching signal is drawn here, in Python, once per run, from the scenario's seed, and handed to
the kernel as the grid steps where the active load changes.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from robtrack.compiled._jit import jit
from robtrack.signal_kinds import (  # noqa: F401  (the kinds are part of this module's API)
    DISTURBANCE_COLUMNS,
    DISTURBANCE_KINDS,
    ROW_SIZE,
    SMOOTH_TERM,
    SQUARE_TERM,
    TRAJECTORY_KINDS,
    DisturbanceKind,
    TrajectoryKind,
    disturbance_row,
    trajectory_row,
)


class TrajectoryArrays(NamedTuple):
    """q_d,j(t) = offset_j + Σ_k amplitude_jk sin(frequency_jk t + phase_jk) r_jk(t) [rad].

    Frequencies in [rad/s], phases in [rad]; the onset r_jk(t) = 1 − exp(−onset_rate_jk
    t^onset_power_jk), or 1 where the rate is 0 (a plain sine).
    """

    offset: np.ndarray  # (n,)
    amplitude: np.ndarray  # (n, K)
    frequency: np.ndarray  # (n, K)
    phase: np.ndarray  # (n, K)
    onset_rate: np.ndarray  # (n, K)
    onset_power: np.ndarray  # (n, K)

    def initial(self) -> tuple[np.ndarray, np.ndarray]:
        """q_d(0) [rad] and q̇_d(0) [rad/s]: a ramped term starts at rest (r(0) = r'(0) = 0 for
        an onset power k ≥ 2)."""
        plain = self.onset_rate == 0.0
        qd0 = self.offset + (self.amplitude * np.sin(self.phase) * plain).sum(axis=1)
        dqd0 = (self.amplitude * self.frequency * np.cos(self.phase) * plain).sum(axis=1)
        return qd0, dqd0


class DisturbanceArrays(NamedTuple):
    """ω(t) [N·m]: a sum of terms, each applied to the joints where ``mask`` is 1."""

    terms: np.ndarray  # (T, ROW_SIZE): the columns of DISTURBANCE_COLUMNS
    mask: np.ndarray  # (T, n)


@jit
def desired_into(n, n_terms, par, offset, amplitude, frequency, phase, onset_rate, onset_power, t,
                 w, qd, dqd, ddqd):  # fmt: skip
    """q_d, q̇_d, q̈_d at time t [s] into w[qd], w[dqd], w[ddqd] (n each).

    ``offset`` … ``onset_power`` are offsets into ``par`` of a :class:`TrajectoryArrays`'s
    fields (the per-term ones row-major, n × ``n_terms``). A ramped term a sin(ω t + φ) r(t),
    r = 1 − exp(−c t^k), takes the product rule: (a s r)' = a (ω cos r + s r'), (a s r)'' =
    a (−ω² s r + 2 ω cos r' + s r''), with r' = c k t^(k−1) E and r'' = c k E ((k − 1) t^(k−2) −
    c k t^(2k−2)), E = exp(−c t^k).
    """
    for j in range(n):
        pos = par[offset + j]
        vel = 0.0
        acc = 0.0
        for k in range(n_terms):
            i = j * n_terms + k
            amp = par[amplitude + i]
            omega = par[frequency + i]
            arg = omega * t + par[phase + i]
            s = math.sin(arg)
            rate = par[onset_rate + i]
            if rate == 0.0:
                pos += amp * s
                vel += amp * omega * math.cos(arg)
                acc -= amp * omega * omega * s
            else:
                power = par[onset_power + i]
                c = math.cos(arg)
                decay = math.exp(-rate * math.pow(t, power))
                ramp = 1.0 - decay
                d_ramp = rate * power * math.pow(t, power - 1.0) * decay
                curvature = (power - 1.0) * math.pow(t, power - 2.0)
                curvature -= rate * power * math.pow(t, 2.0 * power - 2.0)
                dd_ramp = rate * power * decay * curvature
                pos += amp * s * ramp
                vel += amp * (omega * c * ramp + s * d_ramp)
                acc += amp * (-omega * omega * s * ramp + 2.0 * omega * c * d_ramp + s * dd_ramp)
        w[qd + j] = pos
        w[dqd + j] = vel
        w[ddqd + j] = acc


@jit
def disturbance_into(n, n_terms, par, terms, mask, t, w, out):
    """ω(t) [N·m] into w[out : out + n]; ``terms`` (T × ROW_SIZE) and ``mask`` (T × n) are
    offsets in par."""
    for j in range(n):
        w[out + j] = 0.0
    for k in range(n_terms):
        row = terms + ROW_SIZE * k
        kind = par[row]
        s = math.sin(par[row + 4] * t + par[row + 5])
        if kind == SQUARE_TERM:
            value = par[row + 1] + par[row + 2] * (1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0))
        else:
            value = par[row + 1] + par[row + 2] * math.exp(-par[row + 3] * t) * s
        for j in range(n):
            w[out + j] += par[mask + k * n + j] * value


@jit
def _trajectory_table(n, n_terms, par, times, out):
    w = np.empty(3 * n)
    for i in range(times.size):
        block = n * n_terms
        desired_into(n, n_terms, par, 0, n, n + block, n + 2 * block, n + 3 * block,
                     n + 4 * block, times[i], w, 0, n, 2 * n)  # fmt: skip
        for k in range(3 * n):
            out[i, k] = w[k]


def evaluate_trajectory(
    traj: TrajectoryArrays, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_d, q̇_d, q̈_d at each time, as (len(times), n) arrays, by the kernel's own code."""
    n, n_terms = traj.amplitude.shape
    par = np.concatenate([np.ravel(a) for a in traj]).astype(float)
    times = np.ascontiguousarray(times, dtype=float)
    out = np.empty((times.size, 3 * n))
    _trajectory_table(n, n_terms, par, times, out)
    out = out.reshape(times.size, 3, n)
    return out[:, 0], out[:, 1], out[:, 2]


def evaluate_disturbance(dist: DisturbanceArrays, times: np.ndarray, n: int) -> np.ndarray:
    """ω at each time, as a (len(times), n) array, by the kernel's own code."""
    par = np.concatenate([dist.terms.ravel(), dist.mask.ravel()]).astype(float)
    n_terms = dist.terms.shape[0]
    out = np.empty((len(times), n))
    w = np.empty(n)
    for i, t in enumerate(np.asarray(times, dtype=float)):
        disturbance_into(n, n_terms, par, 0, ROW_SIZE * n_terms, float(t), w, 0)
        out[i] = w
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


def build_trajectory(scenario: Any) -> TrajectoryArrays:
    """q_d's terms packed for the kernel (robtrack.signal_kinds.TRAJECTORY_KINDS)."""
    joints = scenario.trajectory.joints
    width = max(1, max(len(j.terms) for j in joints))
    n = len(joints)
    amplitude = np.zeros((n, width))
    frequency = np.zeros((n, width))
    phase = np.zeros((n, width))
    onset_rate = np.zeros((n, width))
    onset_power = np.zeros((n, width))
    offset = np.array([j.constant for j in joints], dtype=float)
    for i, joint in enumerate(joints):
        for k, term in enumerate(joint.terms):
            (amplitude[i, k], frequency[i, k], phase[i, k], onset_rate[i, k],
             onset_power[i, k]) = trajectory_row(term)  # fmt: skip
    return TrajectoryArrays(offset, amplitude, frequency, phase, onset_rate, onset_power)


def build_disturbance(scenario: Any) -> DisturbanceArrays:
    """ω's terms packed for the kernel (robtrack.signals.DISTURBANCE_KINDS) and their joints."""
    n = scenario.robot.joints
    terms = np.zeros((max(1, len(scenario.disturbance)), ROW_SIZE))
    mask = np.zeros((terms.shape[0], n))
    for k, term in enumerate(scenario.disturbance):
        terms[k] = disturbance_row(term)
        if term.joints == "all":
            mask[k] = 1.0
        else:
            mask[k, [j - 1 for j in term.joints]] = 1.0
    return DisturbanceArrays(terms, mask)


def build_switching(scenario: Any) -> SwitchingSignal:
    """σ(t) of the scenario on its time grid: none, its schedule, or drawn from its seed."""
    sw = scenario.switching
    sim = scenario.simulation
    if sw.type == "none":
        times, loads = np.zeros(0), np.zeros(0, dtype=np.int64)
    elif sw.type == "schedule":
        times, loads = np.asarray(sw.times, dtype=float), np.asarray(sw.loads, dtype=np.int64)
    else:
        times, loads = random_switching(
            len(scenario.robot.loads),
            sw.mean_dwell,
            sim.t_final,
            sw.seed,
            sw.order,
            sw.initial_load,
        )
    return snap_schedule(times, loads, sw.initial_load, sim.dt, sim.n_steps)
