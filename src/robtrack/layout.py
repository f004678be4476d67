"""Flat packing of one run for the compiled kernel.

numba adds an atomic reference-count update for every array a non-leaf compiled function takes
or extracts from a tuple, on every call. With the closed loop's ~50 arrays that bookkeeping
dominated the run time (about 0.9 µs of each right-hand-side evaluation). The kernel therefore
sees three arrays only, the run's model apart from its data (as MuJoCo's mjModel and mjData, or
pinocchio's Model and Data):

- ``par`` (float64): every constant of the run (parameter tables, trajectory, disturbance,
  observer and controller settings, gains, P blocks), each in a named segment;
- ``lay`` (int64): sizes and kinds at the indices below, then the constants' offsets in ``par``;
- ``w`` (float64): the scratch, every vector and matrix one evaluation writes (declared in
  :data:`robtrack.segments.SCRATCH`; their offsets, :class:`ScratchOffsets`, depend on n and m
  only and so are compile-time constants in the kernel), then the RK stage state and its
  derivative (offsets in :func:`robtrack._state.state_offsets`).

Time signals (q_d and its derivatives, ω, the boundary layer b(t)) are cached in ``w`` with the
time they were evaluated at: RK4's second and third stages share a time, and its fourth stage is
the next step's first, so each is evaluated twice per step instead of four times.

Matrices are stored row-major: entry (i, j) of an n × n segment at ``o`` is ``a[o + i*n + j]``.
:func:`pack` builds the three arrays from the named tuples the rest of robtrack uses.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from robtrack._scratch import ScratchOffsets, scratch_offsets
from robtrack.segments import scratch_slices

__all__ = [
    "LAYOUT_SIZE",
    "ScratchOffsets",
    "constants_view",
    "pack",
    "scratch_offsets",
    "scratch_view",
]

# fmt: off
# --- sizes and kinds: lay[index] --------------------------------------------------------------
# SAMPLE_STEPS: RK4 steps per control sample (1: continuous control); DELAY: control.delay in
# samples; NOISE_KEY: the measurement noise's key (robtrack.sensing); ACTUATOR_BUFFER: where the
# actuator's delayed commands and its last output start in w
(N, N_THETA, N_REG, N_TRAJ_TERMS, N_DIST_TERMS, N_LOADS,
 MODEL, OBS_KIND, CTRL_KIND, SAMPLE_STEPS, DELAY, NOISE_KEY, ACTUATOR_BUFFER) = range(13)
_SIZES = 13

# --- segments of par (constants): lay[index] is the segment's offset in par --------------------
_PAR_SEGMENTS = (
    "THETA_TABLE", "ALPHA_TABLE", "TRAJ_OFFSET", "TRAJ_AMPLITUDE", "TRAJ_FREQUENCY",
    "TRAJ_PHASE", "DIST_TERMS", "DIST_MASK", "OBS_PARAMS", "CTRL_PARAMS",
    "KP", "KV", "M0", "M0_INV", "P21", "P22", "SENSING", "OBS_SAMPLED",
)
(THETA_TABLE, ALPHA_TABLE, TRAJ_OFFSET, TRAJ_AMPLITUDE, TRAJ_FREQUENCY,
 TRAJ_PHASE, DIST_TERMS, DIST_MASK, OBS_PARAMS, CTRL_PARAMS,
 KP, KV, M0, M0_INV, P21, P22, SENSING, OBS_SAMPLED) = range(_SIZES, _SIZES + len(_PAR_SEGMENTS))

LAYOUT_SIZE = _SIZES + len(_PAR_SEGMENTS)
# fmt: on


def scratch_view(
    w: np.ndarray, n: int, m: int, lay: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """The scratch as named views (robtrack.segments.SCRATCH), for debugging and tests:
    ``scratch_view(w, 2, 3)["TAU"]`` is τ; ``X`` and ``DX`` are the stage state and its
    derivative, ``ACTUATOR`` the actuator's delayed commands and last output (with ``lay``, the
    packed run's layout, which says where they start; without it, ``w`` ends with X and DX)."""
    views = {name: w[part] for name, part in scratch_slices(n, m).items()}
    end = scratch_offsets(n, m).END
    buffer = w.size if lay is None else int(lay[ACTUATOR_BUFFER])
    size = (buffer - end) // 2
    views["X"], views["DX"] = w[end : end + size], w[end + size : end + 2 * size]
    views["ACTUATOR"] = w[buffer:]
    return views


def constants_view(lay: np.ndarray, par: np.ndarray) -> dict[str, np.ndarray]:
    """The constants of a packed run as named views (for debugging and tests)."""
    starts = [int(lay[index]) for index in range(THETA_TABLE, OBS_SAMPLED + 1)] + [par.size - 1]
    return {name: par[a:b] for name, a, b in zip(_PAR_SEGMENTS, starts, starts[1:], strict=False)}


class _Packer:
    def __init__(self) -> None:
        self.chunks: list[np.ndarray] = []
        self.size = 0

    def add(self, values: Iterable[float] | np.ndarray) -> int:
        arr = np.ascontiguousarray(values, dtype=float).ravel()
        offset = self.size
        self.chunks.append(arr)
        self.size += arr.size
        return offset

    def array(self) -> np.ndarray:
        return np.concatenate(self.chunks) if self.chunks else np.zeros(0)


def pack(
    plant, trajectory, disturbance, observer, controller, state_size: int, sensing=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lay, par, w) for the kernel from the named tuples of :mod:`robtrack.simulation`;
    ``state_size`` is the closed-loop state's length (the stage state's room in ``w``);
    ``sensing`` a :class:`robtrack.sensing.SensingArrays` (None: ideal, continuous)."""
    from robtrack.sensing import ideal_sensing

    n = plant.alpha.shape[1] // 3
    sensing = ideal_sensing(n) if sensing is None else sensing
    m = plant.n_theta
    p = m + 3 * n
    lay = np.zeros(LAYOUT_SIZE, dtype=np.int64)
    lay[N], lay[N_THETA], lay[N_REG] = n, m, p
    lay[N_TRAJ_TERMS] = trajectory.amplitude.shape[1]
    lay[N_DIST_TERMS] = disturbance.terms.shape[0]
    lay[N_LOADS] = plant.theta.shape[0]
    lay[MODEL] = plant.model_id
    lay[OBS_KIND] = observer.kind
    lay[CTRL_KIND] = controller.kind
    lay[SAMPLE_STEPS], lay[DELAY], lay[NOISE_KEY] = sensing.sample_steps, sensing.delay, sensing.key

    packer = _Packer()
    values = (
        plant.theta, plant.alpha, trajectory.offset, trajectory.amplitude, trajectory.frequency,
        trajectory.phase, disturbance.terms, disturbance.mask, observer.params, controller.params,
        controller.kp, controller.kv, controller.M0, controller.M0_inv, controller.P21,
        controller.P22, sensing.params, sensing.observer_params,
    )  # fmt: skip
    for index, value in zip(range(THETA_TABLE, OBS_SAMPLED + 1), values, strict=True):
        lay[index] = packer.add(value)
    # one trailing element, so that an empty last segment still has a valid offset
    packer.add([0.0])
    scratch = scratch_offsets(n, m)
    # the scratch, the stage state and its derivative, then the actuator's delayed commands
    # ((delay + 1) n) and its last output (n), zero before the first sample
    lay[ACTUATOR_BUFFER] = scratch.END + 2 * state_size
    work = np.zeros(lay[ACTUATOR_BUFFER] + (sensing.delay + 2) * n)
    # Nothing is cached yet: NaN equals no time or angle, and no load row is -1.
    work[scratch.SIGNAL_TIME] = work[scratch.BOUNDARY_TIME] = np.nan
    work[scratch.LOAD_ROW] = -1.0
    model_data = plant.model_data
    if plant.chain is not None:  # the generated code's addresses are this process's
        from robtrack.chain_code import addresses

        model_data = plant.chain.model_data(addresses(plant.chain))
    room = scratch.END - scratch.MODEL_AUX
    if model_data.size > room:  # pragma: no cover - a model's bug, caught by the contracts
        raise ValueError(f"model data of {model_data.size} doubles, room for {room}")
    work[scratch.MODEL_AUX : scratch.MODEL_AUX + model_data.size] = model_data
    return lay, packer.array(), work
