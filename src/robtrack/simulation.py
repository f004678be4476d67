"""From a validated :class:`~robtrack.scenario.Scenario` to a :class:`~robtrack.trace.Trace`.

This module packs the scenario into the arrays the compiled kernel takes
(:func:`build_system`), draws the switching signal, runs the kernel and unpacks its records. It
does no I/O.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import NamedTuple

import numpy as np

from robtrack import __version__
from robtrack import controllers as ctl
from robtrack import observers as obsmod
from robtrack.compiled.packing import pack
from robtrack.compiled.state_layout import state_size, state_slices
from robtrack.errors import InputError
from robtrack.lmi import PResult, resolve_P, run_notes
from robtrack.models import Plant, build_plant
from robtrack.provenance import run_provenance
from robtrack.scenario import Scenario
from robtrack.sensing import IDEAL, SensingArrays, build_sensing
from robtrack.signals import (
    DisturbanceArrays,
    SwitchingSignal,
    TrajectoryArrays,
    build_disturbance,
    build_switching,
    build_trajectory,
)
from robtrack.trace import Trace


class System(NamedTuple):
    """Everything the kernel needs for one run."""

    plant: Plant
    trajectory: TrajectoryArrays
    disturbance: DisturbanceArrays
    observer: obsmod.ObserverArrays
    controller: ctl.ControllerArrays
    switching: SwitchingSignal
    x0: np.ndarray
    P: np.ndarray
    p_check: PResult | None  # P against its inequality (None for controllers without P)
    #: sensing, sampling and actuator (robtrack.sensing; None: ideal and continuous)
    sensing: SensingArrays | None = None


@dataclass
class SimulationResult:
    """A finished (or diverged) run."""

    trace: Trace
    steps: int
    diverged: bool
    t_end: float
    wall_time_s: float
    system: System
    #: q̇_d [rad/s] at ``trace.time``, when the generated C computed it with the run (the
    #: summary's velocity error then needs no second evaluation); None: evaluate it
    desired_velocity: np.ndarray | None = None


def non_realizable_labels(scenario: Scenario) -> list[str]:
    """What in this scenario could not be built without velocity measurement."""
    labels = []
    uses_observer = ctl.CONTROLLERS[scenario.controller.type].uses_observer
    observer = obsmod.OBSERVERS[scenario.observer.type]
    if not observer.realizable and uses_observer:
        labels.append(f"{observer.summary} (observer.type: {scenario.observer.type}): "
                      "measures what the paper does not")  # fmt: skip
    if (
        scenario.controller.type in ctl.NOMINAL_MODEL
        and scenario.controller.nominal_load == "switched"
    ):
        labels.append("the controller is told the active load σ (nominal_load: switched): oracle")
    return labels


def build_system(scenario: Scenario) -> System:
    """Assemble a scenario's parts, each built by its own concept (raises InputError for an
    unusable P or initial state)."""
    n = scenario.robot.joints
    plant = build_plant(scenario)
    trajectory = build_trajectory(scenario)
    p_check = resolve_P(scenario) if scenario.controller.type in ctl.NEEDS_P else None
    P = p_check.P if p_check is not None else np.eye(2 * n)
    q0 = np.asarray(scenario.initial.q, dtype=float)
    dq0 = (
        np.zeros(n) if scenario.initial.dq is None else np.asarray(scenario.initial.dq, dtype=float)
    )
    qd0, dqd0 = trajectory.initial()
    worst = float(np.abs(q0 - qd0).max())
    if worst > scenario.simulation.error_bound:
        raise InputError(
            f"initial.q: the initial error max |q_j(0) − q_d,j(0)| = {worst:.4g} rad already "
            f"exceeds simulation.error_bound = {scenario.simulation.error_bound:g} rad"
        )
    m = plant.n_theta
    x0 = np.concatenate([
        q0, dq0,
        obsmod.initial_state(scenario, q0 - qd0, dq0 - dqd0),
        ctl.initial_state(scenario, m, q0, dq0, plant, qd0=qd0),
    ]).astype(float)  # fmt: skip
    expected = state_size(n, m, scenario.observer.type, scenario.controller.type)
    if x0.size != expected:  # pragma: no cover - a registry entry's bug, caught by the contracts
        raise ValueError(f"initial state of length {x0.size}, the state table says {expected}")
    return System(
        plant,
        trajectory,
        build_disturbance(scenario),
        obsmod.build_observer(scenario),
        ctl.build_controller(scenario, P),
        build_switching(scenario),
        x0,
        P,
        p_check,
        build_sensing(scenario),
    )


def reseeded_system(system: System, scenario: Scenario) -> System:
    """``system`` built for another ``switching.seed``: ``build_system(scenario)`` when
    ``scenario`` differs from the system's own only in its seed and name. The switching signal
    and the sensing noise are the only parts drawn from the seed; every other part is shared."""
    return system._replace(switching=build_switching(scenario), sensing=build_sensing(scenario))


def kernel_model_id(plant: Plant) -> int:
    """The model id the kernel compiles for ``plant``: a serial chain whose generated code is
    loaded in this process runs its model's generated id (the variant holds only the calls into
    that code, robtrack.models.ModelSpec.generated_id), every other plant its own id."""
    if plant.chain is None:
        return plant.model_id
    from robtrack.compiled.chain_code import addresses
    from robtrack.models import MODELS

    spec = next(s for s in MODELS.values() if s.model_id == plant.model_id)
    if spec.generated_id is None or addresses(plant.chain) is None:
        return plant.model_id
    return spec.generated_id


def kernel_variant(system: System) -> tuple[int, int, int, int, int, int]:
    """The compile-time constants of the kernel this system runs on (one compile each)."""
    plant = system.plant
    n = plant.alpha.shape[1] // 3
    mode = IDEAL if system.sensing is None else system.sensing.mode
    return (n, plant.n_theta, kernel_model_id(plant), system.observer.kind,
            system.controller.kind, mode)  # fmt: skip


def divergence_bounds(scenario: Scenario) -> np.ndarray:
    """The kernel's divergence bounds, in the order of
    :data:`robtrack.compiled.kernel.BOUND_NAMES`."""
    from robtrack.compiled.kernel import BOUND_NAMES

    sim = scenario.simulation
    return np.array([getattr(sim, f"{name}_bound") for name in BOUND_NAMES], dtype=float)


#: per bound: the recorded quantity it judges, its label and units (for the divergence detail)
_BOUND_QUANTITIES = {
    "position": ("q", "|q_{j}|", "rad"),
    "error": ("e", "|e_{j}|", "rad"),
    "torque": ("tau", "|tau_{j}|", "N*m"),
}


def describe_divergence(reason: str, trace: Trace, scenario: Scenario, t_end: float) -> str:
    """The violated bound in words, from the trace's last sample (the violating instant at
    ``t_end`` [s], recorded for every reason but a non-finite state)."""
    sim = scenario.simulation
    if reason == "non_finite":
        return f"the state became non-finite (NaN or infinity) at t = {t_end:.4f} s"
    if reason == "mass_not_pd":
        return f"the mass matrix M(q) stopped being positive definite at t = {t_end:.4f} s"
    if reason == "estimate":
        value = float(trace.estimate[-1])
        return (f"|estimate| = {abs(value):.4g} > estimate_bound = {sim.estimate_bound:g} "
                f"at t = {t_end:.4f} s")  # fmt: skip
    name, label, units = _BOUND_QUANTITIES[reason]
    values = np.abs(getattr(trace, name)[-1])
    bound = getattr(sim, f"{reason}_bound")
    j = int(np.argmax(values))
    return (f"{label.format(j=j + 1)} = {values[j]:.4g} {units} > {reason}_bound = {bound:g} "
            f"at t = {t_end:.4f} s")  # fmt: skip


def controller_states(
    spec: ctl.ControllerSpec, states: np.ndarray, part: dict[str, slice], n: int, m: int
) -> tuple[np.ndarray | None, list[str]]:
    """The recorded states of the controller's own besides a scalar estimate (None if none),
    and their labels with units ("eso_position_1 [rad]")."""
    import re

    columns, labels = [], []
    for segment in spec.states:
        values = states[:, part[segment.name]]
        if segment.name == spec.estimate and values.shape[1] == 1:
            continue  # the trace's estimate
        unit = re.search(r"\[([^\]]+)\]", segment.holds)
        for k in range(values.shape[1]):
            suffix = f"_{k + 1}" if values.shape[1] > 1 else ""
            labels.append(f"{segment.name}{suffix} [{unit.group(1) if unit else '1'}]")
            columns.append(values[:, k])
    return (np.column_stack(columns) if columns else None), labels


def _model_code(plant: Plant) -> str | None:
    """What computes a serial chain's dynamics (robtrack.compiled.chain_code.describe); None
    otherwise."""
    if plant.chain is None:
        return None
    from robtrack.compiled.chain_code import describe

    return describe(plant.chain)


def simulate(
    scenario: Scenario,
    system: System | None = None,
    scenario_yaml: bool = True,
    watch: Callable[[np.ndarray], None] | None = None,
) -> SimulationResult:
    """Run one scenario and return its trace (partial if it diverged).

    ``watch``: handed the generated C kernel's time buffer before the run, to show how far it
    is (:class:`robtrack.run_progress.RunWatch`; not called for numba's kernel).

    The run stops at the first instant that passes one of the scenario's divergence bounds
    (``simulation.*_bound``); the trace then ends with that instant and says why. The trace
    holds the resolved scenario's YAML text unless ``scenario_yaml=False`` (a sharded sweep's
    runs, which write no scenario.yaml: the dump costs as much as a 1 s run's kernel).
    """
    from robtrack.compiled import c_kernel
    from robtrack.compiled.kernel import DIVERGENCE_REASONS, entry_point

    system = build_system(scenario) if system is None else system
    sim = scenario.simulation
    n = scenario.robot.joints
    m = system.plant.n_theta
    part = state_slices(n, m, scenario.observer.type, scenario.controller.type)
    lay, par, w = pack(
        system.plant, system.trajectory, system.disturbance, system.observer, system.controller,
        system.x0.size, system.sensing,
    )  # fmt: skip
    sw = system.switching
    variant = kernel_variant(system)
    if variant[2] != system.plant.model_id:  # generated code: its addresses must be in w
        from robtrack.compiled.layout import scratch_offsets_of
        from robtrack.models.serial_chain import code_start

        if not w[scratch_offsets_of(n, m).MODEL_AUX + code_start(n)] > 0.0:  # pragma: no cover
            raise RuntimeError("the kernel runs generated code whose address is not packed")
    kernel_args = (
        system.x0, sim.dt, sim.n_steps, sim.stride, sw.initial_load, sw.switch_steps,
        sw.switch_loads, lay, par, w, divergence_bounds(scenario),
    )  # fmt: skip
    from robtrack.compiled._state import state_offsets_of

    if state_offsets_of(*variant[:2], *variant[3:5]).DIM != system.x0.size:
        # the compiled layout must be the registry's, or the kernel writes outside its arrays
        raise RuntimeError(
            "the compiled state layout differs from the registries' (an entry changed after "
            "the dispatch was imported in this process, or two share an id)"
        )
    # generated C where the variant has it (compiled in 1–3 s), else numba's kernel;
    # either is compiled or loaded here, outside the timing
    compiled = c_kernel.load(variant)
    kernel = c_kernel.runner(compiled, watch) if compiled else entry_point(kernel_args, variant)
    start = _time.perf_counter()
    times, states, q_d, tau, omega, sigma, steps, reason_code = kernel(*kernel_args, *variant)
    wall = _time.perf_counter() - start
    desired_velocity = kernel.desired_velocity if compiled else None
    t_end = steps * sim.dt
    diverged = reason_code != 0
    spec = ctl.CONTROLLERS[scenario.controller.type]
    estimate = np.zeros(times.size)
    if spec.estimate is not None:
        values = states[:, part[spec.estimate]]
        # a vector estimate (a parameter vector) is recorded by its largest |component|, the
        # quantity simulation.estimate_bound judges; its components are in controller_state
        estimate = values[:, 0] if values.shape[1] == 1 else np.abs(values).max(axis=1)
    own, labels = controller_states(spec, states, part, n, m)
    reached = sw.switch_steps <= steps
    trace = Trace(
        time=times,
        q=states[:, part["q"]],
        dq=states[:, part["dq"]],
        q_d=q_d,
        e=states[:, part["q"]] - q_d,
        e_hat=states[:, part["e_hat"]],
        de_hat=states[:, part["de_hat"]],
        tau=tau,
        omega=omega,
        sigma=sigma,
        estimate=estimate,
        switch_times=sw.switching_times(sim.dt)[reached],
        switch_loads=sw.switch_loads[reached].copy(),
        scenario_yaml=scenario.to_yaml() if scenario_yaml else "",
        robtrack_version=__version__,
        created=datetime.now(UTC).isoformat(timespec="seconds"),
        P=system.P,
        non_realizable=non_realizable_labels(scenario),
        notes=run_notes(scenario, system.p_check),
        diverged=diverged,
        provenance=run_provenance(
            model_code=_model_code(system.plant), kernel=c_kernel.provenance(variant)
        ),
        controller_state=own,
        controller_state_names=labels,
        joint_names=None if system.plant.chain is None else
        [joint.name for joint in system.plant.chain.joints],
        joint_kinds=None if system.plant.chain is None else
        [joint.kind for joint in system.plant.chain.joints],
    )  # fmt: skip
    if diverged:
        trace.divergence_reason = DIVERGENCE_REASONS[int(reason_code)]
        trace.divergence_time = float(t_end)
        trace.divergence_detail = describe_divergence(
            trace.divergence_reason, trace, scenario, float(t_end)
        )
    return SimulationResult(trace, int(steps), diverged, float(t_end), wall, system,
                            desired_velocity)  # fmt: skip
