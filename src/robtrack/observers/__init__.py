"""Velocity observers, one registry entry each.

An observer is a module of this package with two compiled functions,

- ``velocity(par, prm, w, x, n, m)``: the velocity-error estimate ŝ [rad/s] the controller
  uses, into the scratch's ``S_HAT``, from its states at ``w[x …]`` (and the measured error e in
  the scratch's ``E``);
- ``rhs(par, prm, w, x, dx, n, m)``: its states' time derivative into ``w[dx …]``, evaluated
  after the plant (the scratch holds e, ė, q̈ and q̈_d then);

- ``sample(par, prm, w, x, n, m)``: under sampled control (``control.period``), its states
  advanced by one period in place, with the measured error held over it (its discretisation);

``build_params(observer, n)`` (its constants from the scenario's ``observer`` section, read at
``par[prm …]``), ``sampled_params(observer, n, period)`` (the constants ``sample`` reads),
``initial_state(observer, n, e0, de0)``; and one entry in :data:`OBSERVERS`.
The compiled dispatch, ``robtrack.compiled._observer_dispatch``, is rendered from the registry at
first import (:mod:`robtrack.compiled._generated`).

This module compiles nothing, so that validating a scenario does not load numba.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from robtrack.compiled.abi import Segment
from robtrack.plugins import AUTO_ID, register
from robtrack.tunable import Tunable


@dataclass(frozen=True, kw_only=True)
class ObserverSpec:
    """One observer: its module, states, whether it is realizable, and its compiled branch
    ``kind`` (assigned by the registry, robtrack.plugins.assign_ids)."""

    module: str
    summary: str
    states: tuple[Segment, ...]
    kind: int = AUTO_ID
    #: False for a reference that needs what the paper does not measure (the true velocity)
    realizable: bool = True
    #: the keys ``robtrack tune`` searches with a law that uses this observer
    #: (``observer.<key>``)
    tunables: dict[str, Tunable] = field(default_factory=dict)

    def implementation(self) -> ModuleType:
        """The module with ``velocity``, ``rhs``, ``build_params`` and ``initial_state``."""
        name = self.module if "." in self.module else f"robtrack.observers.{self.module}"
        return importlib.import_module(name)


#: ê1, ê2: what both shipped observers keep (the true-velocity reference keeps e, ė exactly, so
#: its recorded states read like an ideal observer's)
_ERROR_STATES = (
    Segment("e_hat", "n", "state", "observer state ê1, estimating e = q − q_d [rad]"),
    Segment("de_hat", "n", "state", "observer state ê2, estimating ė [rad/s]"),
)

#: observer type (a scenario's ``observer.type``) → its definition; the registry
OBSERVERS: dict[str, ObserverSpec] = {
    "none": ObserverSpec(module="true_velocity",
                         summary="true velocity ė (a non-realizable reference)",
                         states=_ERROR_STATES, realizable=False),
    "hgo": ObserverSpec(module="high_gain",
                        summary="the high-gain observer of Remark 1 (eq. 10)",
                        states=_ERROR_STATES,
                        # ε sets the observer's bandwidth (its double pole at −1/ε with the
                        # default κ) and its peaking: the knob ADRC's ω_o is to its ESO. At
                        # 0.5 ms the pole times case 1's RK4 step (0.2 ms) is 0.4, well inside
                        # RK4's stability region (2.78), so a trial's divergence is the loop's
                        tunables={"eps": Tunable(5e-4, 0.05)}),
}  # fmt: skip

# the observers installed packages declare (entry points ``robtrack.observers``)
register("robtrack.observers", OBSERVERS, ObserverSpec, "kind")

#: the kinds of the two shipped observers (for Python callers)
TRUE_VELOCITY = OBSERVERS["none"].kind
HIGH_GAIN = OBSERVERS["hgo"].kind


class ObserverArrays(NamedTuple):
    """Compiled-side observer settings: its kind and its module's ``build_params``."""

    kind: int
    params: np.ndarray


def build_observer(scenario: Any) -> ObserverArrays:
    """The observer's arrays: its kind and its module's ``build_params``."""
    spec = OBSERVERS[scenario.observer.type]
    params = spec.implementation().build_params(scenario.observer, scenario.robot.joints)
    return ObserverArrays(spec.kind, np.ascontiguousarray(params, dtype=float))


def initial_state(scenario: Any, e0: np.ndarray, de0: np.ndarray) -> np.ndarray:
    """The observer's states at t = 0 from the initial error e(0) [rad] and ė(0) [rad/s]."""
    spec = OBSERVERS[scenario.observer.type]
    return spec.implementation().initial_state(scenario.observer, scenario.robot.joints, e0, de0)
