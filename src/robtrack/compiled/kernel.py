"""The simulation kernel: one compiled fixed-step explicit Runge–Kutta loop over the closed loop.

Its parts, in the order of the loop:

- the stage loop, driven by a Butcher tableau (:data:`TABLEAU`: classical RK4);
- events: load switches (the active load is constant over each step; switches happen at grid
  instants, right-continuous σ), and divergence: the run stops at the first instant whose state
  is non-finite, whose mass matrix is not positive definite (at any stage), or where |q_j|,
  |e_j|, |τ_j| or the controller's estimate passes its bound, judged at every step on the first
  stage's evaluation (so it costs a few comparisons), its reason code
  (:data:`DIVERGENCE_REASONS`) returned;
- the recording policy: every ``stride`` steps, plus the instant that ended a diverged run
  (unless its state is non-finite), so the partial trace shows the violation, with the torque
  and disturbance evaluated at the recorded state (the first stage, so recording costs nothing).

The parts are written out in one function: as separate ``inline="always"`` functions they
measured 9 % slower on case 1 (docs/performance.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, types
from numba.extending import overload

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import check_kernel_cache, jit
from robtrack.compiled._numba_compat import cached_on_disk, literal_entry_point
from robtrack.compiled._state import state_offsets
from robtrack.compiled.closed_loop import closed_loop_rhs, control_sample
from robtrack.sensing import SAMPLED, SENSED, measurement_offset_into

#: the explicit Runge–Kutta tableau of the stage loop: nodes c, the sub-diagonal of A (stage s's
#: state is x + dt a_s k_{s−1}; a_0 is unused) and the weights b. Classical RK4 (fourth order,
#: checked in tests/test_kernel.py). A sub-diagonal A (RK4's, the midpoint rule's, Heun's) needs
#: one stage state and one running sum; a general A would keep every stage's derivative.
TABLEAU = (
    (0.0, 0.5, 0.5, 1.0),
    (0.0, 0.5, 0.5, 1.0),
    (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0),
)
_C, _A, _B = TABLEAU
_STAGES = len(_B)

#: the kernel's divergence codes (0: none), by what stopped the run
NO_DIVERGENCE, NON_FINITE, MASS_NOT_PD, POSITION, ERROR, TORQUE, ESTIMATE = range(7)
DIVERGENCE_REASONS = {
    NON_FINITE: "non_finite",
    MASS_NOT_PD: "mass_not_pd",
    POSITION: "position",
    ERROR: "error",
    TORQUE: "torque",
    ESTIMATE: "estimate",
}
#: order of the ``bounds`` array the kernel takes
BOUND_NAMES = ("position", "error", "torque", "estimate")


def before_stages(io_mode, t, k, row, lay, par, w, x, period, sample_steps, n, m, model,
                  obs_kind, ctrl_kind):  # fmt: skip
    """What the sensing mode does at step k, t = k dt [s], before the stages: SENSED draws the
    step's measurement noise; SAMPLED runs the sampled law when a sample is due; IDEAL nothing.

    Compiled only as the overload below, on the literal mode, so that a variant types its own
    mode's code only (an ``if`` on the mode typed the sampled law into every variant: case 1's
    first compile took 36 s instead of 20).
    """
    raise NotImplementedError("compiled code only")  # pragma: no cover


@overload(before_stages, prefer_literal=True, inline="always")
def _before_stages(io_mode, t, k, row, lay, par, w, x, period, sample_steps, n, m, model,
                   obs_kind, ctrl_kind):  # fmt: skip
    if not isinstance(io_mode, types.IntegerLiteral):
        raise TypeError("before_stages: the sensing mode must be a compile-time constant")
    mode = io_mode.literal_value
    if mode == SENSED:

        def draw(io_mode, t, k, row, lay, par, w, x, period, sample_steps, n, m, model,
                 obs_kind, ctrl_kind):  # fmt: skip
            measurement_offset_into(lay, par, w, n, m, k)

        return draw
    if mode == SAMPLED:

        def sample(io_mode, t, k, row, lay, par, w, x, period, sample_steps, n, m, model,
                   obs_kind, ctrl_kind):  # fmt: skip
            if k % sample_steps == 0:
                control_sample(t, row, lay, par, w, x, period, k // sample_steps, n, m, model,
                               obs_kind, ctrl_kind)  # fmt: skip

        return sample

    def nothing(io_mode, t, k, row, lay, par, w, x, period, sample_steps, n, m, model,
                obs_kind, ctrl_kind):  # fmt: skip
        pass

    return nothing


@jit
def integrate(
    x0,
    dt,
    n_steps,
    stride,
    initial_load,
    switch_steps,
    switch_loads,
    lay,
    par,
    w,
    bounds,
    n,
    m,
    model,
    obs_kind,
    ctrl_kind,
    io_mode,
):
    """Run the closed loop from x0 for ``n_steps`` RK steps of ``dt`` [s].

    ``lay``, ``par``, ``w`` are the packed run (:func:`robtrack.compiled.packing.pack`); σ starts at
    ``initial_load`` and becomes ``switch_loads[i]`` at step ``switch_steps[i]``. ``bounds`` are
    the divergence bounds on |q_j| [rad], |e_j| [rad], |τ_j| [N·m] and |estimate| (in the order
    of :data:`BOUND_NAMES`). The number of joints ``n``, of rigid-body parameters ``m``, the
    ``model`` id and the observer's and controller's kinds are compile-time constants: numba
    compiles one kernel per combination (cached on disk), every small loop is unrolled and
    unused branches vanish. So is ``io_mode`` (:mod:`robtrack.sensing`): IDEAL and SENSED
    integrate the whole closed loop (SENSED with this step's measurement noise drawn before its
    stages); SAMPLED integrates the plant alone, and every ``lay[SAMPLE_STEPS]`` steps runs the
    sampled law (:func:`robtrack.compiled.closed_loop.control_sample`) first.

    Returns
    -------
    times : (R,) recording instants [s]
    states : (R, dim) closed-loop states
    desired : (R, n) q_d
    torques, disturbances : (R, n) τ and ω [N·m]
    loads : (R,) σ, 1-based
    steps_done : int
        steps completed; the run ended at ``steps_done * dt``
    reason : int
        0, or the divergence code (:data:`DIVERGENCE_REASONS`) of the instant that ended it
    """
    literally(n)
    literally(m)
    literally(model)
    literally(obs_kind)
    literally(ctrl_kind)
    literally(io_mode)
    o = L.scratch_offsets(n, m)
    s = state_offsets(n, m, obs_kind, ctrl_kind)
    dim = s.DIM
    # the states the RK stages move: all of them, or the plant's alone under sampled control
    moving = 2 * n if io_mode == SAMPLED else dim
    sample_steps = lay[L.SAMPLE_STEPS]
    period = sample_steps * dt
    xs, dx = s.X, s.DX  # the stage state and its derivative live in w
    # one more than the regular samples: a divergence between two of them is recorded too
    n_rec = n_steps // stride + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, dim))
    desired = np.empty((n_rec, n))
    torques = np.empty((n_rec, n))
    disturbances = np.empty((n_rec, n))
    loads = np.empty(n_rec, dtype=np.int64)

    x = x0.copy()
    increment = np.empty(dim)  # Σ_s b_s k_s
    tau, omega, qd = o.TAU, o.OMEGA, o.QD
    position_bound, error_bound = bounds[0], bounds[1]
    torque_bound, estimate_bound = bounds[2], bounds[3]
    load = initial_load
    next_switch = 0
    n_switches = switch_steps.shape[0]
    i_rec = 0
    steps_done = 0
    reason = NO_DIVERGENCE
    for k in range(n_steps + 1):
        t = k * dt
        # event: load switches due at this step (σ is right-continuous)
        while next_switch < n_switches and switch_steps[next_switch] <= k:
            load = switch_loads[next_switch]
            next_switch += 1
        row = load - 1
        before_stages(io_mode, t, k, row, lay, par, w, x, period, sample_steps, n, m, model,
                      obs_kind, ctrl_kind)  # fmt: skip
        for i in range(dim):
            w[xs + i] = x[i]
            increment[i] = 0.0
        for stage in range(_STAGES):
            # A stage at c = 1 takes the next step's time exactly, so the time-signal cache hits.
            t_stage = (k + 1) * dt if _C[stage] == 1.0 else t + _C[stage] * dt
            if not closed_loop_rhs(
                t_stage, row, lay, par, w, n, m, model, obs_kind, ctrl_kind, io_mode
            ):
                reason = MASS_NOT_PD  # event: at any stage
                break
            if stage == 0:
                # event: divergence, judged on the first stage (evaluated at the state x(t))
                for i in range(dim):
                    if not math.isfinite(x[i]):
                        reason = NON_FINITE
                if reason == NO_DIVERGENCE:
                    for j in range(n):
                        if abs(x[j]) > position_bound:
                            reason = POSITION
                        elif abs(x[j] - w[qd + j]) > error_bound:
                            reason = ERROR
                        elif abs(w[tau + j]) > torque_bound:
                            reason = TORQUE
                    if reason == NO_DIVERGENCE:
                        for i in range(s.ESTIMATE, s.ESTIMATE + s.ESTIMATE_SIZE):
                            if abs(x[i]) > estimate_bound:
                                reason = ESTIMATE
                # recording policy: every stride steps, and the instant that ended the run
                if (k % stride == 0 or reason != NO_DIVERGENCE) and reason != NON_FINITE:
                    times[i_rec] = t
                    for i in range(dim):
                        states[i_rec, i] = x[i]
                    for j in range(n):
                        desired[i_rec, j] = w[qd + j]
                        torques[i_rec, j] = w[tau + j]
                        disturbances[i_rec, j] = w[omega + j]
                    loads[i_rec] = load
                    i_rec += 1
                if k == n_steps or reason != NO_DIVERGENCE:
                    break
            weight = _B[stage]
            if stage + 1 < _STAGES:
                # the next stage's state x + dt a_{s+1} k_s (the tableau is sub-diagonal)
                advance = _A[stage + 1] * dt
                for i in range(moving):
                    increment[i] += weight * w[dx + i]
                    w[xs + i] = x[i] + advance * w[dx + i]
            else:
                for i in range(moving):
                    increment[i] += weight * w[dx + i]
        if k == n_steps or reason != NO_DIVERGENCE:
            break
        for i in range(moving):
            x[i] += dt * increment[i]
        steps_done = k + 1
    return (
        times[:i_rec],
        states[:i_rec],
        desired[:i_rec],
        torques[:i_rec],
        disturbances[:i_rec],
        loads[:i_rec],
        steps_done,
        reason,
    )


_ENTRY_POINTS: dict[tuple[int, ...], object] = {}


def entry_point(args: tuple, variant: tuple[int, int, int, int, int, int]):
    """The compiled kernel for one (n, m, model, observer kind, controller kind, io mode),
    callable.

    numba resolves ``literally`` arguments anew on every call through the dispatcher, which
    costs about 50 ms; the compiled overload's own entry point does not
    (:mod:`robtrack.compiled._numba_compat`). ``args`` are the kernel's arguments before the
    variant, used once to compile (or load) the overload.
    """
    if variant not in _ENTRY_POINTS:
        check_kernel_cache()  # numba is about to load pickles and machine code from it
        x0, dt, _, _, *rest = args
        # a zero-step run on copies: the scratch's caches stay as pack() left them
        copies = [a.copy() if isinstance(a, np.ndarray) else a for a in rest]
        integrate(x0, dt, 0, 1, *copies, *variant)
        compiled = literal_entry_point(integrate, variant)
        if compiled is None:  # pragma: no cover - numba always records the literal overload
            return integrate
        _ENTRY_POINTS[variant] = compiled
    return _ENTRY_POINTS[variant]


def is_compiled_on_disk(variant: tuple[int, ...]) -> bool:
    """Whether numba's on-disk cache already holds the kernel for this variant (best effort)."""
    return variant in _ENTRY_POINTS or cached_on_disk(integrate, variant)
