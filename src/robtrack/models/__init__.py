"""Robot models robtrack can simulate.

Each model is a module with a Python function ``theta_from_load`` (one load's physical
parameters → θ) and four compiled functions that read and write the flat scratch array ``w`` at
integer offsets (n joints, matrices row-major):

- ``inertia(w, q, theta, out, n, aux)``: M(q) (n × n) at ``out``;
- ``coriolis(w, q, dq, theta, out, n, aux)``: C(q, q̇) (n × n) at ``out``;
- ``gravity(w, q, theta, out, n, aux)``: G(q) (n) at ``out``;
- ``regressor(w, q, dq, ddq, out, n, row_stride, aux)``: the m columns of Y(q, q̇, q̈), with
  Y θ = M q̈ + C q̇ + G, into rows of length ``row_stride`` starting at ``out``;

and ``AUX_SIZE``, the scratch at ``aux`` (at most
:data:`robtrack.compiled.dynamics.MODEL_AUX_SIZE`) the
functions may keep between calls, e.g. trigonometric terms of q (initially NaN). A model may
also define ``coriolis_subtract(w, q, dq, theta, cor, rhs, n, aux)`` (w[rhs …] −= C q̇) when
C q̇ is cheaper than C; the generated dispatch falls back to ``coriolis`` and a product.

``serial_chain`` is different: one compiled model for any serial robot, whose kinematics come
from a description (URDF or DH table, :mod:`robtrack.chain`) and sit in its ``aux``; its loads
are payloads.

To add a robot: write its module and register it in :data:`MODELS` (one entry, with an id of
its own); the compiled dispatch, ``robtrack.compiled._model_dispatch``, is rendered from the
registry at first import (:mod:`robtrack.compiled._generated`). The contract tests in
``tests/test_contracts.py`` then ask for an independent numpy reference of the model. The
simulator and the controllers never name a model.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from robtrack.plugins import AUTO_ID, assign_ids, register

# This module imports no model: they are compiled (numba), and validating a scenario must not
# load numba (an invalid input is refused before anything heavy is imported). Each entry names
# its module, imported on first use of ``ModelSpec.module``.


@dataclass(frozen=True, kw_only=True)
class ModelSpec:
    """What the Python side needs to know about one robot model.

    Attributes
    ----------
    name : str
        The scenario's ``robot.model``.
    model_id : int
        The integer the compiled dispatch in :mod:`robtrack.compiled.dynamics` switches on:
        assigned by the registry (:func:`robtrack.plugins.assign_ids`); an entry leaves it at
        :data:`AUTO_MODEL_ID`.
    load_fields : tuple of str
        The per-load fields a scenario gives (besides the friction ``alpha``).
    joints : callable
        Load mapping → number of joints n.
    module_name : str
        The module with ``theta_from_load`` and the compiled ``inertia``, ``coriolis``,
        ``gravity`` and ``regressor`` (imported by :attr:`module` on first use).
    vector_fields : frozenset of str
        The load fields that are lists (one value per joint); the others are single numbers.
    zero_allowed : frozenset of str
        The load fields that may be 0 (gravity); every other one must be > 0.
    described : bool
        True for a model built from ``robot.description`` (a :class:`robtrack.chain.Chain`):
        θ comes from the chain and the load's optional ``payload``, not from ``theta_from_load``.
    parameters : callable or None
        Load mapping → the number m of rigid-body parameters θ, without importing the model
        (so that validation can size a law's per-parameter setting); None for a described model
        (m = 11 n, robtrack.models.serial_chain).
    generated_code : bool
        Whether the module has generated code (``<function>_generated`` in place of
        ``<function>`` where it has one), compiled under an id of its own, :attr:`generated_id`
        (assigned by the registry, after every model's id): a variant then holds only the calls
        into that code, not the generic model as well.
    """

    name: str
    load_fields: tuple[str, ...]
    joints: Callable[[Mapping[str, object]], int]
    module_name: str
    parameters: Callable[[Mapping[str, object]], int] | None = None
    vector_fields: frozenset[str] = frozenset()
    zero_allowed: frozenset[str] = frozenset()
    described: bool = False
    generated_code: bool = False
    model_id: int = AUTO_ID
    generated_id: int | None = None

    @property
    def module(self) -> ModuleType:
        """The model's module (importing it loads numba)."""
        return importlib.import_module(self.module_name)

    def theta_from_load(self, load: Mapping[str, object]) -> np.ndarray:
        """Load mapping → rigid-body parameter vector θ (the module's ``theta_from_load``)."""
        return self.module.theta_from_load(load)


MODELS: dict[str, ModelSpec] = {
    "planar2": ModelSpec(
        name="planar2",
        load_fields=("m1", "r1", "l1", "m2", "r2"),
        joints=lambda load: 2,
        parameters=lambda load: 3,
        module_name="robtrack.models.planar2",
    ),
    "point_masses": ModelSpec(
        name="point_masses",
        load_fields=("masses",),
        joints=lambda load: len(load["masses"]),  # type: ignore[arg-type]
        parameters=lambda load: len(load["masses"]),  # type: ignore[arg-type]
        module_name="robtrack.models.point_masses",
        vector_fields=frozenset({"masses"}),
    ),
    "chen1994": ModelSpec(
        name="chen1994",
        load_fields=("m1", "m2", "l1", "l2", "g"),
        joints=lambda load: 2,
        parameters=lambda load: 5,
        module_name="robtrack.models.chen1994",
        zero_allowed=frozenset({"g"}),
    ),
    "serial_chain": ModelSpec(
        name="serial_chain",
        load_fields=(),
        joints=lambda load: 0,  # n comes from the chain
        module_name="robtrack.models.serial_chain",  # θ comes from robtrack.chain.Chain.theta
        described=True,
        generated_code=True,
    ),
    "relative2": ModelSpec(
        name="relative2",
        load_fields=("p1", "p2", "p3"),
        joints=lambda load: 2,
        parameters=lambda load: 3,
        module_name="robtrack.models.relative2",
    ),
    "relative2_gravity": ModelSpec(
        name="relative2_gravity",
        load_fields=("p1", "p2", "p3", "p4", "p5", "p6"),
        joints=lambda load: 2,
        parameters=lambda load: 6,
        module_name="robtrack.models.relative2_gravity",
        zero_allowed=frozenset({"p5", "p6"}),
    ),
}


#: an entry's model id before the registry numbers it (robtrack.plugins.assign_ids)
AUTO_MODEL_ID = AUTO_ID
# the models installed packages declare (entry points ``robtrack.models``); then every entry is
# numbered in order, and the generated codes after all models
register("robtrack.models", MODELS, ModelSpec, "model_id")
_taken = {spec.model_id for spec in MODELS.values()}
MODELS.update({name: replace(spec, generated_id=AUTO_ID)
               for name, spec in MODELS.items() if spec.generated_code})  # fmt: skip
assign_ids(MODELS, "generated_id", _taken)


def get_model(name: str) -> ModelSpec:
    """The :class:`ModelSpec` registered under ``name`` (KeyError names the known ones)."""
    try:
        return MODELS[name]
    except KeyError:
        raise KeyError(f"unknown robot model {name!r}; known: {', '.join(MODELS)}") from None


def parameter_table(
    name: str, loads: Sequence[Mapping[str, object]], chain: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """θ and friction α for every load, as (N, m) and (N, 3n) arrays (load σ is row σ − 1);
    a described model's θ comes from its ``chain`` and each load's ``payload``."""
    spec = get_model(name)
    if spec.described:
        theta = np.array([chain.theta(load.get("payload")) for load in loads], dtype=float)
    else:
        theta = np.array([spec.theta_from_load(load) for load in loads], dtype=float)
    alpha = np.array([np.asarray(load["alpha"], dtype=float) for load in loads], dtype=float)
    return np.ascontiguousarray(theta), np.ascontiguousarray(alpha)


class Plant(NamedTuple):
    """The switched plant: one row of θ and α per load (load σ is row σ − 1)."""

    model_id: int
    n_theta: int
    theta: np.ndarray  # (N, m)
    alpha: np.ndarray  # (N, 3n)
    #: the model's scratch at the start of a run (a chain's kinematics); None: nothing cached
    #: (the model's room, robtrack.compiled.dynamics.MODEL_AUX_SIZE, starts as NaN)
    model_data: np.ndarray | None = None
    #: a serial chain's description (robtrack.chain.Chain), whose generated code a run packed
    #: in this process calls (robtrack.compiled.chain_code); None for the hand-written models
    chain: Any = None


def build_plant(scenario: Any) -> Plant:
    """The switched plant: θ and α of every load of ``robot.loads``."""
    spec = get_model(scenario.robot.model)
    robot = scenario.robot
    if spec.described:
        chain = robot.chain
        loads = [{"payload": payload, "alpha": load.alpha}
                 for payload, load in zip(robot.payloads(), robot.loads, strict=True)]  # fmt: skip
        theta, alpha = parameter_table(robot.model, loads, chain)
        return Plant(spec.model_id, theta.shape[1], theta, alpha, chain.model_data(), chain)
    loads = [{**(load.model_extra or {}), "alpha": load.alpha} for load in robot.loads]
    theta, alpha = parameter_table(robot.model, loads)
    return Plant(spec.model_id, theta.shape[1], theta, alpha)
