"""The frozen-estimate stability threshold φ* of the paper's adaptive laws.

The paper's estimate only grows (φ̂' = γ‖Ψᵀz‖ ≥ 0), so the question behind every long-horizon
divergence is: up to which value of the estimate does the closed loop stay stable? With the
estimate frozen at φ (``controller.estimate0 = controller.projection = φ``: it starts there and
the projection stops it there), the realizable loop of the scenario (its law, observer, gains,
P, load set and sensing) is run for a stated horizon at trial values of φ; a run is *unstable*
when it trips robtrack's divergence bounds within the horizon, *stable* otherwise. φ* is found by
bisection on a log scale between a bracket whose low end is stable and whose high end is
unstable, until the bracket's ratio is within ``1 + tolerance``: the answer is that bracket,
with every run that decided it (docs/control-law.md, "The estimate's stability threshold").

A bracket is what the runs show, not a proof: the loop is only known stable up to the horizon
at the low end, and only for the seeds run. Imports nothing heavy until it simulates.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from robtrack.errors import InputError

#: the laws with the paper's adaptive scalar, whose projection can freeze it
FROZEN_LAWS = ("theorem1", "theorem2")


@dataclass(frozen=True)
class FrozenRun:
    """One run with the estimate frozen at ``phi``."""

    phi: float
    stable: bool
    #: the run's status, its end [s] (the divergence time when it diverged) and why
    status: str
    t_end: float
    divergence_reason: str | None
    drift_verdict: str | None
    seed: int


@dataclass(frozen=True)
class Threshold:
    """The bracket [low, high] of φ* (None where the search found no stable or no unstable
    end) and the runs behind it."""

    law: str
    low: float | None
    high: float | None
    horizon: float
    tolerance: float
    seeds: tuple[int, ...]
    runs: list[FrozenRun] = field(default_factory=list)

    @property
    def found(self) -> bool:
        return self.low is not None and self.high is not None

    def as_json(self) -> str:
        return json.dumps({**asdict(self), "found": self.found}, indent=2)


def frozen_threshold(
    scenario_path: str | Path,
    overrides: Sequence[str] = (),
    low: float = 0.1,
    high: float = 1000.0,
    tolerance: float = 0.05,
    horizon: float = 20.0,
    seeds: Sequence[int] | None = None,
) -> Threshold:
    """φ*'s bracket for the scenario (with ``overrides``): bisection on log φ between ``low``
    and ``high`` until high/low ≤ 1 + ``tolerance``, each trial φ run for ``horizon`` seconds on
    every seed of ``seeds`` (default: the scenario's own switching seed) and stable only when
    none of them diverged."""
    if not (0 < low < high and math.isfinite(high)):
        raise InputError(f"--low/--high: needs 0 < low < high, got {low:g} and {high:g}")
    if not 0 < tolerance < 1:
        raise InputError("--tolerance: needs a fraction between 0 and 1")
    if not 0 < horizon <= 1e5:
        raise InputError("--horizon: needs a positive number of seconds (at most 1e5)")
    from robtrack.scenario import load_scenario

    scenario = load_scenario(scenario_path, list(overrides))
    law = scenario.controller.type
    if law not in FROZEN_LAWS:
        raise InputError(f"{scenario_path}: controller.type: the threshold is the paper's laws' "
                         f"({', '.join(FROZEN_LAWS)}), whose scalar estimate a projection can "
                         "freeze")  # fmt: skip
    chosen = tuple(seeds) if seeds else (scenario.switching.seed,)
    runs: list[FrozenRun] = []

    def stable(phi: float) -> bool:
        found = [_frozen_run(scenario_path, overrides, phi, horizon, seed) for seed in chosen]
        runs.extend(found)
        return all(run.stable for run in found)

    if not stable(low):
        return Threshold(law, None, low, horizon, tolerance, chosen, runs)
    if stable(high):
        return Threshold(law, high, None, horizon, tolerance, chosen, runs)
    while high / low > 1.0 + tolerance:
        middle = math.sqrt(low * high)
        if stable(middle):
            low = middle
        else:
            high = middle
    return Threshold(law, low, high, horizon, tolerance, chosen, runs)


def _frozen_run(scenario_path: str | Path, overrides: Sequence[str], phi: float,
                horizon: float, seed: int) -> FrozenRun:  # fmt: skip
    from robtrack.experiment import simulate_summarized
    from robtrack.scenario import load_scenario

    frozen = [*overrides, f"controller.estimate0={phi!r}", f"controller.projection={phi!r}",
              f"simulation.t_final={horizon!r}", f"switching.seed={seed}"]  # fmt: skip
    scenario = load_scenario(scenario_path, frozen)
    _, summary = simulate_summarized(scenario, scenario_yaml=False)
    return FrozenRun(
        phi,
        not summary["diverged"],
        summary["status"],
        float(summary["t_end"]),
        summary.get("divergence_reason"),
        summary.get("drift_verdict"),
        seed,
    )


def describe(result: Threshold) -> list[str]:
    """The threshold in lines for a terminal."""
    seeds = ", ".join(map(str, result.seeds))
    head = (f"{result.law}: frozen-estimate threshold φ* ", f"({len(result.runs)} runs of "
            f"{result.horizon:g} s, switching seed{'s' if len(result.seeds) > 1 else ''} "
            f"{seeds}; stable: no divergence within the horizon)")  # fmt: skip
    if result.low is None:
        lines = [f"{head[0]}below {result.high:g}: the loop diverges already there {head[1]}"]
    elif result.high is None:
        lines = [f"{head[0]}above {result.low:g}: the loop is stable up there {head[1]}"]
    else:
        lines = [f"{head[0]}in [{result.low:.4g}, {result.high:.4g}] {head[1]}"]
    for run in sorted(result.runs, key=lambda r: (r.phi, r.seed)):
        outcome = ("stable" if run.stable else
                   f"diverged at {run.t_end:.4g} s ({run.divergence_reason})")  # fmt: skip
        drift = f", drift verdict {run.drift_verdict}" if run.stable and run.drift_verdict else ""
        lines.append(f"  φ = {run.phi:.4g}, seed {run.seed}: {outcome}{drift}")
    return lines
