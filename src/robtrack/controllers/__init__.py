"""Control laws, one registry entry each.

Every controller is a module of this package with

- compiled laws ``law(lay, par, w, t, n, m, model, load_index, x, dx)`` that read the scratch
  ``w`` (e, ŝ, q, q_d, q̇_d, q̈_d, see :data:`robtrack.compiled.abi.SCRATCH`) and their constants in
  ``par`` (see :mod:`robtrack.compiled.layout`), write the torque τ [N·m] into the scratch's
  ``TAU`` and the time derivative of the law's own states (at ``w[x …]``) into ``w[dx …]``;
- ``build_params(controller, n)``: the law's constants from the scenario's ``controller``
  section, as one float array (the law reads it at ``par[lay[CTRL_PARAMS] …]``);
- ``initial_state(controller, n, m, q0, dq0, plant)``: its states at t = 0 (a law that needs
  q_d(0) takes it as the keyword ``qd0``; ``plant``: the
  :class:`robtrack.compiled.closed_loop.Plant`, with every load's parameters).

and one entry in :data:`CONTROLLERS` saying which law it is, its states, flags and settings.
The compiled dispatch over the entries, ``robtrack.compiled._controller_dispatch``, is rendered
from them
at first import (:mod:`robtrack.compiled._generated`); ``tests/test_contracts.py``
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
from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from robtrack.compiled.abi import Segment
from robtrack.plugins import AUTO_ID, register
from robtrack.tunable import Tunable


@dataclass(frozen=True)
class Setting:
    """A scenario key of a law's own (``controller.<name>``), with its default.

    Several laws may declare the same key with an equal :class:`Setting` (the paper's three
    laws share theirs); two different declarations of one key are an error.
    """

    default: float | int | str | None
    description: str
    #: the value must be ≥ this (``exclusive``: >); None: any finite number
    minimum: float | None = None
    exclusive: bool = False
    #: the words a text setting may take (None: a number)
    choices: tuple[str, ...] | None = None
    #: a number that may be left unset (null: off), as ``projection``
    optional: bool = False
    #: a number for every column of the full regressor [Y, f(q̇)] (m + 3n: θ, then each
    #: joint's three friction coefficients), or one number for them all
    per_parameter: bool = False


@dataclass(frozen=True, kw_only=True)
class ControllerSpec:
    """One control law.

    Attributes
    ----------
    kind : int
        The compiled dispatch's branch: assigned by the registry (:func:`robtrack.plugins.
        assign_ids`); an entry leaves it at :data:`AUTO_KIND`.
    module : str
        The module of :mod:`robtrack.controllers` that holds the law.
    law : str
        The compiled law's name in that module.
    summary : str
        One line for listings and outputs.
    states : tuple of Segment
        The law's own states, in the closed-loop state after the observer's (size expressions in
        n, m and p = m + 3n as in :mod:`robtrack.compiled.abi`).
    estimate : str or None
        The state judged by ``simulation.estimate_bound`` and recorded as the trace's
        ``estimate`` (None: the law has no adaptive estimate; the trace's is zeros).
    inequality : str or None
        The inequality its P must satisfy, "13" or "24" (None: the law uses no P).
    nominal_model : bool
        Built on a nominal model, so ``controller.nominal_load`` applies.
    settings : dict
        The law's own scenario keys (:class:`Setting`), beyond the keys every law shares
        (``type``, the gains kp and kv, M0, P and its ``lmi``, ``torque_limit`` and
        ``nominal_load``, :class:`robtrack.scenario.SharedController`).
    uses_observer : bool
        Whether the law uses the observer's ŝ (False: it estimates the velocity itself).
    """

    module: str
    law: str
    summary: str
    kind: int = AUTO_ID
    states: tuple[Segment, ...] = ()
    estimate: str | None = None
    inequality: str | None = None
    nominal_model: bool = False
    settings: dict[str, Setting] = field(default_factory=dict)
    uses_observer: bool = True
    #: ``module:function`` of an independent numpy statement of the law, for the contract
    #: tests (a plug-in's; the shipped laws' are in tests/test_contracts.py)
    reference: str | None = None
    #: the keys ``robtrack tune`` searches (robtrack.tuning), each with its range; every law
    #: declares some, so every law is tuned by the same procedure and budget
    tunables: dict[str, Tunable] = field(default_factory=dict)
    #: the one-parameter family a hand tuner turns (the tuning protocol's yardstick,
    #: ``robtrack tune --hand-family``): each key of ``tunables`` here is its scenario value
    #: × s**exponent for one factor s, the rest stay at the scenario's values (a PD's
    #: bandwidth: kp ∝ s², kv ∝ s)
    hand_family: dict[str, float] = field(default_factory=dict)
    #: a check of the scenario's ``controller`` section across the law's settings: the
    #: section → an error message, or None when it is fine (it must not import numba)
    check: Callable[[Any], str | None] | None = None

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


#: the keys of the paper's laws (Theorem 1, Theorem 2 and the PD ablation, which reads the same
#: parameters); defaults: the paper's values
_PAPER_SETTINGS = {
    "gamma": Setting(0.7, "γ of the estimate's law φ̂' = γ ‖Ψᵀz‖", 0.0, True),
    "delta": Setting(0.5, "δ of the boundary layer b(t) = max(δ e^{−υt}, δ0)", 0.0),
    "upsilon": Setting(0.1, "υ of b(t) = max(δ e^{−υt}, δ0) [1/s]", 0.0),
    "rho": Setting(0.7, "ρ of inequality (13) and of Theorem 1's z/(2ρ²)", 0.0, True),
    "r": Setting(0.5, "r of inequality (13) (c = 1/ρ² − 1/r)", 0.0, True),
    "estimate0": Setting(0.7, "φ̂(0) or Ŷ(0)", 0.0),
    "projection": Setting(None, "φ_max: the estimate stops there", 0.0, True, optional=True),
    "leakage": Setting(0.0, "σ-modification: estimate' = γ(‖·‖ − leakage·estimate)", 0.0),
    "e_modification": Setting(0.0, "e-modification σ_e: estimate' = γ(‖·‖ − σ_e ‖z‖ estimate)",
                              0.0),
    "dead_zone": Setting(0.0, "no adaptation while ‖z‖ is below this (0: off)", 0.0),
    "boundary_floor": Setting(0.0, "δ0 in b(t) = max(δ e^{−υt}, δ0)", 0.0),
    "regressor": Setting("estimated", "W at (q, q̇̂, v) or at the desired (q_d, q̇_d, q̈_d)",
                         choices=("estimated", "desired")),
    "linear_gain": Setting("rho", "Theorem 1's z/(2ρ²) or z/(2r)", choices=("rho", "r")),
}  # fmt: skip


#: the gains of v = q̈_d − kp e − kv ŝ, per joint (kp = kv = 12 is the paper's; the laws on the
#: arm's nominal model scale them by M̂, the paper's by M0)
_GAINS = {"kp": Tunable(1.0, 400.0, per_joint=True), "kv": Tunable(1.0, 60.0, per_joint=True)}
#: the nominal inertia's diagonal M0 [kg·m²] (the paper's M0 = I; the case-1 arm's link
#: inertias are 1.3–9.3 kg·m²)
_M0 = {"M0": Tunable(0.1, 20.0, per_joint=True)}
#: the paper's robust term and its boundary layer b(t) = max(δ e^{−υt}, δ0): what sets the
#: law's chattering and robustness, tuned as its designer would (δ0 linear: its default is 0)
_BOUNDARY = {"delta": Tunable(1e-3, 5.0), "upsilon": Tunable(1e-3, 10.0),
             "boundary_floor": Tunable(0.0, 1.0, log=False)}  # fmt: skip
#: Theorem 1's ρ and r (inequality (13) and its linear term z/(2ρ²); P is solved per trial)
_THEOREM1 = {"rho": Tunable(0.1, 5.0), "r": Tunable(0.1, 5.0)}
_PAPER_TUNABLES = {**_GAINS, **_M0, "gamma": Tunable(0.05, 20.0), **_BOUNDARY}
#: a PD loop's bandwidth as one knob: kp ∝ s², kv ∝ s keeps its damping ratio
_BANDWIDTH = {"kp": 2.0, "kv": 1.0}


def _hinf_check(controller: Any) -> str | None:
    """Chen–Lee–Feng's H∞ design needs β < γ_h² (docs/baseline-hinf.md)."""
    c = controller
    if c.gamma_h is not None and not c.beta < c.gamma_h**2:
        return (f"hinf needs beta < gamma_h**2, got beta = {c.beta:g}, "
                f"gamma_h**2 = {c.gamma_h**2:g}")  # fmt: skip
    return None


_ESTIMATE = Segment("estimate", "1", "state", "the adaptive scalar φ̂ (Theorem 1) or Ŷ (Theorem 2)")

#: controller type (a scenario's ``controller.type``) → its definition; the registry
CONTROLLERS: dict[str, ControllerSpec] = {
    "theorem1": ControllerSpec(
        module="paper", law="theorem1", summary="Theorem 1: adaptive H∞ (eqs. 11–12)",
        states=(_ESTIMATE,), estimate="estimate", inequality="13", settings=_PAPER_SETTINGS,
        tunables={**_PAPER_TUNABLES, **_THEOREM1}, hand_family=_BANDWIDTH,
    ),
    "theorem2": ControllerSpec(
        module="paper", law="theorem2", summary="Theorem 2: adaptive bound (22–23)",
        states=(_ESTIMATE,), estimate="estimate", inequality="24", settings=_PAPER_SETTINGS,
        tunables=_PAPER_TUNABLES, hand_family=_BANDWIDTH,
    ),
    "pd": ControllerSpec(
        module="paper", law="pd", summary="PD ablation τ = M0 v, no robust term",
        settings=_PAPER_SETTINGS, tunables={**_GAINS, **_M0}, hand_family=_BANDWIDTH,
    ),
    "hinf": ControllerSpec(
        module="nominal", law="hinf",
        summary="Chen–Lee–Feng 1994 H∞ tracking (ref 25)", nominal_model=True,
        settings={"beta": Setting(0.01, "the gain 1/β of −(ė + e)/β", 0.0, True),
                  "gamma_h": Setting(None, "attenuation level γ_h (null: ∞)", 0.0, True,
                                     optional=True),
                  "hinf_rate": Setting(1.0, "λ = T11⁻¹T12 (1: the simplified form Q1 = Q2, "
                                       "Q12 = 0) [1/s]", 0.0, True)},
        check=_hinf_check,
        tunables={"beta": Tunable(1e-3, 1.0), "hinf_rate": Tunable(0.1, 30.0)},
        # the gain 1/β and the rate λ of the error's dynamics together
        hand_family={"beta": -1.0, "hinf_rate": 1.0},
    ),
    "computed_torque": ControllerSpec(
        module="nominal", law="computed_torque",
        summary="computed torque on a nominal model", nominal_model=True, tunables=_GAINS,
        hand_family=_BANDWIDTH,
    ),
    "adrc": ControllerSpec(
        module="adrc", law="adrc",
        summary="linear ADRC: an extended state observer per joint (Gao 2003)",
        states=(Segment("eso_position", "n", "state", "ESO z1, estimating q [rad]"),
                Segment("eso_velocity", "n", "state", "ESO z2, estimating q̇ [rad/s]"),
                Segment("eso_disturbance", "n", "state",
                        "ESO z3, estimating the lumped rest f of q̈ = f + b0 τ [rad/s²]")),
        nominal_model=True,
        settings={"omega_o": Setting(60.0, "ESO bandwidth ω_o [rad/s]", 0.0, True),
                  "omega_c": Setting(10.0, "controller bandwidth ω_c [rad/s]", 0.0, True)},
        tunables={"omega_o": Tunable(5.0, 300.0), "omega_c": Tunable(1.0, 60.0)},
        # Gao 2003's one-knob bandwidth tuning: ω_o a fixed multiple of ω_c
        hand_family={"omega_o": 1.0, "omega_c": 1.0},
        uses_observer=False,
    ),
    "pd_gravity_dirty": ControllerSpec(
        module="pd_gravity", law="pd_gravity_dirty",
        summary="PD + gravity with a dirty-derivative velocity",
        states=(Segment("position_filter", "n", "state",
                        "χ of the dirty derivative ϑ = a (q − χ) [rad]"),),
        nominal_model=True,
        settings={"dirty_pole": Setting(50.0, "a of ϑ = a s/(s + a) q [rad/s]",
                                        0.0, True)},
        tunables={**_GAINS, **_M0, "dirty_pole": Tunable(5.0, 500.0)}, hand_family=_BANDWIDTH,
        uses_observer=False,
    ),
    "slotine_li": ControllerSpec(
        module="slotine_li", law="slotine_li",
        summary="Slotine–Li adaptive, on the observer's velocity",
        states=(Segment("theta_hat", "p", "state",
                        "θ̂, the estimate of φ = [θ; α] (rigid-body and friction) [1]"),),
        estimate="theta_hat", nominal_model=True,
        settings={"slotine_lambda": Setting(5.0, "Λ of q̇_r = q̇_d − Λ e [1/s]", 0.0, True),
                  "slotine_kd": Setting(20.0, "K_D of τ = W_r θ̂ − K_D s [N·m·s/rad]", 0.0,
                                        True),
                  "slotine_gamma": Setting(1.0, "Γ of θ̂' = −Γ W_rᵀ s", 0.0, True)},
        tunables={"slotine_lambda": Tunable(0.5, 50.0), "slotine_kd": Tunable(1.0, 500.0),
                  "slotine_gamma": Tunable(0.01, 100.0)},
        hand_family={"slotine_lambda": 1.0, "slotine_kd": 1.0},  # Λ and K_D together
    ),
    "dcal": ControllerSpec(
        module="dcal", law="dcal",
        summary="DCAL without velocity measurements (Burg, Dawson & Vedagarbha 1997)",
        states=(Segment("dcal_filter", "n", "state",
                        "p of the filter e_f = −K (q_d − q) + p [rad]"),
                Segment("dcal_integral", "p", "state",
                        "ζ = Γ z, θ̂ less its error part: θ̂ = ζ + Γ Y_dᵀ (q_d − q) [1]")),
        estimate="dcal_integral", nominal_model=True,
        settings={"dcal_k": Setting(250.0, "K of the filter and of τ = Y_d θ̂ − K e_f + ẽ",
                                    0.0, True),
                  "dcal_gamma": Setting(1.0, "Γ of θ̂ = Γ (z + Y_dᵀ ẽ): one value (on θ's "
                                        "and the viscous columns, 0 on the Coulomb and "
                                        "Stribeck ones), or one per column of [Y, f] (θ, then "
                                        "α per joint)", 0.0, per_parameter=True)},
        tunables={"dcal_k": Tunable(1.0, 1000.0), "dcal_gamma": Tunable(0.01, 100.0)},
        hand_family={"dcal_k": 1.0},
        uses_observer=False,
    ),
    "gsopd": ControllerSpec(
        module="gsopd", law="gsopd",
        summary="saturated output-feedback PD with a nonlinear filter (IFAC 2020)",
        states=(Segment("gsopd_filter", "n", "state",
                        "q_c of the filter r = q_c − K0 e [rad/s]"),),
        nominal_model=True,
        settings={"gsopd_k0": Setting(45.0, "K0 of r = q_c − K0 e [1/s]", 0.0, True),
                  "gsopd_k1": Setting(40.0, "K1 of q_c' = −α K0 tanh e − (α K0 + K1) r [1/s]",
                                      0.0, True),
                  "gsopd_alpha": Setting(0.03, "α of q_c' = −α K0 tanh e − (α K0 + K1) r",
                                         0.0, True)},
        tunables={"kp": Tunable(1.0, 400.0, per_joint=True),
                  "kv": Tunable(0.5, 100.0, per_joint=True),
                  "gsopd_k0": Tunable(1.0, 300.0), "gsopd_k1": Tunable(1.0, 300.0),
                  "gsopd_alpha": Tunable(0.001, 1.0)},
        hand_family=_BANDWIDTH,
        uses_observer=False,
    ),
    "loria": ControllerSpec(
        module="loria", law="loria",
        summary="Loría 2016: PD+ on a dirty derivative, no observer",
        states=(Segment("loria_filter", "n", "state",
                        "q_c of the dirty derivative ϑ = q_c + b e [rad/s]"),),
        nominal_model=True,
        settings={"loria_a": Setting(1.5, "a of q_c' = −a (q_c + b e) [1/s]", 0.0, True),
                  "loria_b": Setting(2.0, "b of ϑ = q_c + b e [1/s]", 0.0, True)},
        tunables={"kp": Tunable(1.0, 400.0, per_joint=True),
                  "kv": Tunable(0.5, 100.0, per_joint=True),
                  "loria_a": Tunable(0.1, 300.0), "loria_b": Tunable(0.1, 300.0)},
        hand_family=_BANDWIDTH,
        uses_observer=False,
    ),
}  # fmt: skip

#: an entry's kind before the registry numbers it (robtrack.plugins.assign_ids)
AUTO_KIND = AUTO_ID


# the laws installed packages declare (entry points ``robtrack.controllers``); then every entry
# is numbered in order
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


def build_controller(scenario: Any, P: np.ndarray) -> ControllerArrays:
    """The controller's arrays: the shared gains, M0 and P's blocks, and the law's own params."""
    from robtrack.lmi.checks import as_matrix

    c = scenario.controller
    n = scenario.robot.joints
    spec = CONTROLLERS[c.type]
    M0 = np.eye(n) if c.M0 == "identity" else as_matrix(c.M0, n)
    contiguous = np.ascontiguousarray
    return ControllerArrays(
        spec.kind,
        contiguous(spec.implementation().build_params(c, n), dtype=float),
        contiguous(as_matrix(c.kp, n)),
        contiguous(as_matrix(c.kv, n)),
        contiguous(M0),
        contiguous(np.linalg.inv(M0)),
        contiguous(P[n:, :n]),
        contiguous(P[n:, n:]),
    )


def initial_state(
    scenario: Any, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any,
    qd0: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """The law's own states at t = 0 (none for a law without states; otherwise its module's
    ``initial_state``, given q_d(0) [rad] as ``qd0`` too when it takes that keyword)."""
    import inspect

    spec = CONTROLLERS[scenario.controller.type]
    if not spec.states:
        return np.zeros(0)
    n = scenario.robot.joints
    build = spec.implementation().initial_state
    if "qd0" in inspect.signature(build).parameters:
        reference = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float)
        return build(scenario.controller, n, m, q0, dq0, plant, qd0=reference)
    return build(scenario.controller, n, m, q0, dq0, plant)


def __getattr__(name: str) -> Any:
    if name in _VIEWS:
        return _VIEWS[name]()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
