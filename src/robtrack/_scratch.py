"""Scratch offsets of the compiled kernel: GENERATED from robtrack.segments.SCRATCH by
``python scripts/generate.py``. Do not edit; edit the table and regenerate.
"""

from __future__ import annotations

from typing import NamedTuple

from robtrack._jit import jit
from robtrack.dynamics import MODEL_AUX_PER_JOINT, MODEL_AUX_SIZE


class ScratchOffsets(NamedTuple):
    """Offsets of the segments of robtrack.segments.SCRATCH in the packed array."""

    Q: int
    DQ: int
    THETA: int
    NOMINAL_THETA: int
    ALPHA: int
    QD: int
    DQD: int
    DDQD: int
    E: int
    DE: int
    S_HAT: int
    DDQ: int
    FRICTION: int
    GRAVITY: int
    RHS: int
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
    W_SPARE: int
    REF_VELOCITY: int
    REF_ACCELERATION: int
    SLIDING: int
    VELOCITY_SUM: int
    VELOCITY_DIFFERENCE: int
    ZERO: int
    MEASUREMENT_OFFSET: int
    TAU: int
    OMEGA: int
    SIGNAL_TIME: int
    BOUNDARY_TIME: int
    BOUNDARY: int
    LOAD_ROW: int
    MODEL_AUX: int
    END: int


@jit
def scratch_offsets(n, m):
    """The scratch offsets for n joints and m rigid-body parameters.

    With n and m compile-time constants (as in the kernel) every offset folds to a
    constant, so the hot loop reads no offsets from memory.
    """
    p = m + 3 * n
    o0 = 0
    o1 = o0 + n  # Q
    o2 = o1 + n  # DQ
    o3 = o2 + m  # THETA
    o4 = o3 + m  # NOMINAL_THETA
    o5 = o4 + 3 * n  # ALPHA
    o6 = o5 + n  # QD
    o7 = o6 + n  # DQD
    o8 = o7 + n  # DDQD
    o9 = o8 + n  # E
    o10 = o9 + n  # DE
    o11 = o10 + n  # S_HAT
    o12 = o11 + n  # DDQ
    o13 = o12 + n  # FRICTION
    o14 = o13 + n  # GRAVITY
    o15 = o14 + n  # RHS
    o16 = o15 + n * n  # MASS
    o17 = o16 + n * n  # CORIOLIS
    o18 = o17 + n  # Z
    o19 = o18 + n  # V
    o20 = o19 + n  # DQ_HAT
    o21 = o20 + n  # ROBUST
    o22 = o21 + n * p  # W
    o23 = o22 + n  # Y
    o24 = o23 + n  # U
    o25 = o24 + p  # PSI_T_Z
    o26 = o25 + n * p  # W_SPARE
    o27 = o26 + n  # REF_VELOCITY
    o28 = o27 + n  # REF_ACCELERATION
    o29 = o28 + n  # SLIDING
    o30 = o29 + n  # VELOCITY_SUM
    o31 = o30 + n  # VELOCITY_DIFFERENCE
    o32 = o31 + n  # ZERO
    o33 = o32 + n  # MEASUREMENT_OFFSET
    o34 = o33 + n  # TAU
    o35 = o34 + n  # OMEGA
    o36 = o35 + 1  # SIGNAL_TIME
    o37 = o36 + 1  # BOUNDARY_TIME
    o38 = o37 + 1  # BOUNDARY
    o39 = o38 + 1  # LOAD_ROW
    o40 = o39 + MODEL_AUX_PER_JOINT * n + MODEL_AUX_SIZE  # MODEL_AUX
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
        o37,
        o38,
        o39,
        o40,
    )
