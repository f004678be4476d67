"""Flat packing of one run for the compiled kernel.

numba adds an atomic reference-count update for every array a non-leaf compiled function takes
or extracts from a tuple, on every call. With the closed loop's ~50 arrays that bookkeeping
dominated the run time (about 0.9 µs of each right-hand-side evaluation). The kernel therefore
sees two arrays only:

- ``w`` (float64): first every constant of the run (parameter tables, trajectory, disturbance,
  observer and controller settings, gains, P blocks), then every scratch vector and matrix,
  each in a named segment (the "par" and "wrk" segments below);
- ``lay`` (int64): sizes and kinds at the indices below, then the segments' offsets in ``w``.

Time signals (q_d and its derivatives, ω, the boundary layer b(t)) are cached in ``wrk`` with the
time they were evaluated at: RK4's second and third stages share a time, and its fourth stage is
the next step's first, so each is evaluated twice per step instead of four times.

Matrices are stored row-major: entry (i, j) of an n × n segment at ``o`` is ``a[o + i*n + j]``.
:func:`pack` builds the two arrays from the named tuples the rest of robtrack uses.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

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

# --- segments of wrk (scratch): lay[index] is the segment's offset in wrk -----------------------
_WRK_SEGMENTS = (
    "Q", "DQ", "E_HAT1", "E_HAT2", "D_E_HAT1", "D_E_HAT2", "THETA", "ALPHA",
    "QD", "DQD", "DDQD", "E", "DE", "S_HAT", "DDQ", "FORCE", "BIAS", "MASS", "CORIOLIS",
    "Z", "V", "DQ_HAT", "ROBUST", "W", "Y", "U", "PSI_T_Z", "TAU", "OMEGA",
    "SIGNAL_TIME", "BOUNDARY_TIME", "BOUNDARY", "LOAD_ROW", "X", "DX", "MODEL_AUX",
)
_W0 = 10 + len(_PAR_SEGMENTS)
(Q, DQ, E_HAT1, E_HAT2, D_E_HAT1, D_E_HAT2, THETA, ALPHA,
 QD, DQD, DDQD, E, DE, S_HAT, DDQ, FORCE, BIAS, MASS, CORIOLIS,
 Z, V, DQ_HAT, ROBUST, W, Y, U, PSI_T_Z, TAU, OMEGA,
 SIGNAL_TIME, BOUNDARY_TIME, BOUNDARY, LOAD_ROW, X, DX, MODEL_AUX) = range(
    _W0, _W0 + len(_WRK_SEGMENTS)
)
LAYOUT_SIZE = _W0 + len(_WRK_SEGMENTS)
# fmt: on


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

    packer = _Packer()
    values = (
        plant.theta,
        plant.alpha,
        trajectory.offset,
        trajectory.amplitude,
        trajectory.frequency,
        trajectory.phase,
        disturbance.terms,
        disturbance.mask,
        observer.params,
        controller.params,
        controller.kp,
        controller.kv,
        controller.M0,
        controller.M0_inv,
        controller.P21,
        controller.P22,
    )
    for index, value in zip(range(THETA_TABLE, P22 + 1), values, strict=True):
        lay[index] = packer.add(value)

    sizes = {
        "THETA": m, "ALPHA": 3 * n, "MASS": n * n, "CORIOLIS": n * n, "W": n * p, "PSI_T_Z": p,
        "SIGNAL_TIME": 1, "BOUNDARY_TIME": 1, "BOUNDARY": 1, "LOAD_ROW": 1,
        "X": 4 * n + 1, "DX": 4 * n + 1, "MODEL_AUX": MODEL_AUX_SIZE,
    }  # fmt: skip
    for index, name in zip(range(Q, MODEL_AUX + 1), _WRK_SEGMENTS, strict=True):
        lay[index] = packer.add(np.zeros(sizes.get(name, n)))
    work = packer.array()
    # Nothing is cached yet: NaN equals no time or angle, and no load row is -1.
    work[lay[SIGNAL_TIME]] = work[lay[BOUNDARY_TIME]] = np.nan
    work[lay[LOAD_ROW]] = -1.0
    work[lay[MODEL_AUX] : lay[MODEL_AUX] + MODEL_AUX_SIZE] = np.nan
    return lay, work


def segment(array: np.ndarray, lay: np.ndarray, index: int, shape: tuple[int, ...]) -> np.ndarray:
    """A copy of one segment, reshaped (for Python callers and tests)."""
    size = int(np.prod(shape))
    return array[lay[index] : lay[index] + size].reshape(shape).copy()
