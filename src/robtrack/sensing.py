"""Realistic sensing and actuation: what the controller measures and what reaches the plant.

The measurement of joint j is

    y_j = Q_Δ(q_j) + b_j + ν_j,    Q_Δ(q) = Δ ⌊q/Δ + ½⌋  (Δ = 0: Q_Δ(q) = q)

an encoder of resolution Δ rounding to its nearest count, a constant bias b and white Gaussian
noise ν of standard deviation σ. ν is drawn per control sample (per RK4 step when control is
continuous) by a counter-based generator: the SplitMix64 sequence of the run's key, so the draw
for sample k and joint j is a pure function of (key, k, j) and a run gives the same numbers on
any executor, in any order and after ``--resume``.

Between the law and the plant the actuator delays the command by ``control.delay`` samples,
limits its rate to ``actuator.rate_limit`` (per sample: rate × T) and its magnitude to
``actuator.torque_limit``.

The kernel's three modes (a compile-time constant, so the ideal loop keeps its code):
:data:`IDEAL` (today's loop: exact q, continuous law), :data:`SENSED` (continuous law on the
measured q, actuator saturation) and :data:`SAMPLED` (the law and the discretised observer run
once per sample, τ held in between).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit, jit

#: the kernel's sensing modes
IDEAL, SENSED, SAMPLED = 0, 1, 2
MODE_NAMES = {IDEAL: "ideal", SENSED: "sensed", SAMPLED: "sampled"}
#: closed_loop_rhs's mode that only writes the scratch's inputs (for the sampled law)
INPUTS_ONLY = 3

# the SENSING segment of par: [Δ, σ, b (n), torque limit (n), rate limit × T (n)]
RESOLUTION, NOISE_STD, BIAS = 0, 1, 2

_GOLDEN = 0x9E3779B97F4A7C15  # SplitMix64's increment
_MIX1, _MIX2 = 0xBF58476D1CE4E5B9, 0x94D049BB133111EB
_MASK = (1 << 64) - 1


class SensingArrays(NamedTuple):
    """Compiled-side sensing, control and actuator settings of one run."""

    mode: int  # IDEAL, SENSED or SAMPLED
    sample_steps: int  # RK4 steps per control sample (1: continuous)
    delay: int  # samples
    key: int  # the noise's key, 0 ≤ key < 2⁶³
    params: np.ndarray  # the SENSING segment
    observer_params: np.ndarray  # the observer's discretisation at the period (empty: none)


def sensing_params(n: int, resolution: float = 0.0, noise_std: float = 0.0,
                   bias: Any = 0.0, torque_limit: Any = None,
                   rate_step: Any = None) -> np.ndarray:  # fmt: skip
    """The SENSING segment; ``None`` limits are +∞ (none)."""

    def per_joint(value: Any) -> np.ndarray:
        value = np.inf if value is None else value
        return np.broadcast_to(np.asarray(value, dtype=float), (n,))

    return np.concatenate([[resolution, noise_std], per_joint(bias), per_joint(torque_limit),
                           per_joint(rate_step)])  # fmt: skip


def ideal_sensing(n: int) -> SensingArrays:
    """Exact q, continuous control, an ideal actuator: today's loop."""
    return SensingArrays(IDEAL, 1, 0, 0, sensing_params(n), np.zeros(0))


def noise_key(seed: int) -> int:
    """The generator's key for a scenario seed: SplitMix64's mix of it, below 2⁶³ (a stream
    apart from the switching signal's, which numpy draws from the same seed)."""
    return _mix_python((seed * _GOLDEN + 0x5E45) & _MASK) >> 1


def _mix_python(z: int) -> int:
    z = ((z ^ (z >> 30)) * _MIX1) & _MASK
    z = ((z ^ (z >> 27)) * _MIX2) & _MASK
    return z ^ (z >> 31)


def observer_module(scenario: Any) -> Any:
    """The implementation of the scenario's observer."""
    from robtrack.observers import OBSERVERS

    return OBSERVERS[scenario.observer.type].implementation()


def build_sensing(scenario: Any) -> SensingArrays:
    """The run's :class:`SensingArrays` from a scenario's ``sensing``, ``control`` and
    ``actuator`` sections (under sampled control the observer discretises itself at the
    period: its module's ``sampled_params``)."""
    n = scenario.robot.joints
    sensing, control, actuator = scenario.sensing, scenario.control, scenario.actuator
    sim = scenario.simulation
    seed = scenario.switching.seed if sensing.seed is None else sensing.seed
    period = control.period
    rate_step = None
    if actuator.rate_limit is not None:
        rate_step = np.asarray(actuator.rate_limit, dtype=float) * period
    params = sensing_params(n, sensing.resolution, sensing.noise_std, sensing.bias,
                            actuator.torque_limit, rate_step)  # fmt: skip
    if period is not None:
        steps = round(period / sim.dt)
        observed = observer_module(scenario).sampled_params(scenario.observer, n, steps * sim.dt)
        return SensingArrays(SAMPLED, steps, control.delay, noise_key(seed), params,
                             np.ascontiguousarray(observed, dtype=float))  # fmt: skip
    if sensing.ideal and actuator.torque_limit is None:
        return ideal_sensing(n)
    return SensingArrays(SENSED, 1, 0, noise_key(seed), params, np.zeros(0))


# --- compiled ----------------------------------------------------------------------------------


@jit
def splitmix64(key, index):
    """Output ``index`` (0, 1, …) of the SplitMix64 sequence started at ``key`` (uint64)."""
    z = np.uint64(key) + (np.uint64(index) + np.uint64(1)) * np.uint64(_GOLDEN)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(_MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(_MIX2)
    return z ^ (z >> np.uint64(31))


@jit
def standard_normal(key, counter):
    """A standard normal draw, a pure function of (key, counter): Box–Muller's cosine branch on
    outputs 2·counter and 2·counter + 1 of :func:`splitmix64` (53-bit uniforms, u1 in (0, 1])."""
    scale = 1.0 / 9007199254740992.0  # 2⁻⁵³
    u1 = (float(splitmix64(key, 2 * counter) >> np.uint64(11)) + 1.0) * scale
    u2 = float(splitmix64(key, 2 * counter + 1) >> np.uint64(11)) * scale
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@jit
def quantize(value, quantum):
    """Q_Δ(value) = Δ ⌊value/Δ + ½⌋, the nearest multiple of Δ (ties upward); Δ = 0: value."""
    if quantum == 0.0:
        return value
    return quantum * math.floor(value / quantum + 0.5)


@inline_jit
def measurement_offset_into(lay, par, w, n, m, counter):
    """b + σ ν for draw ``counter`` (a step or a sample) into the scratch's MEASUREMENT_OFFSET."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.SENSING]
    std = par[prm + NOISE_STD]
    key = lay[L.NOISE_KEY]
    for j in range(n):
        offset = par[prm + BIAS + j]
        if std != 0.0:
            offset += std * standard_normal(key, counter * n + j)
        w[o.MEASUREMENT_OFFSET + j] = offset


@inline_jit
def measure_into(lay, par, w, n, m):
    """The scratch's Q := y = Q_Δ(q) + b + ν (q read from Q)."""
    o = L.scratch_offsets(n, m)
    quantum = par[lay[L.SENSING] + RESOLUTION]
    for j in range(n):
        w[o.Q + j] = quantize(w[o.Q + j], quantum) + w[o.MEASUREMENT_OFFSET + j]


@inline_jit
def saturate_torque(lay, par, w, n, m):
    """The scratch's TAU clipped to ±actuator.torque_limit."""
    o = L.scratch_offsets(n, m)
    limits = lay[L.SENSING] + BIAS + n
    for j in range(n):
        limit = par[limits + j]
        if w[o.TAU + j] > limit:
            w[o.TAU + j] = limit
        elif w[o.TAU + j] < -limit:
            w[o.TAU + j] = -limit


@inline_jit
def actuate_sample(lay, par, w, n, m, sample):
    """At sample ``sample``: the law's command (TAU) enters the delay line; TAU := the command
    of ``control.delay`` samples ago (0 before the first arrives), rate- and magnitude-limited."""
    o = L.scratch_offsets(n, m)
    delay = lay[L.DELAY]
    ring = lay[L.ACTUATOR_BUFFER]
    last = ring + (delay + 1) * n  # the actuator's previous output
    rates = lay[L.SENSING] + BIAS + 2 * n
    slot = sample % (delay + 1)
    for j in range(n):
        w[ring + slot * n + j] = w[o.TAU + j]
    for j in range(n):
        command = 0.0
        if sample >= delay:
            command = w[ring + ((sample - delay) % (delay + 1)) * n + j]
        step = par[rates + j]
        change = command - w[last + j]
        if change > step:
            command = w[last + j] + step
        elif change < -step:
            command = w[last + j] - step
        w[o.TAU + j] = command
    saturate_torque(lay, par, w, n, m)
    for j in range(n):
        w[last + j] = w[o.TAU + j]


# --- from Python -------------------------------------------------------------------------------


@jit
def _normal_table(key, counters):
    out = np.empty(counters.size)
    for i in range(counters.size):
        out[i] = standard_normal(key, counters[i])
    return out


def normal_draws(key: int, counters: np.ndarray) -> np.ndarray:
    """The compiled generator's standard normal draws for these counters (tests, exploration)."""
    return _normal_table(key, np.ascontiguousarray(counters, dtype=np.int64))


def quantize_values(values: np.ndarray, quantum: float) -> np.ndarray:
    """Q_Δ of every value, by the compiled quantizer."""
    return np.array([quantize(float(v), float(quantum)) for v in np.ravel(values)]).reshape(
        np.shape(values)
    )
