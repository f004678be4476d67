"""The recorded history of one run, as written to and read from ``trace.h5``."""

from __future__ import annotations

from dataclasses import dataclass, field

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
    #: what ended a diverged run ('' if it did not diverge), see robtrack.kernel.DIVERGENCE_REASONS
    divergence_reason: str = ""
    #: when it diverged [s] (NaN if it did not)
    divergence_time: float = float("nan")
    #: the violated bound in words, e.g. "|tau_2| = 1.2e+04 N*m > torque_bound = 1e+04"
    divergence_detail: str = ""
    #: what produced the run (robtrack.provenance.run_provenance): overrides, command, code, host
    provenance: dict = field(default_factory=dict)

    @property
    def joints(self) -> int:
        return int(self.q.shape[1])

    @property
    def velocity_error(self) -> np.ndarray:
        """ê2 − ė: the observer's velocity-estimation error [rad/s]."""
        return self.de_hat - (self.dq - np.gradient(self.q_d, self.time, axis=0))
