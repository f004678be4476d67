"""Control laws, one registry entry each.

Every controller is a module of this package with

- compiled laws ``law(lay, par, w, t, n, m, model, load_index, x, dx)`` that read the scratch
  ``w`` (e, ŝ, q, q_d, q̇_d, q̈_d, see :data:`robtrack.segments.SCRATCH`) and their constants in
  ``par`` (see :mod:`robtrack.layout`), write the torque τ [N·m] into the scratch's ``TAU`` and
  the time derivative of the law's own states (at ``w[x …]``) into ``w[dx …]``;
- ``build_params(controller, n)``: the law's constants from the scenario's ``controller``
  section, as one float array (the law reads it at ``par[lay[CTRL_PARAMS] …]``);
- ``initial_state(controller, n, m, q0, dq0, plant)``: its states at t = 0 (``plant``: the
  :class:`robtrack.closed_loop.Plant`, with every load's parameters).

and one entry in :data:`CONTROLLERS` saying which law it is, its states, flags and settings.
The compiled dispatch over the entries, ``robtrack._controller_dispatch``, is rendered from them
at first import (:mod:`robtrack._generated`); ``tests/test_contracts.py``
asks for an independent numpy statement of every registered law.

This module itself compiles nothing, so that validating a scenario does not load numba.

Shipped laws (see ``docs/control-law.md`` and ``docs/baseline-hinf.md``):

- :mod:`~robtrack.controllers.paper`: the realizable Theorem 1 and Theorem 2 laws, and the PD
  ablation;
- :mod:`~robtrack.controllers.nominal`: the Chen–Lee–Feng H∞ law (the stand-in for ref 25) and
  computed torque, both on a nominal model.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from robtrack.plugins import AUTO_ID, register
from robtrack.segments import Segment


@dataclass(frozen=True)
class Setting:
    """A scenario key of one controller's own (``controller.<name>``), with its default."""

    default: float | int | str | None
    description: str
    #: the value must be ≥ this (``exclusive``: >); None: any finite number
    minimum: float | None = None
    exclusive: bool = False


@dataclass(frozen=True)
class ControllerSpec:
    """One control law.

    Attributes
    ----------
    kind : int
        The compiled dispatch's branch (unique).
    module : str
        The module of :mod:`robtrack.controllers` that holds the law.
    law : str
        The compiled law's name in that module.
    summary : str
        One line for listings and outputs.
    states : tuple of Segment
        The law's own states, in the closed-loop state after the observer's (size expressions in
        n, m and p = m + 3n as in :mod:`robtrack.segments`).
    estimate : str or None
        The state judged by ``simulation.estimate_bound`` and recorded as the trace's
        ``estimate`` (None: the law has no adaptive estimate; the trace's is zeros).
    inequality : str or None
        The inequality its P must satisfy, "13" or "24" (None: the law uses no P).
    nominal_model : bool
        Built on a nominal model, so ``controller.nominal_load`` applies.
    settings : dict
        The law's own scenario keys beyond the shared ones of :class:`robtrack.scenario.Controller`.
    uses_observer : bool
        Whether the law uses the observer's ŝ (False: it estimates the velocity itself).
    """

    kind: int
    module: str
    law: str
    summary: str
    states: tuple[Segment, ...] = ()
    estimate: str | None = None
    inequality: str | None = None
    nominal_model: bool = False
    settings: dict[str, Setting] = field(default_factory=dict)
    uses_observer: bool = True
    #: ``module:function`` of an independent numpy statement of the law, for the contract
    #: tests (a plug-in's; the shipped laws' are in tests/test_contracts.py)
    reference: str | None = None

    @property
    def adaptive(self) -> bool:
        """Whether the law carries an adaptive estimate."""
        return self.estimate is not None

    @property
    def needs_P(self) -> bool:
        return self.inequality is not None

    def implementation(self) -> ModuleType:
        """The module with the law, ``build_params`` and ``initial_state`` (loads numba): a
        module of this package by its short name, or any module by its full name (a plug-in's)."""
        name = self.module if "." in self.module else f"robtrack.controllers.{self.module}"
        return importlib.import_module(name)


_ESTIMATE = Segment("estimate", "1", "state", "the adaptive scalar φ̂ (Theorem 1) or Ŷ (Theorem 2)")

#: controller type (a scenario's ``controller.type``) → its definition; the registry
CONTROLLERS: dict[str, ControllerSpec] = {
    "theorem1": ControllerSpec(
        kind=1, module="paper", law="theorem1", summary="Theorem 1: adaptive H∞ (eqs. 11–12)",
        states=(_ESTIMATE,), estimate="estimate", inequality="13",
    ),
    "theorem2": ControllerSpec(
        kind=2, module="paper", law="theorem2", summary="Theorem 2: adaptive bound (22–23)",
        states=(_ESTIMATE,), estimate="estimate", inequality="24",
    ),
    "pd": ControllerSpec(
        kind=0, module="paper", law="pd", summary="PD ablation τ = M0 v, no robust term",
    ),
    "hinf": ControllerSpec(
        kind=3, module="nominal", law="hinf",
        summary="Chen–Lee–Feng 1994 H∞ tracking (ref 25)", nominal_model=True,
    ),
    "computed_torque": ControllerSpec(
        kind=4, module="nominal", law="computed_torque",
        summary="computed torque on a nominal model", nominal_model=True,
    ),
    "adrc": ControllerSpec(
        kind=5, module="adrc", law="adrc",
        summary="linear ADRC: an extended state observer per joint (Gao 2003)",
        states=(Segment("eso_position", "n", "state", "ESO z1, estimating q [rad]"),
                Segment("eso_velocity", "n", "state", "ESO z2, estimating q̇ [rad/s]"),
                Segment("eso_disturbance", "n", "state",
                        "ESO z3, estimating the lumped rest f of q̈ = f + b0 τ [rad/s²]")),
        nominal_model=True,
        settings={"omega_o": Setting(60.0, "ESO bandwidth ω_o [rad/s]", 0.0, True),
                  "omega_c": Setting(10.0, "controller bandwidth ω_c [rad/s]", 0.0, True)},
        uses_observer=False,
    ),
    "pd_gravity_dirty": ControllerSpec(
        kind=6, module="pd_gravity", law="pd_gravity_dirty",
        summary="PD + gravity with a dirty-derivative velocity",
        states=(Segment("position_filter", "n", "state",
                        "χ of the dirty derivative ϑ = a (q − χ) [rad]"),),
        nominal_model=True,
        settings={"dirty_pole": Setting(50.0, "a of ϑ = a s/(s + a) q [rad/s]",
                                        0.0, True)},
        uses_observer=False,
    ),
    "slotine_li": ControllerSpec(
        kind=7, module="slotine_li", law="slotine_li",
        summary="Slotine–Li adaptive, on the observer's velocity",
        states=(Segment("theta_hat", "p", "state",
                        "θ̂, the estimate of φ = [θ; α] (rigid-body and friction) [1]"),),
        estimate="theta_hat", nominal_model=True,
        settings={"slotine_lambda": Setting(5.0, "Λ of q̇_r = q̇_d − Λ e [1/s]", 0.0, True),
                  "slotine_kd": Setting(20.0, "K_D of τ = W_r θ̂ − K_D s [N·m·s/rad]", 0.0,
                                        True),
                  "slotine_gamma": Setting(1.0, "Γ of θ̂' = −Γ W_rᵀ s", 0.0, True)},
    ),
}  # fmt: skip

#: what a plug-in gives as its kind: robtrack assigns the next free one (robtrack.plugins)
AUTO_KIND = AUTO_ID


# the laws installed packages declare (entry points ``robtrack.controllers``), each with the
# next free kind
register("robtrack.controllers", CONTROLLERS, ControllerSpec, "kind")

#: derived views of the registry (computed on access, so an entry added later is in them):
#: ``CONTROLLER_KINDS`` (type → kind), ``NOMINAL_MODEL``, ``ADAPTIVE``, ``NEEDS_P`` (sets of types)
_VIEWS = {
    "CONTROLLER_KINDS": lambda: {name: spec.kind for name, spec in CONTROLLERS.items()},
    "NOMINAL_MODEL": lambda: frozenset(n for n, s in CONTROLLERS.items() if s.nominal_model),
    "ADAPTIVE": lambda: frozenset(n for n, s in CONTROLLERS.items() if s.adaptive),
    "NEEDS_P": lambda: frozenset(n for n, s in CONTROLLERS.items() if s.needs_P),
}


class ControllerArrays(NamedTuple):
    """Compiled-side controller settings (all arrays float64, C-contiguous).

    The gains, M0 and P's blocks are shared by the laws that use them; ``params`` is the law's
    own (its module's ``build_params``).
    """

    kind: int
    params: np.ndarray  # the law's own constants
    kp: np.ndarray  # (n, n)
    kv: np.ndarray  # (n, n)
    M0: np.ndarray  # (n, n)
    M0_inv: np.ndarray  # (n, n)
    P21: np.ndarray  # (n, n), the lower-left block of P: z = P21 e + P22 ŝ
    P22: np.ndarray  # (n, n)


def __getattr__(name: str) -> Any:
    if name in _VIEWS:
        return _VIEWS[name]()
    # the compiled pieces load numba: only on first use
    if name in ("control_law", "evaluate_control_law"):
        from robtrack.controllers import evaluate

        return getattr(evaluate, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
