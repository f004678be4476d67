"""The kernel's memory, declared once: the closed-loop state and the scratch of one evaluation.

Each segment has a name, a size (an expression in n, the number of joints, m, the number of
rigid-body parameters, and p = m + 3n, the regressor's columns), a role and what it holds, with
units. The closed-loop state is x = [q, q̇, the observer's states, the controller's states]: the
plant's part is :data:`PLANT_STATE`, the others are declared by the observer's and the
controller's registry entries. Everything else is derived from these tables:

- the state's size and slices (:func:`state_size`, :func:`state_slices`), used to build x(0) and
  to unpack the recorded states into a trace;
- the compiled state offsets (``robtrack._state``) and the scratch offsets
  (``robtrack._scratch``), rendered from these tables at first import (:mod:`robtrack._generated`),
  so they can never be stale. n, m and the kinds stay compile-time constants, so every offset
  folds to a number in the hot loop;
- readable debug views of a packed scratch array (:func:`robtrack.layout.scratch_view`).

The scratch ``w`` is the :data:`SCRATCH` segments, then the RK stage state ``X`` and its time
derivative ``DX`` (one state's length each). Roles: ``input`` (the stage state's q, q̇ copied
apart, and the active load's parameters), ``signal`` (time signals, cached with the time they
were evaluated at), ``work`` (intermediate results of one evaluation), ``output`` (what the
kernel records besides the state), ``cache`` (cache keys: a time, a load row) and ``model``
(scratch a model keeps, e.g. a cosine). The run's constants live in a separate array
(:mod:`robtrack.layout`).
"""

from __future__ import annotations

import functools
import re
from typing import Any, NamedTuple


class Segment(NamedTuple):
    """One named block of the state or of the scratch."""

    name: str
    size: str  # an expression in n, m and p
    role: str
    holds: str


#: the plant's part of the closed-loop state x = [q, q̇, observer states, controller states]; the
#: observer's and the controller's states are declared by their registry entries
#: (robtrack.observers.OBSERVERS, robtrack.controllers.CONTROLLERS)
PLANT_STATE: tuple[Segment, ...] = (
    Segment("q", "n", "state", "joint positions q [rad]"),
    Segment("dq", "n", "state", "joint velocities q̇ [rad/s]"),
)

#: the scratch of one right-hand-side evaluation, in this order; one meaning per segment
SCRATCH: tuple[Segment, ...] = (
    Segment("Q", "n", "input", "q [rad] of the stage state"),
    Segment("DQ", "n", "input", "q̇ [rad/s] of the stage state"),
    Segment("THETA", "m", "input", "θ of the active load"),
    Segment("NOMINAL_THETA", "m", "input", "θ of a nominal-model law's load"),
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
    Segment("W_SPARE", "n * p", "work", "a second regressor (Slotine–Li's polarization), n × p"),
    Segment("REF_VELOCITY", "n", "work", "q̇_r = q̇_d − Λ e [rad/s] (Slotine–Li)"),
    Segment("REF_ACCELERATION", "n", "work", "q̈_r = q̈_d − Λ ŝ [rad/s²] (Slotine–Li)"),
    Segment("SLIDING", "n", "work", "s = ŝ + Λ e [rad/s] (Slotine–Li)"),
    Segment("VELOCITY_SUM", "n", "work", "q̇̂ + q̇_r [rad/s] (Slotine–Li)"),
    Segment("VELOCITY_DIFFERENCE", "n", "work", "q̇̂ − q̇_r [rad/s] (Slotine–Li)"),
    Segment("ZERO", "n", "work", "zeros (a velocity or acceleration of 0); never written"),
    Segment(
        "MEASUREMENT_OFFSET",
        "n",
        "signal",
        "b + ν, the measurement's bias and noise of this step or sample [rad]",
    ),
    Segment("TAU", "n", "output", "the applied torque τ [N·m]"),
    Segment("OMEGA", "n", "signal", "the disturbance torque ω(t) [N·m]"),
    Segment("SIGNAL_TIME", "1", "cache", "the time [s] q_d and ω were evaluated at (NaN: none)"),
    Segment("BOUNDARY_TIME", "1", "cache", "the time [s] b(t) was evaluated at (NaN: none)"),
    Segment("BOUNDARY", "1", "signal", "the boundary layer b(t)"),
    Segment("LOAD_ROW", "1", "cache", "the load row θ and α were copied from (−1: none)"),
    Segment(
        "MODEL_AUX",
        "MODEL_AUX_PER_JOINT * n + MODEL_AUX_SIZE",
        "model",
        "a model's own scratch: its cache (NaN until used) and constants (a chain's kinematics)",
    ),
)


@functools.lru_cache(maxsize=1024)
def _size(expression: str, n: int, m: int) -> int:
    names = {"n": n, "m": m, "p": m + 3 * n}
    if "MODEL_AUX" in expression:  # the only size that needs the compiled models
        from robtrack.dynamics import MODEL_AUX_PER_JOINT, MODEL_AUX_SIZE

        names["MODEL_AUX_SIZE"] = MODEL_AUX_SIZE
        names["MODEL_AUX_PER_JOINT"] = MODEL_AUX_PER_JOINT
    return int(eval(expression, {"__builtins__": {}}, names))  # a size of the tables above


def _specs(observer: str, controller: str) -> tuple[Any, Any]:
    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import OBSERVERS

    return OBSERVERS[observer], CONTROLLERS[controller]


def state_segments(observer: str, controller: str) -> tuple[Segment, ...]:
    """The closed-loop state's segments for this observer and controller type, in order."""
    obs, ctrl = _specs(observer, controller)
    return PLANT_STATE + obs.states + ctrl.states


def controller_state_size(spec: Any, n: int, m: int) -> int:
    """Length of one controller's (or observer's) own states."""
    return sum(_size(s.size, n, m) for s in spec.states)


def state_size(n: int, m: int, observer: str, controller: str) -> int:
    """Length of the closed-loop state."""
    return sum(_size(s.size, n, m) for s in state_segments(observer, controller))


def state_slices(n: int, m: int, observer: str, controller: str) -> dict[str, slice]:
    """Each state segment's slice of x, by name."""
    slices, offset = {}, 0
    for segment in state_segments(observer, controller):
        size = _size(segment.size, n, m)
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
    from robtrack.codegen import module_header

    header = module_header(
        [
            "Scratch offsets of the compiled kernel: GENERATED from robtrack.segments.SCRATCH",
            "at first import (robtrack._generated): a build output, never edited.",
        ],
        [
            "from typing import NamedTuple",
            "",
            "from robtrack._jit import jit",
            "from robtrack.dynamics import MODEL_AUX_PER_JOINT, MODEL_AUX_SIZE",
        ],
    )
    lines = [
        *header,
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


def _sum(segments: tuple[Segment, ...]) -> str:
    # parentheses only where needed, so that the generated module is already ruff-formatted
    parts = [s.size if s.size.isidentifier() or s.size.isdigit() else f"({s.size})"
             for s in segments]  # fmt: skip
    return " + ".join(parts) or "0"


def state_source() -> str:
    """The text of :mod:`robtrack._state`, generated from the state tables and the registries."""
    from robtrack.codegen import UNKNOWN_ID, module_header
    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import OBSERVERS

    header = module_header(
        [
            "Closed-loop state offsets: GENERATED from robtrack.segments.PLANT_STATE and the",
            "states of robtrack.observers.OBSERVERS and robtrack.controllers.CONTROLLERS at",
            "first import (robtrack._generated): a build output, never edited.",
        ],
        [
            "from typing import NamedTuple",
            "",
            "from robtrack._jit import jit",
            "from robtrack._scratch import scratch_offsets",
        ],
    )
    lines = [
        *header,
        "class StateOffsets(NamedTuple):",
        '    """Where each part of the closed-loop state x lives."""',
        "",
        "    DIM: int  # the state's length",
        "    OBSERVER: int  # the observer's states start here in x",
        "    CONTROLLER: int  # the controller's states start here in x",
        "    ESTIMATE: int  # the state judged by the estimate bound starts here in x",
        "    ESTIMATE_SIZE: int  # its length (0: the controller has none)",
        "    X: int  # the stage state's offset in the scratch w",
        "    DX: int  # its time derivative's offset in w",
        "",
        "",
        "@jit",
        "def state_offsets(n, m, obs_kind, ctrl_kind):",
        '    """The state offsets for n joints, m rigid-body parameters and the two kinds (all',
        '    compile-time constants in the kernel, so every offset folds to a number)."""',
    ]
    sizes = [
        seg.size for spec in [*OBSERVERS.values(), *CONTROLLERS.values()] for seg in spec.states
    ]
    if any(re.search(r"\bp\b", size) for size in sizes):
        lines.append("    p = m + 3 * n")
    for i, (name, spec) in enumerate(sorted(OBSERVERS.items(), key=lambda i: i[1].kind)):
        keyword = "if" if i == 0 else "elif"
        lines += [f"    {keyword} obs_kind == {spec.kind}:  # {name}",
                  f"        observer_size = {_sum(spec.states)}"]  # fmt: skip
    lines += ["    else:", f'        raise ValueError("{UNKNOWN_ID.format("observer")}")']
    for i, (name, spec) in enumerate(sorted(CONTROLLERS.items(), key=lambda i: i[1].kind)):
        keyword = "if" if i == 0 else "elif"
        names = [s.name for s in spec.states]
        if spec.estimate is None:
            estimate, estimate_size = "0", "0"
        else:
            at = names.index(spec.estimate)
            estimate = _sum(spec.states[:at])
            estimate_size = spec.states[at].size
        lines += [f"    {keyword} ctrl_kind == {spec.kind}:  # {name}",
                  f"        controller_size = {_sum(spec.states)}",
                  f"        estimate = {estimate}",
                  f"        estimate_size = {estimate_size}"]  # fmt: skip
    lines += ["    else:", f'        raise ValueError("{UNKNOWN_ID.format("controller")}")']
    lines += [
        f"    observer = {_sum(PLANT_STATE)}",
        "    controller = observer + observer_size",
        "    dim = controller + controller_size",
        "    end = scratch_offsets(n, m).END",
        "    return StateOffsets(",
        "        dim, observer, controller, controller + estimate, estimate_size, end, end + dim",
        "    )",
    ]
    return "\n".join(lines) + "\n"
