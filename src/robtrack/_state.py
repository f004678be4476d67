"""Closed-loop state offsets: GENERATED from robtrack.segments.PLANT_STATE and the
states of robtrack.observers.OBSERVERS and robtrack.controllers.CONTROLLERS by
``python scripts/generate.py``. Do not edit; edit the tables and regenerate.
"""

from __future__ import annotations

from typing import NamedTuple

from robtrack._jit import jit
from robtrack._scratch import scratch_offsets


class StateOffsets(NamedTuple):
    """Where each part of the closed-loop state x lives."""

    DIM: int  # the state's length
    OBSERVER: int  # the observer's states start here in x
    CONTROLLER: int  # the controller's states start here in x
    ESTIMATE: int  # the state judged by the estimate bound starts here in x
    ESTIMATE_SIZE: int  # its length (0: the controller has none)
    X: int  # the stage state's offset in the scratch w
    DX: int  # its time derivative's offset in w


@jit
def state_offsets(n, m, obs_kind, ctrl_kind):
    """The state offsets for n joints, m rigid-body parameters and the two kinds (all
    compile-time constants in the kernel, so every offset folds to a number)."""
    p = m + 3 * n
    if obs_kind == 0:  # none
        observer_size = n + n
    elif obs_kind == 1:  # hgo
        observer_size = n + n
    else:
        raise ValueError("unknown observer id in the compiled dispatch")
    if ctrl_kind == 0:  # pd
        controller_size = 0
        estimate = 0
        estimate_size = 0
    elif ctrl_kind == 1:  # theorem1
        controller_size = 1
        estimate = 0
        estimate_size = 1
    elif ctrl_kind == 2:  # theorem2
        controller_size = 1
        estimate = 0
        estimate_size = 1
    elif ctrl_kind == 3:  # hinf
        controller_size = 0
        estimate = 0
        estimate_size = 0
    elif ctrl_kind == 4:  # computed_torque
        controller_size = 0
        estimate = 0
        estimate_size = 0
    elif ctrl_kind == 5:  # adrc
        controller_size = n + n + n
        estimate = 0
        estimate_size = 0
    elif ctrl_kind == 6:  # pd_gravity_dirty
        controller_size = n
        estimate = 0
        estimate_size = 0
    elif ctrl_kind == 7:  # slotine_li
        controller_size = p
        estimate = 0
        estimate_size = p
    else:
        raise ValueError("unknown controller id in the compiled dispatch")
    observer = n + n
    controller = observer + observer_size
    dim = controller + controller_size
    end = scratch_offsets(n, m).END
    return StateOffsets(
        dim, observer, controller, controller + estimate, estimate_size, end, end + dim
    )
