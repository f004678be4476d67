"""One run from scenario to files: the orchestrator behind ``robtrack run``."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robtrack.io import write_json, write_text, write_trace
from robtrack.metrics import summarize
from robtrack.scenario import Scenario
from robtrack.simulation import SimulationResult, build_system, simulate


@dataclass
class RunOutcome:
    result: SimulationResult
    summary: dict[str, Any]
    out_dir: Path
    figures: list[Path]


def default_out_dir(scenario: Scenario) -> Path:
    """``results/<scenario name>/``."""
    return Path("results") / scenario.name


def run_summary(result: SimulationResult, scenario: Scenario) -> dict[str, Any]:
    """summary.json's content: the metrics plus what produced them."""
    trace = result.trace
    summary = summarize(result, scenario.output.final_window, scenario.output.transient)
    summary["scenario"] = scenario.name
    summary["controller"] = scenario.controller.type
    summary["realizable"] = not trace.non_realizable
    summary["non_realizable"] = trace.non_realizable
    summary["notes"] = trace.notes
    summary["P"] = trace.P.tolist() if trace.P is not None else None
    summary["robtrack_version"] = trace.robtrack_version
    summary["status"] = "diverged" if result.diverged else "ok"
    return summary


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path | None = None,
    plots: bool | None = None,
    announce: bool = False,
    trace: bool = True,
    extra: dict[str, Any] | None = None,
) -> RunOutcome:
    """Simulate ``scenario`` and write trace.h5, summary.json, scenario.yaml and figures.

    Everything that can be invalid (the scenario, P) is checked before the first file is written,
    so an invalid input leaves an existing results folder untouched. ``trace=False`` skips
    trace.h5 (large sweeps); ``extra`` keys are added to summary.json, which is written last, so
    a folder with a summary.json holds a finished run.
    """
    system = build_system(scenario)  # raises InputError before anything is written
    out = Path(out_dir) if out_dir is not None else default_out_dir(scenario)
    if announce:
        from robtrack.kernel import is_compiled_on_disk
        from robtrack.simulation import kernel_variant

        if not is_compiled_on_disk(kernel_variant(system)):
            message = "compiling the simulation kernel for this model and controller (once, ~10 s)"
            print(f"robtrack: {message}...", file=sys.stderr, flush=True)
    result = simulate(scenario, system)
    summary = {**run_summary(result, scenario), **(extra or {})}
    out.mkdir(parents=True, exist_ok=True)
    if trace:
        write_trace(out / "trace.h5", result.trace)
    write_text(out / "scenario.yaml", scenario.to_yaml())
    figures: list[Path] = []
    if scenario.output.plots if plots is None else plots:
        from robtrack.plots import plot_run

        figures = plot_run(result.trace, out / "figures", scenario.name)
    write_json(out / "summary.json", summary)
    return RunOutcome(result, summary, out, figures)
