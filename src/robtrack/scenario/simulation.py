"""The ``simulation`` and ``output`` sections: the time grid, the divergence bounds, and what
is written."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import (
    Field,
    model_validator,
)

from robtrack.scenario.fields import Bound, NonNegative, Positive, Strict

#: at most this many drift horizons per run (a batch evaluation's row holds them)
MAX_DRIFT_HORIZONS = 16
#: [Hz] torque power above this counts as chattering (output.chatter_frequency): well above the
#: reference trajectories' frequencies (≤ 1 Hz) and a robot joint's usable torque bandwidth
DEFAULT_CHATTER_FREQUENCY = 20.0


class Simulation(Strict):
    t_final: Positive = Field(20.0, description="[s]")
    dt: Positive = Field(2e-4, description="RK4 step [s]")
    record_dt: Positive = Field(1e-3, description="recording interval [s], a multiple of dt")
    # Divergence is a physical judgement: the run stops (exit 3, partial trace kept) at the first
    # instant where one of these is passed. The defaults are far outside anything a working loop
    # of the shipped arms does (|e| < 0.6 rad, |τ| < 300 N·m, estimate < 30) and catch runs
    # that blow up without a NaN. ``.inf`` switches a bound off.
    position_bound: Bound = Field(100.0, description="|q_j| bound [rad]")
    error_bound: Bound = Field(math.pi, description="|e_j| = |q_j − q_d,j| bound [rad]")
    torque_bound: Bound = Field(1e4, description="|τ_j| bound [N·m]")
    estimate_bound: Bound = Field(1e3, description="|φ̂| or |Ŷ| bound [1]")
    # A budget on work and memory, so that no scenario can hang the machine or exhaust its
    # memory: raise them deliberately for a bigger run.
    max_steps: int = Field(
        2_000_000_000, gt=0, description="refuse runs of more RK4 steps (about 20 min)"
    )
    max_memory_mb: float = Field(
        4000.0, gt=0, description="refuse runs whose recorded trace would need more [MB]"
    )

    @model_validator(mode="after")
    def _check_grid(self) -> Simulation:
        if not self.dt < self.t_final:
            raise ValueError(
                f"dt = {self.dt:g} s must be smaller than t_final = {self.t_final:g} s"
            )
        if self.record_dt > self.t_final:
            raise ValueError(
                f"record_dt = {self.record_dt:g} s must not exceed t_final = {self.t_final:g} s"
            )
        stride = self.record_dt / self.dt
        if abs(stride - round(stride)) > 1e-6 * stride or round(stride) < 1:
            raise ValueError(f"record_dt = {self.record_dt} is not a multiple of dt = {self.dt}")
        steps = self.t_final / self.dt
        if steps > self.max_steps:
            raise ValueError(
                f"t_final / dt = {steps:.4g} RK4 steps exceeds the budget max_steps = "
                f"{self.max_steps:g} (raise simulation.max_steps to run it)"
            )
        return self

    @property
    def n_steps(self) -> int:
        return round(self.t_final / self.dt)

    @property
    def stride(self) -> int:
        return round(self.record_dt / self.dt)


class Output(Strict):
    final_window: Positive = Field(5.0, description="[s] window of the *_final metrics")
    transient: NonNegative = Field(
        2.0, description="[s] start-up transient left out of the *_after_transient metrics"
    )
    chatter_frequency: Positive = Field(
        DEFAULT_CHATTER_FREQUENCY, description="[Hz] torque power above this counts as chattering"
    )
    drift_horizons: list[Positive] = Field(
        default_factory=list, max_length=MAX_DRIFT_HORIZONS,
        description="[s] shorter horizons at which the drift verdict is also given "
        "(summary drift_verdict_at): one long run answers for them all",
    )  # fmt: skip
    plots: bool = True
    figure_format: Literal["png", "pdf", "svg"] = Field("png", description="the run's figures")
    # Measured on a 190 s case 1 trace (29 MB): gzip level 1 with shuffle 21 MB, 0.74 s to write
    # (none: 0.04 s); lzf 22 MB, 0.62 s. The recorded states are smooth but not compressible much.
    compression: Literal["none", "gzip", "lzf"] = Field(
        "none", description="trace.h5's dataset compression (gzip: any HDF5 reader; lzf: h5py)"
    )
