"""One run from scenario to files: the orchestrator behind ``robtrack run``."""

from __future__ import annotations

import hashlib
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robtrack.io import replaced_folder, write_json, write_text, write_trace
from robtrack.metrics import summarize
from robtrack.provenance import description_digest, run_provenance
from robtrack.scenario import Scenario
from robtrack.simulation import SimulationResult, build_system, simulate


@dataclass
class RunOutcome:
    result: SimulationResult
    summary: dict[str, Any]
    out_dir: Path
    figures: list[Path]


def default_out_dir(scenario: Scenario) -> Path:
    """``results/<scenario name>/``, the name made a single safe path component."""
    from robtrack.names import slug

    return Path("results") / slug(scenario.name)


def run_summary(result: SimulationResult, scenario: Scenario) -> dict[str, Any]:
    """summary.json's content: the metrics plus what produced them."""
    trace = result.trace
    output = scenario.output
    summary = summarize(result, output.final_window, output.transient, output.chatter_frequency,
                        output.drift_horizons)  # fmt: skip
    summary.update(run_description(
        scenario, trace.joints, trace.joint_names, trace.joint_kinds, trace.non_realizable,
        trace.notes, trace.P, result.diverged, trace.scenario_yaml, trace.provenance,
    ))  # fmt: skip
    return summary


def run_description(
    scenario: Scenario, n: int, joint_names: Sequence[str] | None,
    joint_kinds: Sequence[str] | None, non_realizable: Sequence[str], notes: Sequence[str],
    P: Any, diverged: bool, scenario_yaml: str, provenance: dict[str, Any],
) -> dict[str, Any]:  # fmt: skip
    """summary.json's keys beside the metrics: the run's scenario, joints and their units,
    controller, realizability, notes, P, version, status and provenance (one statement for
    a run with a trace and a run of a batch evaluation, :mod:`robtrack.evaluation`)."""
    from robtrack import __version__
    from robtrack.trace import joint_units

    summary: dict[str, Any] = {"scenario": scenario.name}
    summary["joint_names"] = list(joint_names or [f"joint {j}" for j in range(1, n + 1)])
    # per joint: rad, rad/s, N·m for a revolute joint; m, m/s, N for a prismatic one
    summary["joint_units"] = {"position": joint_units("q", joint_kinds, n),
                              "velocity": joint_units("dq", joint_kinds, n),
                              "effort": joint_units("tau", joint_kinds, n)}  # fmt: skip
    summary["controller"] = scenario.controller.type
    summary["realizable"] = not non_realizable
    summary["non_realizable"] = list(non_realizable)
    summary["notes"] = list(notes)
    summary["P"] = P.tolist() if P is not None else None
    summary["robtrack_version"] = __version__
    summary["status"] = "diverged" if diverged else "ok"
    # ties summary.json to the scenario.yaml and trace.h5 of the same run
    summary["scenario_sha256"] = (hashlib.sha256(scenario_yaml.encode()).hexdigest()
                                  if scenario_yaml else None)  # fmt: skip
    digest = description_digest(scenario)
    if digest is not None:  # the robot file is an input the scenario only names
        summary["robot_description_sha256"] = digest
    summary["provenance"] = provenance
    return summary


def simulate_summarized(
    scenario: Scenario,
    system: Any = None,
    overrides: Sequence[str] = (),
    command: Sequence[str] | None = None,
    extra: dict[str, Any] | None = None,
    scenario_yaml: bool = True,
    watch: Any = None,
) -> tuple[SimulationResult, dict[str, Any]]:
    """Simulate ``scenario`` in memory: the result (with its provenance) and summary.json's
    content plus ``extra`` keys. Writes nothing; ``system`` is ``build_system(scenario)`` when
    the caller has it already; ``scenario_yaml=False`` and ``watch``: see
    :func:`robtrack.simulate`."""
    system = build_system(scenario) if system is None else system
    result = simulate(scenario, system, scenario_yaml, watch)
    produced = result.trace.provenance
    kernel = {k: produced[k] for k in KERNEL_KEYS if k in produced}
    result.trace.provenance = run_provenance(overrides, command, produced.get("model_code"), kernel)
    return result, {**run_summary(result, scenario), **(extra or {})}


#: the provenance keys that say what integrated a run (robtrack.compiled.c_kernel.provenance)
KERNEL_KEYS = ("kernel", "kernel_backend", "kernel_artefact")


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path | None = None,
    plots: bool | None = None,
    announce: bool = False,
    trace: bool = True,
    extra: dict[str, Any] | None = None,
    extra_files: Callable[[Path, SimulationResult], None] | None = None,
    lock: bool = True,
    overrides: Sequence[str] = (),
    command: Sequence[str] | None = None,
) -> RunOutcome:
    """Simulate ``scenario`` and write trace.h5, summary.json, scenario.yaml and figures.

    Everything that can be invalid (the scenario, P, an unwritable or busy output folder) is
    checked before the simulation starts. The run is written into a staging folder that then
    replaces ``out_dir`` whole (:func:`robtrack.io.replaced_folder`): an interrupted run leaves
    the previous results as they were. ``trace=False`` skips trace.h5 (large sweeps);
    ``extra`` keys are added to summary.json; ``extra_files(folder, result)`` writes more files
    into the run (the sweep's curve.npy); ``lock=False`` skips the writer lock and the search for
    killed writers' leftovers (a sweep's own run folders: only it writes them, under its own
    lock, and it tidies ``runs/`` once when it starts). ``overrides`` (the ``--set`` texts
    applied to the scenario file) and ``command`` (the command line) go into the run's provenance.
    """
    system = build_system(scenario)  # raises InputError before anything is written
    out = Path(out_dir) if out_dir is not None else default_out_dir(scenario)
    with replaced_folder(out, lock=lock, tidy=lock) as staging:
        if announce:
            from robtrack.compiled import c_kernel
            from robtrack.compiled.kernel import is_compiled_on_disk
            from robtrack.simulation import kernel_variant

            variant = kernel_variant(system)
            # generated C compiles in 1–3 s, unannounced; numba's kernel takes longer
            if c_kernel.load(variant) is None and not is_compiled_on_disk(variant):
                message = (
                    "compiling the simulation kernel for this model and controller (once, 10–30 s)"
                )
                print(f"robtrack: {message}...", file=sys.stderr, flush=True)
        watch = None
        if announce:  # on a terminal, a live bar of the simulated time while the kernel runs
            from robtrack.run_progress import terminal_watch

            watch = terminal_watch(scenario.simulation.t_final, f"robtrack run {scenario.name}")
        try:
            result, summary = simulate_summarized(scenario, system, overrides, command, extra,
                                                  watch=watch)  # fmt: skip
        finally:
            if watch is not None:
                watch.close()
        if trace:
            write_trace(staging / "trace.h5", result.trace, scenario.output.compression)
        # the text the trace and summary.json's scenario_sha256 hold, not a second dump
        write_text(staging / "scenario.yaml", result.trace.scenario_yaml)
        if extra_files is not None:
            extra_files(staging, result)
        figures: list[Path] = []
        if scenario.output.plots if plots is None else plots:
            figures = _figures(result, staging, scenario.name, scenario.output.figure_format)
            summary["figures"] = [p.name for p in figures]
        write_json(staging / "summary.json", summary)
    return RunOutcome(result, summary, out, [out / "figures" / p.name for p in figures])


def _figures(result: SimulationResult, folder: Path, name: str, fmt: str) -> list[Path]:
    """The run's figures; a figure that fails is reported, never the run's failure."""
    from robtrack.ownership import mark_figures
    from robtrack.plots import plot_run

    try:
        mark_figures(folder / "figures")  # robtrack plot may draw into it again
        return plot_run(result.trace, folder / "figures", name, fmt)
    except Exception as exc:  # the simulation's status, not the plotting's, is the run's
        print(f"robtrack: warning: figures not drawn ({type(exc).__name__}: {exc})",
              file=sys.stderr)  # fmt: skip
        return []
