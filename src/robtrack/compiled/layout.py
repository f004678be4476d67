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
  :data:`robtrack.compiled.abi.SCRATCH`; their offsets, :class:`ScratchOffsets`, depend on n and m
  only and so are compile-time constants in the kernel), then the RK stage state and its
  derivative (offsets in :func:`robtrack.compiled._state.state_offsets`).

Time signals (q_d and its derivatives, ω, the boundary layer b(t)) are cached in ``w`` with the
time they were evaluated at: RK4's second and third stages share a time, and its fourth stage is
the next step's first, so each is evaluated twice per step instead of four times.

Matrices are stored row-major: entry (i, j) of an n × n segment at ``o`` is ``a[o + i*n + j]``.
:func:`pack` builds the three arrays from the named tuples the rest of robtrack uses.
"""

from __future__ import annotations

import numpy as np

from robtrack.compiled._scratch import ScratchOffsets, scratch_offsets, scratch_offsets_of
from robtrack.compiled.abi import (
    LAYOUT_HEADER,
    LAYOUT_SIZE,
    PAR_SEGMENTS,
    SCRATCH,
    layout_indices,
    segment_size,
)

#: name → index in ``lay`` of every size, kind and constants' segment (robtrack.compiled.abi)
INDEX: dict[str, int] = layout_indices()
# ... and each as a module constant (``lay[L.KP]`` is kp's offset in par), which numba folds
# into the compiled code; robtrack.compiled.abi is their one declaration
globals().update(INDEX)

__all__ = [
    "INDEX",
    "LAYOUT_SIZE",
    "ScratchOffsets",
    "constants_view",
    "scratch_offsets",
    "scratch_offsets_of",
    "scratch_view",
    *LAYOUT_HEADER,
    *(segment.name for segment in PAR_SEGMENTS),
]


def scratch_slices(n: int, m: int) -> dict[str, slice]:
    """Each scratch segment's slice of the packed array, by name (for debug views and tests)."""
    from robtrack.compiled.dynamics import MODEL_AUX_PER_JOINT, MODEL_AUX_SIZE

    room = {"MODEL_AUX_SIZE": MODEL_AUX_SIZE, "MODEL_AUX_PER_JOINT": MODEL_AUX_PER_JOINT}
    slices, offset = {}, 0
    for segment in SCRATCH:
        size = segment_size(segment.size, n, m, **room)
        slices[segment.name] = slice(offset, offset + size)
        offset += size
    return slices


def scratch_view(
    w: np.ndarray, n: int, m: int, lay: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """The scratch as named views (robtrack.compiled.abi.SCRATCH), for debugging and tests:
    ``scratch_view(w, 2, 3)["TAU"]`` is τ; ``X`` and ``DX`` are the stage state and its
    derivative, ``ACTUATOR`` the actuator's delayed commands and last output (with ``lay``, the
    packed run's layout, which says where they start; without it, ``w`` ends with X and DX)."""
    views = {name: w[part] for name, part in scratch_slices(n, m).items()}
    end = scratch_offsets_of(n, m).END
    buffer = w.size if lay is None else int(lay[INDEX["ACTUATOR_BUFFER"]])
    size = (buffer - end) // 2
    views["X"], views["DX"] = w[end : end + size], w[end + size : end + 2 * size]
    views["ACTUATOR"] = w[buffer:]
    return views


def constants_view(lay: np.ndarray, par: np.ndarray) -> dict[str, np.ndarray]:
    """The constants of a packed run as named views (for debugging and tests)."""
    names = [segment.name for segment in PAR_SEGMENTS]
    starts = [int(lay[INDEX[name]]) for name in names] + [par.size - 1]
    return {name: par[a:b] for name, a, b in zip(names, starts, starts[1:], strict=False)}
