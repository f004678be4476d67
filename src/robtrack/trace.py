"""The recorded history of one run, as written to and read from ``trace.h5``."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: dataset name → units, in the order of docs/interfaces.md
TRACE_UNITS: dict[str, str] = {
    "time": "s",
    "q": "rad",
    "dq": "rad/s",
    "q_d": "rad",
    "e": "rad",
    "e_hat": "rad",
    "de_hat": "rad/s",
    "tau": "N*m",
    "omega": "N*m",
    "sigma": "1",
    "estimate": "1",
    "switch_times": "s",
    "switch_loads": "1",
}

#: a prismatic joint's units for the datasets whose revolute units are these
PRISMATIC_UNITS = {"rad": "m", "rad/s": "m/s", "N*m": "N"}


def joint_units(name: str, kinds: list[str] | None, n: int) -> list[str]:
    """The units of dataset ``name`` per joint: its revolute units (:data:`TRACE_UNITS`), a
    prismatic joint's linear ones (m, m/s, N)."""
    unit = TRACE_UNITS[name]
    kinds = kinds or ["revolute"] * n
    return [PRISMATIC_UNITS.get(unit, unit) if kind == "prismatic" else unit for kind in kinds]


#: dataset name → its dimensions (HDF5 dimension scales in trace.h5)
TRACE_DIMS: dict[str, tuple[str, ...]] = {
    "time": ("time",),
    **{name: ("time", "joint") for name in ("q", "dq", "q_d", "e", "e_hat", "de_hat", "tau",
                                            "omega")},
    "sigma": ("time",),
    "estimate": ("time",),
    "switch_times": ("switch",),
    "switch_loads": ("switch",),
}  # fmt: skip
#: dataset name → what it is (the ``long_name`` attribute)
TRACE_LONG_NAMES: dict[str, str] = {
    "time": "recording instant",
    "q": "joint position",
    "dq": "joint velocity",
    "q_d": "desired joint position",
    "e": "tracking error q - q_d",
    "e_hat": "observer state e_hat1 (estimate of e)",
    "de_hat": "observer state e_hat2 (estimate of de/dt)",
    "tau": "applied joint torque",
    "omega": "disturbance torque",
    "sigma": "active load (1-based)",
    "estimate": "adaptive estimate (phi_hat or Y_hat)",
    "switch_times": "instant of a load switch",
    "switch_loads": "load active after the switch (1-based)",
}


@dataclass
class Trace:
    """Time series of one run (every ``record_dt``) and what produced them.

    Arrays are (N,) or (N, n) as in ``docs/interfaces.md``; ``sigma`` is 1-based.
    """

    time: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    e: np.ndarray
    e_hat: np.ndarray
    de_hat: np.ndarray
    tau: np.ndarray
    omega: np.ndarray
    sigma: np.ndarray
    estimate: np.ndarray
    switch_times: np.ndarray
    #: the load active after each switch of ``switch_times``, 1-based
    switch_loads: np.ndarray
    scenario_yaml: str = ""
    robtrack_version: str = ""
    created: str = ""
    P: np.ndarray | None = None
    #: labels of non-realizable ingredients (true velocity, …); empty for a realizable loop
    non_realizable: list[str] = field(default_factory=list)
    #: provenance and warnings every output repeats (P solved or given, P violating its LMI)
    notes: list[str] = field(default_factory=list)
    diverged: bool = False
    #: what ended a diverged run ('' if it did not diverge), see
    #: robtrack.compiled.kernel.DIVERGENCE_REASONS
    divergence_reason: str = ""
    #: when it diverged [s] (NaN if it did not)
    divergence_time: float = float("nan")
    #: the violated bound in words, e.g. "|tau_2| = 1.2e+04 N*m > torque_bound = 1e+04"
    divergence_detail: str = ""
    #: what produced the run (robtrack.provenance.run_provenance): overrides, command, code, host
    provenance: dict = field(default_factory=dict)
    #: the controller's own states (N, k) beyond the scalar estimate (k = 0: none), e.g. ADRC's
    #: extended state observer, labelled by ``controller_state_names`` ("eso_position_1", …)
    controller_state: np.ndarray | None = None
    controller_state_names: list[str] = field(default_factory=list)
    #: the joints' names (a robot description's, as sanitised labels; None: "joint 1" …) and
    #: kinds (``revolute`` or ``prismatic``; None: all revolute)
    joint_names: list[str] | None = None
    joint_kinds: list[str] | None = None

    @functools.cached_property
    def scenario(self) -> dict[str, Any]:
        """The resolved scenario this run came from, as a plain mapping (empty if unknown)."""
        from robtrack.yaml_files import load_own_yaml

        return (load_own_yaml(self.scenario_yaml) if self.scenario_yaml else None) or {}

    @property
    def joints(self) -> int:
        return int(self.q.shape[1])

    def to_pandas(self) -> Any:
        """The time series as a :class:`pandas.DataFrame` indexed by time [s], one column per
        quantity and joint (``q_1``, ``q_2``, …, ``sigma``, ``estimate``); needs pandas."""
        import pandas as pd

        columns: dict[str, np.ndarray] = {}
        for name, dims in TRACE_DIMS.items():
            if dims == ("time", "joint"):
                values = getattr(self, name)
                for j in range(values.shape[1]):
                    columns[f"{name}_{j + 1}"] = values[:, j]
            elif dims == ("time",) and name != "time":
                columns[name] = getattr(self, name)
        if self.controller_state is not None:
            for k, label in enumerate(self.controller_state_names):
                columns[label] = self.controller_state[:, k]
        return pd.DataFrame(columns, index=pd.Index(self.time, name="time"))

    @property
    def velocity_error(self) -> np.ndarray:
        """ê2 − ė: the observer's velocity-estimation error [rad/s]."""
        return self.de_hat - (self.dq - np.gradient(self.q_d, self.time, axis=0))
