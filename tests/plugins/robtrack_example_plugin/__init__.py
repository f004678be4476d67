"""An example robtrack plug-in: what its entry points name.

This module compiles nothing (validating a scenario must not load numba): the law lives in
:mod:`robtrack_example_plugin.law`, named by the entry's ``module``.
"""

from __future__ import annotations

from robtrack.compiled.abi import Segment
from robtrack.controllers import ControllerSpec, Setting, Tunable

#: PI on the observer's velocity: τ = sat(M0 (q̈_d − kp e − kv ŝ − ki ∫e dt)), a state of its own
#: (∫e dt) and a setting of its own (controller.ki)
CONTROLLER = ControllerSpec(
    module="robtrack_example_plugin.law",
    law="pi_velocity",
    summary="PD on the observer's velocity plus an integral of the error (example plug-in)",
    states=(Segment("e_integral", "n", "state", "∫e dt [rad·s]"),),
    settings={"ki": Setting(5.0, "integral gain [1/s³]", minimum=0.0)},
    reference="robtrack_example_plugin.reference:pi_velocity",
    # what robtrack tune searches, as for the shipped laws
    tunables={
        "kp": Tunable(1.0, 400.0, per_joint=True),
        "kv": Tunable(1.0, 60.0, per_joint=True),
        "ki": Tunable(0.1, 100.0),
    },
)
