"""Scratch offsets of the compiled kernel: GENERATED from robtrack.segments.SCRATCH by
``python scripts/generate.py``. Do not edit; edit the table and regenerate.
"""

from __future__ import annotations

from typing import NamedTuple

from robtrack._jit import jit
from robtrack.dynamics import MODEL_AUX_SIZE


class ScratchOffsets(NamedTuple):
    """Offsets of the segments of robtrack.segments.SCRATCH in the packed array."""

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

    With n and m compile-time constants (as in the kernel) every offset folds to a
    constant, so the hot loop reads no offsets from memory.
    """
    p = m + 3 * n
    o0 = 0
    o1 = o0 + n  # Q
    o2 = o1 + n  # DQ
    o3 = o2 + n  # E_HAT1
    o4 = o3 + n  # E_HAT2
    o5 = o4 + n  # D_E_HAT1
    o6 = o5 + n  # D_E_HAT2
    o7 = o6 + m  # THETA
    o8 = o7 + 3 * n  # ALPHA
    o9 = o8 + n  # QD
    o10 = o9 + n  # DQD
    o11 = o10 + n  # DDQD
    o12 = o11 + n  # E
    o13 = o12 + n  # DE
    o14 = o13 + n  # S_HAT
    o15 = o14 + n  # DDQ
    o16 = o15 + n  # FRICTION
    o17 = o16 + n  # GRAVITY
    o18 = o17 + n  # RHS
    o19 = o18 + n * n  # MASS
    o20 = o19 + n * n  # CORIOLIS
    o21 = o20 + n  # Z
    o22 = o21 + n  # V
    o23 = o22 + n  # DQ_HAT
    o24 = o23 + n  # ROBUST
    o25 = o24 + n * p  # W
    o26 = o25 + n  # Y
    o27 = o26 + n  # U
    o28 = o27 + p  # PSI_T_Z
    o29 = o28 + n  # TAU
    o30 = o29 + n  # OMEGA
    o31 = o30 + 1  # SIGNAL_TIME
    o32 = o31 + 1  # BOUNDARY_TIME
    o33 = o32 + 1  # BOUNDARY
    o34 = o33 + 1  # LOAD_ROW
    o35 = o34 + 4 * n + 1  # X
    o36 = o35 + 4 * n + 1  # DX
    o37 = o36 + MODEL_AUX_SIZE  # MODEL_AUX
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
    )
