"""Flat packing of one run for the compiled kernel.

numba adds an atomic reference-count update for every array a non-leaf compiled function takes
or extracts from a tuple, on every call. With the closed loop's ~50 arrays that bookkeeping
dominated the run time (about 0.9 µs of each right-hand-side evaluation). The kernel therefore
sees two arrays only:

- ``w`` (float64): first every scratch vector and matrix (:class:`ScratchOffsets`, whose
  offsets depend on n and m only and so are compile-time constants in the kernel), then every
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
from typing import NamedTuple

import numpy as np

from robtrack._jit import jit
from robtrack.dynamics import MODEL_AUX_SIZE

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


class ScratchOffsets(NamedTuple):
    """Offsets of the scratch segments in ``w``: first in ``w``, so functions of n and m only."""

    Q: int
    DQ: int
    E_HAT1: int
    E_HAT2: int
    D_E_HAT1: int
    D_E_HAT2: int
    THETA: int
    ALPHA: int
    QD: int
    DQD: int
    DDQD: int
    E: int
    DE: int
    S_HAT: int
    DDQ: int
    FORCE: int
    BIAS: int
    MASS: int
    CORIOLIS: int
    Z: int
    V: int
    DQ_HAT: int
    ROBUST: int
    W: int
    Y: int
    U: int
    PSI_T_Z: int
    TAU: int
    OMEGA: int
    SIGNAL_TIME: int
    BOUNDARY_TIME: int
    BOUNDARY: int
    LOAD_ROW: int
    X: int
    DX: int
    MODEL_AUX: int
    END: int


@jit
def scratch_offsets(n, m):
    """The scratch offsets for n joints and m rigid-body parameters.

    With n and m compile-time constants (as in the kernel) every offset folds to a constant,
    so the hot loop reads no offsets from memory.
    """
    p = m + 3 * n
    o0 = 0
    o1 = o0 + n
    o2 = o1 + n
    o3 = o2 + n
    o4 = o3 + n
    o5 = o4 + n
    o6 = o5 + n
    o7 = o6 + m
    o8 = o7 + 3 * n
    o9 = o8 + n
    o10 = o9 + n
    o11 = o10 + n
    o12 = o11 + n
    o13 = o12 + n
    o14 = o13 + n
    o15 = o14 + n
    o16 = o15 + n
    o17 = o16 + n
    o18 = o17 + n * n
    o19 = o18 + n * n
    o20 = o19 + n
    o21 = o20 + n
    o22 = o21 + n
    o23 = o22 + n
    o24 = o23 + n * p
    o25 = o24 + n
    o26 = o25 + n
    o27 = o26 + p
    o28 = o27 + n
    o29 = o28 + n
    o30 = o29 + 1
    o31 = o30 + 1
    o32 = o31 + 1
    o33 = o32 + 1
    o34 = o33 + 4 * n + 1
    o35 = o34 + 4 * n + 1
    o36 = o35 + MODEL_AUX_SIZE
    return ScratchOffsets(
        o0,
        o1,
        o2,
        o3,
        o4,
        o5,
        o6,
        o7,
        o8,
        o9,
        o10,
        o11,
        o12,
        o13,
        o14,
        o15,
        o16,
        o17,
        o18,
        o19,
        o20,
        o21,
        o22,
        o23,
        o24,
        o25,
        o26,
        o27,
        o28,
        o29,
        o30,
        o31,
        o32,
        o33,
        o34,
        o35,
        o36,
    )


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
