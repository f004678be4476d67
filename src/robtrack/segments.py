"""The kernel's memory, declared once: the closed-loop state and the scratch of one evaluation.

Each segment has a name, a size (an expression in n, the number of joints, m, the number of
rigid-body parameters, and p = m + 3n, the regressor's columns), a role and what it holds, with
units. Everything else is derived from these two tables:

- the state's size and slices (:func:`state_size`, :func:`state_slices`), used to build x(0) and
  to unpack the recorded states into a trace;
- the scratch offsets the compiled code reads, generated into :mod:`robtrack._scratch` by
  ``python scripts/generate.py`` (a test fails while the generated module is stale), so
  that n and m stay compile-time constants and every offset folds to a number in the hot loop;
- readable debug views of a packed scratch array (:func:`robtrack.layout.scratch_view`).

Roles: ``stage`` (the RK4 stage's state and its derivative), ``input`` (the stage state copied
apart, and the active load's parameters), ``signal`` (time signals, cached with the time they
were evaluated at), ``work`` (intermediate results of one evaluation), ``output`` (what the
kernel records besides the state), ``cache`` (cache keys: a time, a load row) and ``model``
(scratch a model keeps, e.g. a cosine).
"""

from __future__ import annotations

from typing import NamedTuple


class Segment(NamedTuple):
    """One named block of the state or of the scratch."""

    name: str
    size: str  # an expression in n, m and p
    role: str
    holds: str


#: x = [q, q̇, ê1, ê2, estimate]: the closed loop's state, in this order
STATE: tuple[Segment, ...] = (
    Segment("q", "n", "state", "joint positions q [rad]"),
    Segment("dq", "n", "state", "joint velocities q̇ [rad/s]"),
    Segment("e_hat", "n", "state", "observer state ê1, estimating e = q − q_d [rad]"),
    Segment("de_hat", "n", "state", "observer state ê2, estimating ė [rad/s]"),
    Segment("estimate", "1", "state", "the adaptive scalar φ̂ (Theorem 1) or Ŷ (Theorem 2)"),
)

#: the scratch of one right-hand-side evaluation, in this order; one meaning per segment
SCRATCH: tuple[Segment, ...] = (
    Segment("Q", "n", "input", "q [rad] of the stage state"),
    Segment("DQ", "n", "input", "q̇ [rad/s] of the stage state"),
    Segment("E_HAT1", "n", "input", "ê1 [rad] of the stage state"),
    Segment("E_HAT2", "n", "input", "ê2 [rad/s] of the stage state"),
    Segment("D_E_HAT1", "n", "work", "dê1/dt [rad/s]"),
    Segment("D_E_HAT2", "n", "work", "dê2/dt [rad/s²]"),
    Segment("THETA", "m", "input", "θ of the active load"),
    Segment("ALPHA", "3 * n", "input", "friction α of the active load"),
    Segment("QD", "n", "signal", "q_d(t) [rad]"),
    Segment("DQD", "n", "signal", "q̇_d(t) [rad/s]"),
    Segment("DDQD", "n", "signal", "q̈_d(t) [rad/s²]"),
    Segment("E", "n", "work", "e = q − q_d [rad]"),
    Segment("DE", "n", "work", "ė = q̇ − q̇_d [rad/s] (the true-velocity reference's ŝ)"),
    Segment("S_HAT", "n", "work", "ŝ, the velocity-error estimate the controller uses [rad/s]"),
    Segment("DDQ", "n", "work", "q̈ [rad/s²] of the plant"),
    Segment("FRICTION", "n", "work", "friction torque F(q̇) [N·m]"),
    Segment("GRAVITY", "n", "work", "G(q) [N·m] (of the plant, or of a baseline's nominal model)"),
    Segment("RHS", "n", "work", "τ + ω − C q̇ − G − F [N·m], the right side of M q̈ = …"),
    Segment("MASS", "n * n", "work", "M(q) [kg·m²], row-major (overwritten by its LDLᵀ factor)"),
    Segment("CORIOLIS", "n * n", "work", "C(q, q̇) [kg·m²/s], row-major"),
    Segment("Z", "n", "work", "z = BᵀP [e; ŝ]"),
    Segment("V", "n", "work", "v = q̈_d − kp e − kv ŝ [rad/s²]"),
    Segment("DQ_HAT", "n", "work", "q̇̂ = q̇_d + ŝ [rad/s]"),
    Segment("ROBUST", "n", "work", "r of the robust term τ_r = −M0 r"),
    Segment("W", "n * p", "work", "the regressor W = [Y, f], row-major n × p"),
    Segment("Y", "n", "work", "M0⁻ᵀ z"),
    Segment("U", "n", "work", "W Ψᵀz"),
    Segment("PSI_T_Z", "p", "work", "Ψᵀ z"),
    Segment("TAU", "n", "output", "the applied torque τ [N·m]"),
    Segment("OMEGA", "n", "signal", "the disturbance torque ω(t) [N·m]"),
    Segment("SIGNAL_TIME", "1", "cache", "the time [s] q_d and ω were evaluated at (NaN: none)"),
    Segment("BOUNDARY_TIME", "1", "cache", "the time [s] b(t) was evaluated at (NaN: none)"),
    Segment("BOUNDARY", "1", "signal", "the boundary layer b(t)"),
    Segment("LOAD_ROW", "1", "cache", "the load row θ and α were copied from (−1: none)"),
    Segment("X", "4 * n + 1", "stage", "the RK4 stage state"),
    Segment("DX", "4 * n + 1", "stage", "its time derivative"),
    Segment("MODEL_AUX", "MODEL_AUX_SIZE", "model", "a model's own scratch (NaN until used)"),
)


def _size(expression: str, n: int, m: int) -> int:
    from robtrack.dynamics import MODEL_AUX_SIZE

    names = {"n": n, "m": m, "p": m + 3 * n, "MODEL_AUX_SIZE": MODEL_AUX_SIZE}
    return int(eval(expression, {"__builtins__": {}}, names))  # a size of the tables above


def state_size(n: int) -> int:
    """Length of the closed-loop state for n joints."""
    return sum(_size(s.size, n, 0) for s in STATE)


def state_slices(n: int) -> dict[str, slice]:
    """Each state segment's slice of x, by name."""
    slices, offset = {}, 0
    for segment in STATE:
        size = _size(segment.size, n, 0)
        slices[segment.name] = slice(offset, offset + size)
        offset += size
    return slices


def scratch_slices(n: int, m: int) -> dict[str, slice]:
    """Each scratch segment's slice of the packed array, by name (for debug views and tests)."""
    slices, offset = {}, 0
    for segment in SCRATCH:
        size = _size(segment.size, n, m)
        slices[segment.name] = slice(offset, offset + size)
        offset += size
    return slices


def scratch_source() -> str:
    """The text of :mod:`robtrack._scratch`, generated from :data:`SCRATCH`."""
    names = [s.name for s in SCRATCH]
    lines = [
        '"""Scratch offsets of the compiled kernel: GENERATED from robtrack.segments.SCRATCH by',
        "``python scripts/generate.py``. Do not edit; edit the table and regenerate.",
        '"""',
        "",
        "from __future__ import annotations",
        "",
        "from typing import NamedTuple",
        "",
        "from robtrack._jit import jit",
        "from robtrack.dynamics import MODEL_AUX_SIZE",
        "",
        "",
        "class ScratchOffsets(NamedTuple):",
        '    """Offsets of the segments of robtrack.segments.SCRATCH in the packed array."""',
        "",
        *[f"    {name}: int" for name in names],
        "    END: int",
        "",
        "",
        "@jit",
        "def scratch_offsets(n, m):",
        '    """The scratch offsets for n joints and m rigid-body parameters.',
        "",
        "    With n and m compile-time constants (as in the kernel) every offset folds to a",
        "    constant, so the hot loop reads no offsets from memory.",
        '    """',
        "    p = m + 3 * n",
        "    o0 = 0",
    ]
    for i, segment in enumerate(SCRATCH):
        lines.append(f"    o{i + 1} = o{i} + {segment.size}  # {segment.name}")
    lines.append("    return ScratchOffsets(")
    lines += [f"        o{i}," for i in range(len(names) + 1)]
    lines.append("    )")
    return "\n".join(lines) + "\n"
