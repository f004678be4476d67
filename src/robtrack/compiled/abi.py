"""The compiled interface, declared once: what the kernel's three arrays hold.

The kernel sees three arrays (:mod:`robtrack.compiled.layout` says why): ``lay`` (int64: sizes,
kinds and offsets), ``par`` (float64: the run's constants) and ``w`` (float64: the scratch of one
evaluation, then the RK stage state and its derivative). This module declares each of them:

- :data:`LAYOUT_HEADER`: the sizes and kinds at the start of ``lay``;
- :data:`PAR_SEGMENTS`: the segments of ``par``, each with its size and the field of the packed
  run it is copied from (``lay`` holds each segment's offset after the header);
- :data:`PLANT_STATE` and :data:`SCRATCH`: the plant's part of the closed-loop state
  x = [q, q̇, the observer's states, the controller's states] and the scratch; the observer's and
  the controller's states are declared by their registry entries;
- the kinds: every registry (models, observers, controllers) numbers its entries itself, in
  registration order (:func:`robtrack.plugins.assign_ids`), so no one picks a number;
- a model's auxiliary room: the maximum ``AUX_SIZE`` over the registered models
  (:data:`robtrack.compiled.dynamics.MODEL_AUX_SIZE`).

Each segment has a name, a size (an expression in n, the number of joints, m, the number of
rigid-body parameters, and p = m + 3n, the regressor's columns), a role and what it holds, with
units. Everything else is derived from these tables:

- the layout indices (``robtrack.compiled.layout.KP`` …) and :func:`robtrack.compiled.packing.pack`;
- the state's size and slices (:func:`state_size`, :func:`state_slices`), used to build x(0) and
  to unpack the recorded states into a trace;
- the compiled state offsets (``robtrack.compiled._state``) and the scratch offsets
  (``robtrack.compiled._scratch``), rendered from these tables at first import
  (:mod:`robtrack.compiled._generated`,
  :mod:`robtrack.compiled.codegen`), so they can never be stale. n, m and the kinds stay
  compile-time constants, so every offset folds to a number in the hot loop;
- readable debug views of packed arrays (:func:`robtrack.compiled.layout.scratch_view`,
  :func:`robtrack.compiled.layout.constants_view`).

The scratch ``w`` is the :data:`SCRATCH` segments, then the RK stage state ``X`` and its time
derivative ``DX`` (one state's length each). Roles: ``input`` (the stage state's q, q̇ copied
apart, and the active load's parameters), ``signal`` (time signals, cached with the time they
were evaluated at), ``work`` (intermediate results of one evaluation), ``output`` (what the
kernel records besides the state), ``cache`` (cache keys: a time, a load row) and ``model``
(scratch a model keeps, e.g. a cosine).
"""

from __future__ import annotations

import functools
from types import CodeType
from typing import NamedTuple

#: the sizes and kinds at the start of ``lay``, in order: SAMPLE_STEPS is the RK4 steps per
#: control sample (1: continuous control), DELAY control.delay in samples, NOISE_KEY the
#: measurement noise's key (robtrack.sensing), ACTUATOR_BUFFER where the actuator's delayed
#: commands and its last output start in w
LAYOUT_HEADER: tuple[str, ...] = (
    "N", "N_THETA", "N_REG", "N_TRAJ_TERMS", "N_DIST_TERMS", "N_LOADS",
    "MODEL", "OBS_KIND", "CTRL_KIND", "SAMPLE_STEPS", "DELAY", "NOISE_KEY", "ACTUATOR_BUFFER",
)  # fmt: skip


class ParSegment(NamedTuple):
    """One segment of the run's constants ``par``."""

    name: str
    #: its size: an expression in n, m, p, loads (the number of loads), traj (trajectory
    #: terms per joint) and dist (disturbance terms); "*": the kind's own (its ``build_params``)
    size: str
    #: the packed run's field it is copied from: "<part>.<attribute>", part one of plant,
    #: trajectory, disturbance, observer, controller, sensing (robtrack.compiled.packing.pack)
    source: str
    holds: str


#: the segments of ``par``, in order; ``lay[<name>]`` is each one's offset in ``par``
PAR_SEGMENTS: tuple[ParSegment, ...] = (
    ParSegment("THETA_TABLE", "loads * m", "plant.theta", "θ of every load, row σ − 1"),
    ParSegment("ALPHA_TABLE", "loads * 3 * n", "plant.alpha", "friction α of every load"),
    ParSegment("TRAJ_OFFSET", "n", "trajectory.offset", "q_d's constant term [rad]"),
    ParSegment("TRAJ_AMPLITUDE", "n * traj", "trajectory.amplitude", "sine amplitudes [rad]"),
    ParSegment("TRAJ_FREQUENCY", "n * traj", "trajectory.frequency", "angular frequencies [rad/s]"),
    ParSegment("TRAJ_PHASE", "n * traj", "trajectory.phase", "phases [rad]"),
    ParSegment("TRAJ_ONSET_RATE", "n * traj", "trajectory.onset_rate",
               "onset rates c of 1 − exp(−c t^k) (0: a plain sine) [1/s^k]"),
    ParSegment("TRAJ_ONSET_POWER", "n * traj", "trajectory.onset_power", "onset powers k"),
    ParSegment("DIST_TERMS", "dist * ROW_SIZE", "disturbance.terms",
               "ω's terms (robtrack.signal_kinds.DISTURBANCE_KINDS rows)"),
    ParSegment("DIST_MASK", "dist * n", "disturbance.mask", "the joints each ω term acts on"),
    ParSegment("OBS_PARAMS", "*", "observer.params", "the observer's constants"),
    ParSegment("CTRL_PARAMS", "*", "controller.params", "the law's own constants"),
    ParSegment("KP", "n * n", "controller.kp", "kp [1/s²], row-major"),
    ParSegment("KV", "n * n", "controller.kv", "kv [1/s], row-major"),
    ParSegment("M0", "n * n", "controller.M0", "the nominal inertia M0 [kg·m²]"),
    ParSegment("M0_INV", "n * n", "controller.M0_inv", "M0⁻¹ [1/(kg·m²)]"),
    ParSegment("P21", "n * n", "controller.P21", "P's lower-left block: z = P21 e + P22 ŝ"),
    ParSegment("P22", "n * n", "controller.P22", "P's lower-right block"),
    ParSegment("SENSING", "*", "sensing.params", "quantisation, bias, noise, actuator"),
    ParSegment("OBS_SAMPLED", "*", "sensing.observer_params",
               "the observer's discretisation at the control period"),
)  # fmt: skip

#: lay's length: the header, then one offset per segment of par
LAYOUT_SIZE = len(LAYOUT_HEADER) + len(PAR_SEGMENTS)


def layout_indices() -> dict[str, int]:
    """Every name of :data:`LAYOUT_HEADER` and :data:`PAR_SEGMENTS` → its index in ``lay``."""
    names = [*LAYOUT_HEADER, *(segment.name for segment in PAR_SEGMENTS)]
    return {name: index for index, name in enumerate(names)}


@functools.lru_cache(maxsize=256)
def _expression(text: str) -> CodeType:
    # each size expression is compiled once: pack() checks every segment of every run
    return compile(text, "<robtrack.compiled.abi size>", "eval")


def par_size(expression: str, **sizes: int) -> int:
    """The size a :class:`ParSegment` declares, for the run's sizes (n, m, p, loads, traj, dist)."""
    from robtrack.signal_kinds import ROW_SIZE

    names = {**sizes, "ROW_SIZE": ROW_SIZE}
    return int(eval(_expression(expression), {"__builtins__": {}}, names))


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
        "DESIRED_SHIFTED",
        "3 * n",
        "work",
        "q_d, q̇_d, q̈_d at t ± h, for the desired regressor's rate Ẏ_d (DCAL)",
    ),
    Segment("REGRESSOR_RATE", "p", "work", "Ẏ_dᵀ (q_d − q), by a central difference (DCAL)"),
    Segment(
        "FILTERED_SUM",
        "n",
        "work",
        "ẽ + e_f, the tracking error and its filtered form (DCAL) [rad]; the filter's r = q_c − "
        "K0 e (GSOPD) or ϑ = q_c + b e (Loría) [rad/s]",
    ),
    Segment("SQUASHED_ERROR", "n", "work", "tanh(e) (GSOPD)"),
    Segment(
        "PARAMETER_ESTIMATE",
        "p",
        "work",
        "θ̂ of a law whose estimate is not a state of its own (DCAL) [1]",
    ),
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
def segment_size(expression: str, n: int, m: int, **more: int) -> int:
    """The size a :class:`Segment` declares for n joints and m rigid-body parameters (``more``:
    other names its expression uses, as the model's room)."""
    names = {"n": n, "m": m, "p": m + 3 * n, **more}
    return int(eval(expression, {"__builtins__": {}}, names))  # a size of the tables above
