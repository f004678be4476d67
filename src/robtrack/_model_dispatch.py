"""The compiled model dispatch: GENERATED from robtrack.models.MODELS by
``python scripts/generate.py``. Do not edit; register the model and regenerate.

Each function takes the model id first; an id that is not registered stops with an error
instead of running another model's physics.
"""

from __future__ import annotations

from robtrack._jit import jit
from robtrack.models import chen1994, planar2, point_masses

#: the registered ids and names this dispatch was generated for
COMPILED_IDS = {0: "planar2", 1: "point_masses", 2: "chen1994"}


@jit
def inertia(model_id, w, q, theta, out, n, aux):
    """M(q) [kg·m²] into w[out : out + n²], for the model with this id."""
    if model_id == 0:  # planar2
        planar2.inertia(w, q, theta, out, n, aux)
    elif model_id == 1:  # point_masses
        point_masses.inertia(w, q, theta, out, n, aux)
    elif model_id == 2:  # chen1994
        chen1994.inertia(w, q, theta, out, n, aux)
    else:
        raise ValueError("unknown model id in the compiled dispatch")


@jit
def coriolis(model_id, w, q, dq, theta, out, n, aux):
    """C(q, q̇) [kg·m²/s] into w[out : out + n²], for the model with this id."""
    if model_id == 0:  # planar2
        planar2.coriolis(w, q, dq, theta, out, n, aux)
    elif model_id == 1:  # point_masses
        point_masses.coriolis(w, q, dq, theta, out, n, aux)
    elif model_id == 2:  # chen1994
        chen1994.coriolis(w, q, dq, theta, out, n, aux)
    else:
        raise ValueError("unknown model id in the compiled dispatch")


@jit
def gravity(model_id, w, q, theta, out, n, aux):
    """G(q) [N·m] into w[out : out + n], for the model with this id."""
    if model_id == 0:  # planar2
        planar2.gravity(w, q, theta, out, n, aux)
    elif model_id == 1:  # point_masses
        point_masses.gravity(w, q, theta, out, n, aux)
    elif model_id == 2:  # chen1994
        chen1994.gravity(w, q, theta, out, n, aux)
    else:
        raise ValueError("unknown model id in the compiled dispatch")


@jit
def regressor(model_id, w, q, dq, ddq, out, n, row_stride, aux):
    """Y(q, q̇, q̈)'s m columns into rows of row_stride at w[out], for the model with this id."""
    if model_id == 0:  # planar2
        planar2.regressor(w, q, dq, ddq, out, n, row_stride, aux)
    elif model_id == 1:  # point_masses
        point_masses.regressor(w, q, dq, ddq, out, n, row_stride, aux)
    elif model_id == 2:  # chen1994
        chen1994.regressor(w, q, dq, ddq, out, n, row_stride, aux)
    else:
        raise ValueError("unknown model id in the compiled dispatch")
