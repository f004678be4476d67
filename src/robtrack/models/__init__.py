"""Robot models robtrack can simulate.

Each model is a module with a Python function ``theta_from_load`` (one load's physical
parameters → θ) and four compiled functions that read and write the flat scratch array ``w`` at
integer offsets (n joints, matrices row-major):

- ``inertia(w, q, theta, out, n, aux)``: M(q) (n × n) at ``out``;
- ``coriolis(w, q, dq, theta, out, n, aux)``: C(q, q̇) (n × n) at ``out``;
- ``gravity(w, q, theta, out, n, aux)``: G(q) (n) at ``out``;
- ``regressor(w, q, dq, ddq, out, n, row_stride, aux)``: the m columns of Y(q, q̇, q̈), with
  Y θ = M q̈ + C q̇ + G, into rows of length ``row_stride`` starting at ``out``;

and ``AUX_SIZE``, the scratch at ``aux`` (at most :data:`robtrack.dynamics.MODEL_AUX_SIZE`) the
functions may keep between calls, e.g. trigonometric terms of q (initially NaN). A model may
also define ``coriolis_subtract(w, q, dq, theta, cor, rhs, n, aux)`` (w[rhs …] −= C q̇) when
C q̇ is cheaper than C; the generated dispatch falls back to ``coriolis`` and a product.

``serial_chain`` is different: one compiled model for any serial robot, whose kinematics come
from a description (URDF or DH table, :mod:`robtrack.chain`) and sit in its ``aux``; its loads
are payloads.

To add a robot: write its module, register it in :data:`MODELS` (one entry, with an id of its
own), and regenerate the compiled dispatch (``python scripts/generate.py``, which writes
:mod:`robtrack._model_dispatch`; a test fails while it is stale). The contract tests in
``tests/test_contracts.py`` then ask for an independent numpy reference of the model. The
simulator and the controllers never name a model.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from robtrack.models import chen1994, planar2, point_masses, serial_chain


@dataclass(frozen=True)
class ModelSpec:
    """What the Python side needs to know about one robot model.

    Attributes
    ----------
    name : str
        The scenario's ``robot.model``.
    model_id : int
        The integer the compiled dispatch in :mod:`robtrack.dynamics` switches on.
    load_fields : tuple of str
        The per-load fields a scenario gives (besides the friction ``alpha``).
    theta_from_load : callable
        Load mapping → rigid-body parameter vector θ.
    joints : callable
        Load mapping → number of joints n.
    module : module
        The module with the compiled ``inertia``, ``coriolis``, ``gravity`` and ``regressor``.
    vector_fields : frozenset of str
        The load fields that are lists (one value per joint); the others are single numbers.
    zero_allowed : frozenset of str
        The load fields that may be 0 (gravity); every other one must be > 0.
    described : bool
        True for a model built from ``robot.description`` (a :class:`robtrack.chain.Chain`):
        θ comes from the chain and the load's optional ``payload``, not from ``theta_from_load``.
    generated_id : int or None
        The id the kernel compiles for this model running its generated code (the module's
        ``<function>_generated`` in place of ``<function>`` where it has one): a variant then
        holds only the calls into that code, not the generic model as well.
    """

    name: str
    model_id: int
    load_fields: tuple[str, ...]
    theta_from_load: Callable[[Mapping[str, object]], np.ndarray]
    joints: Callable[[Mapping[str, object]], int]
    module: ModuleType
    vector_fields: frozenset[str] = frozenset()
    zero_allowed: frozenset[str] = frozenset()
    described: bool = False
    generated_id: int | None = None


MODELS: dict[str, ModelSpec] = {
    "planar2": ModelSpec(
        "planar2", 0, planar2.LOAD_FIELDS, planar2.theta_from_load, lambda load: 2, planar2
    ),
    "point_masses": ModelSpec(
        "point_masses",
        1,
        point_masses.LOAD_FIELDS,
        point_masses.theta_from_load,
        lambda load: len(load["masses"]),  # type: ignore[arg-type]
        point_masses,
        vector_fields=frozenset({"masses"}),
    ),
    "chen1994": ModelSpec(
        "chen1994",
        2,
        chen1994.LOAD_FIELDS,
        chen1994.theta_from_load,
        lambda load: 2,
        chen1994,
        zero_allowed=frozenset({"g"}),
    ),
    "serial_chain": ModelSpec(
        "serial_chain",
        3,
        (),
        lambda load: np.zeros(0),  # θ comes from the chain (robtrack.chain.Chain.theta)
        lambda load: 0,  # n comes from the chain
        serial_chain,
        described=True,
        generated_id=103,
    ),
}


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
