"""Flat packing of one run for the compiled kernel.

numba adds an atomic reference-count update for every array a non-leaf compiled function takes
or extracts from a tuple, on every call. With the closed loop's ~50 arrays that bookkeeping
dominated the run time (about 0.9 µs of each right-hand-side evaluation). The kernel therefore
sees two arrays only:

- ``w`` (float64): first every scratch vector and matrix (declared in
  :data:`robtrack.segments.SCRATCH`; their offsets, :class:`ScratchOffsets`, depend on n and m
  only and so are compile-time constants in the kernel), then every
  constant of the run (parameter tables, trajectory, disturbance, observer and controller
  settings, gains, P blocks), each in a named segment;
- ``lay`` (int64): sizes and kinds at the indices below, then the constants' offsets in ``w``.

Time signals (q_d and its derivatives, ω, the boundary layer b(t)) are cached in ``wrk`` with the
time they were evaluated at: RK4's second and third stages share a time, and its fourth stage is
the next step's first, so each is evaluated twice per step instead of four times.

Matrices are stored row-major: entry (i, j) of an n × n segment at ``o`` is ``a[o + i*n + j]``.
:func:`pack` builds the two arrays from the named tuples the rest of robtrack uses.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from robtrack._scratch import ScratchOffsets, scratch_offsets
from robtrack.dynamics import MODEL_AUX_SIZE
from robtrack.segments import scratch_slices

__all__ = ["LAYOUT_SIZE", "ScratchOffsets", "pack", "scratch_offsets", "scratch_view"]

# fmt: off
# --- sizes and kinds: lay[index] --------------------------------------------------------------
(N, N_THETA, N_REG, N_TRAJ_TERMS, N_DIST_TERMS, N_LOADS,
 MODEL, OBS_KIND, CTRL_KIND, REG_DESIRED) = range(10)

# --- segments of par (constants): lay[index] is the segment's offset in par --------------------
_PAR_SEGMENTS = (
    "THETA_TABLE", "ALPHA_TABLE", "TRAJ_OFFSET", "TRAJ_AMPLITUDE", "TRAJ_FREQUENCY",
    "TRAJ_PHASE", "DIST_TERMS", "DIST_MASK", "OBS_PARAMS", "CTRL_PARAMS",
    "KP", "KV", "M0", "M0_INV", "P21", "P22",
)
(THETA_TABLE, ALPHA_TABLE, TRAJ_OFFSET, TRAJ_AMPLITUDE, TRAJ_FREQUENCY,
 TRAJ_PHASE, DIST_TERMS, DIST_MASK, OBS_PARAMS, CTRL_PARAMS,
 KP, KV, M0, M0_INV, P21, P22) = range(10, 10 + len(_PAR_SEGMENTS))

LAYOUT_SIZE = 10 + len(_PAR_SEGMENTS)
# fmt: on


def scratch_view(w: np.ndarray, n: int, m: int) -> dict[str, np.ndarray]:
    """The scratch part of a packed array as named views (robtrack.segments.SCRATCH), for
    debugging and tests: ``scratch_view(w, 2, 3)["TAU"]`` is τ."""
    return {name: w[part] for name, part in scratch_slices(n, m).items()}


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


def pack(plant, trajectory, disturbance, observer, controller) -> tuple[np.ndarray, np.ndarray]:
    """(lay, w) for the kernel from the named tuples of :mod:`robtrack.simulation`."""
    n = plant.alpha.shape[1] // 3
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
    lay[REG_DESIRED] = controller.regressor_on_desired

    scratch = scratch_offsets(n, m)
    packer = _Packer()
    packer.add(np.zeros(scratch.END))
    values = (
        plant.theta, plant.alpha, trajectory.offset, trajectory.amplitude, trajectory.frequency,
        trajectory.phase, disturbance.terms, disturbance.mask, observer.params, controller.params,
        controller.kp, controller.kv, controller.M0, controller.M0_inv, controller.P21,
        controller.P22,
    )  # fmt: skip
    for index, value in zip(range(THETA_TABLE, P22 + 1), values, strict=True):
        lay[index] = packer.add(value)
    work = packer.array()
    # Nothing is cached yet: NaN equals no time or angle, and no load row is -1.
    work[scratch.SIGNAL_TIME] = work[scratch.BOUNDARY_TIME] = np.nan
    work[scratch.LOAD_ROW] = -1.0
    work[scratch.MODEL_AUX : scratch.MODEL_AUX + MODEL_AUX_SIZE] = np.nan
    return lay, work
