"""The ``robtrack`` command line: a thin layer over the library.

Exit statuses: 0 done; 2 invalid input; 3 the simulation diverged (outputs still written);
1 anything else. Heavy imports (numba, cvxpy, h5py, matplotlib) happen inside the commands.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from robtrack import __version__

EXIT_OK, EXIT_ERROR, EXIT_INVALID, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

#: every command's exit statuses, at the foot of ``robtrack --help``
EXIT_STATUSES = (
    "Exit statuses: 0 done; 1 anything else (one line naming the file: a full disk, an "
    "unreadable output); 2 invalid input (one line naming the file and field, before anything "
    "runs); 3 a run diverged (its outputs still written); 130 interrupted (what finished is "
    "kept; `compare --resume`, the same `tune` and `report` pick up from there). "
    "docs/interfaces.md states each."
)

app = typer.Typer(
    # `robtrack --install-completion` adds completion for bash, zsh, fish or PowerShell
    add_completion=True,
    epilog=EXIT_STATUSES,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    # plain help: rich's renders every flag as `--no-plots <bool>` with this click version
    rich_markup_mode=None,
    help="Robust adaptive output-feedback tracking of manipulators with switching loads.",
)

SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set", help="Override a scenario key: dotted.path=value (YAML-parsed). Repeatable."
    ),
]
SetFileOption = Annotated[
    Path | None,
    typer.Option(
        "--set-file",
        help="A YAML mapping of dotted keys to values (e.g. robtrack tune's tuned.yaml), applied "
        "before --set.",
    ),
]


def _overrides(set_file: Path | None, set_: list[str] | None) -> list[str]:
    """--set-file's overrides, then --set's (which win)."""
    if set_file is None:
        return list(set_ or [])
    from robtrack.scenario import overrides_from_file

    return [*overrides_from_file(set_file), *(set_ or [])]


def _fail(message: str, status: int) -> None:
    typer.echo(_error_line(message), err=True)
    raise typer.Exit(status)


def _error_line(message: object) -> str:
    """The one line an error prints: control characters of paths or values shown escaped."""
    from robtrack.errors import one_line

    return f"robtrack: error: {one_line(message)}"


#: what Ctrl-C leaves, per command (the line it prints)
INTERRUPTED = {
    "run": "interrupted: nothing was written (a run already in the folder is as it was)",
    "compare": "interrupted (finished runs are kept; --resume goes on from them)",
    "tune": "interrupted (finished trials are kept in study.db; the same command resumes the "
    "study)",
    "report": "interrupted (finished runs and studies are kept; the same command reuses them)",
}


def _guard(action: Callable[[], int | None], command: str = "") -> None:
    """Run a command body, mapping robtrack's errors to one-line messages and exit statuses
    (``command`` names what an interruption leaves)."""
    import warnings

    from robtrack.errors import InputError, disk_full_path, one_line

    try:
        # Library warnings (numpy's RuntimeWarnings, a solver's "may be inaccurate") are held
        # back: an invalid input gets its one line alone; otherwise each becomes one line.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            status = action()
    except InputError as exc:
        _fail(str(exc), EXIT_INVALID)
    except typer.Exit:
        raise
    except KeyboardInterrupt:
        _fail(INTERRUPTED.get(command, "interrupted"), EXIT_INTERRUPTED)
    except BrokenPipeError:
        # the reader of stdout left (`robtrack run … | head -1`): the work is done and written,
        # so end quietly and successfully; stdout goes nowhere from here (no second error at exit)
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        raise typer.Exit(EXIT_OK) from None
    except OSError as exc:
        _fail_os(exc)
    except Exception as exc:  # anything unexpected: one line, status 1
        full = disk_full_path(exc)
        if full is not None:
            _fail(_disk_full_line(full), EXIT_ERROR)
        _fail(f"{exc.__class__.__name__}: {exc}", EXIT_ERROR)
    else:
        for message in dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught):
            typer.echo(f"robtrack: warning: {one_line(message)}", err=True)
        raise typer.Exit(status or EXIT_OK)


def _per_joint(values: list[float], units: list[str]) -> str:
    """``[0.332, 0.3] rad``, or with mixed units ``[0.332 rad, 0.003 m]`` (a prismatic joint)."""
    if len(set(units)) == 1:
        return f"[{', '.join(f'{v:.4g}' for v in values)}] {units[0]}"
    return "[" + ", ".join(f"{v:.4g} {u}" for v, u in zip(values, units, strict=True)) + "]"


def _disk_full_line(path: str) -> str:
    return (f"{path}: no space left on device; robtrack stopped, and what it finished is "
            "kept (nothing half-written): free some space, then run again (compare: "
            "--resume)")  # fmt: skip


def _fail_os(exc: OSError) -> None:
    """An error of the file system in one line naming the path: a full disk (status 1), a
    folder robtrack may not write (status 2, as an unwritable --out), anything else (1)."""
    import errno

    from robtrack.errors import disk_full_path

    full = disk_full_path(exc)
    if full is not None:
        _fail(_disk_full_line(full), EXIT_ERROR)
    if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS) and exc.filename is not None:
        _fail(f"{exc.filename}: cannot write ({exc.strerror})", EXIT_INVALID)
    where = f"{exc.filename}: " if exc.filename is not None else ""
    _fail(f"{where}{exc.__class__.__name__}: {exc.strerror or exc}", EXIT_ERROR)


def _in_file(path: Path, action: Callable[[], Any]) -> Any:
    """Run ``action``; an InputError that does not name ``path`` yet gets it as a prefix."""
    from robtrack.errors import InputError

    try:
        return action()
    except InputError as exc:
        if str(exc).startswith(str(path)):
            raise
        raise InputError(f"{path}: {exc}") from None


def _version(value: bool) -> None:
    if value:
        typer.echo(f"robtrack {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """robtrack: reproduce, check and extend the paper's switched-load tracking controllers."""


@app.command()
def run(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="Output folder (default results/<name>/).")
    ] = None,
    set_: SetOption = None,
    set_file: SetFileOption = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the figures.")] = False,
) -> None:
    """Run one simulation and write trace.h5, summary.json, scenario.yaml and figures."""

    def body() -> int:
        from robtrack.scenario import load_scenario

        given = _overrides(set_file, set_)

        # the scenario is validated before the simulator (numba) is imported: an invalid input
        # costs a fraction of a second
        sc = _in_file(scenario, lambda: load_scenario(scenario, given))
        from robtrack.experiment import default_out_dir, run_scenario
        from robtrack.ownership import claim_output

        # robtrack replaces only a folder it wrote: refused before the simulator is imported
        target = claim_output(out if out is not None else default_out_dir(sc), "run")
        outcome = _in_file(
            scenario,
            lambda: run_scenario(
                sc,
                target,
                plots=False if no_plots else None,
                announce=True,
                overrides=given,
                command=["robtrack", *sys.argv[1:]],
            ),
        )
        s = outcome.summary
        units = s["joint_units"]
        typer.echo(
            f"{sc.name}: {s['steps']} steps in {s['wall_time_s']:.3f} s; "
            f"max|e| over the last {s['final_window_s']:g} s = "
            f"{_per_joint(s['max_abs_error_final'], units['position'])}; "
            f"peak |tau| = {_per_joint(s['peak_torque'], units['effort'])}; "
            f"estimate(end) = {s['final_estimate']:.4g}"
        )
        for label in s["non_realizable"] + s["notes"]:
            typer.echo(f"note: {label}")
        typer.echo(f"wrote {outcome.out_dir}/")
        if s["diverged"]:
            typer.echo(
                f"robtrack: the simulation diverged: {s['divergence_detail']} "
                "(partial trace and summary written)",
                err=True,
            )
            return EXIT_DIVERGED
        return EXIT_OK

    _guard(body, "run")


@app.command("solve-p")
def solve_p(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.")],
    set_: SetOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    check: Annotated[
        bool, typer.Option("--check", help="Verify the scenario's own P instead of solving.")
    ] = False,
) -> None:
    """Solve inequality (13) (Theorem 1) or (24) (Theorem 2) for P, or check the scenario's P."""

    def body() -> int:
        from robtrack import lmi
        from robtrack.errors import InputError
        from robtrack.scenario import load_scenario

        sc = _in_file(scenario, lambda: load_scenario(scenario, set_ or []))
        if check:
            result = _in_file(scenario, lambda: lmi.checked_given_P(sc))
        else:
            result = _in_file(scenario, lambda: lmi.solve_for_scenario(sc))
        extra: dict[str, Any] = {}
        if result.inequality == "13":
            m = lmi.scenario_matrices(sc)
            try:
                rho_star, _ = lmi.minimum_rho(m["A"], m["B"], m["Q"], sc.controller.r)
                extra["rho_min"] = rho_star
            except InputError:
                extra["rho_min"] = None
        if result.feasible and result.margin < lmi.LOW_MARGIN:
            extra["warning"] = (
                f"the margin {result.margin:.3g} is below {lmi.LOW_MARGIN:g}: P satisfies "
                f"({result.inequality}) only barely and gives a weak controller"
            )
            typer.echo(f"robtrack: warning: {extra['warning']}", err=True)
        if as_json:
            payload = {**result.to_json(), **extra}
            typer.echo(json.dumps(payload))
        else:
            typer.echo(lmi.format_report(result, sc, extra))
        return EXIT_OK if result.feasible else EXIT_INVALID

    _guard(body)


@app.command()
def compare(
    sweep_file: Annotated[Path, typer.Argument(help="Sweep YAML file.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="Output folder (default results/<sweep name>/).")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Worker processes (default: all cores).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Skip runs already finished with the same scenario.")
    ] = False,
    no_traces: Annotated[
        bool, typer.Option("--no-traces", help="Keep only summaries (large sweeps).")
    ] = False,
    layout: Annotated[
        str,
        typer.Option(
            "--layout",
            help="auto | folders | shards: a folder per run, or one HDF5 shard per batch "
            "(auto: shards above 2000 runs).",
        ),
    ] = "auto",
    executor: Annotated[str, typer.Option("--executor", help="local | dask")] = "local",
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler address.")
    ] = None,
    expect_divergence: Annotated[
        bool,
        typer.Option(
            "--expect-divergence",
            help="Diverged runs are an expected outcome: exit 0 with them (failures still exit 1).",
        ),
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
    set_: SetOption = None,
    set_file: SetFileOption = None,
) -> None:
    """Run a sweep (variants × grid × seeds) in parallel; write summary.csv, stats and figures.

    Exit status: 0 every run ok; 3 some run diverged (unless --expect-divergence or the sweep's
    ``expect_divergence: true``); 1 some run failed. The last line counts ok / diverged / failed.
    """

    def body() -> int:
        from robtrack.errors import InputError
        from robtrack.names import slug
        from robtrack.sweep import load_sweep

        if executor not in ("local", "dask"):
            raise InputError(f"--executor: expected 'local' or 'dask', got {executor!r}")
        if workers is not None and workers < 1:
            raise InputError("--workers: needs a positive number")
        given = _overrides(set_file, set_)
        # the sweep is validated before the simulator (numba) is imported
        sweep, runs = _in_file(sweep_file, lambda: load_sweep(sweep_file, given))
        from robtrack.batch import resolve_layout, run_sweep

        resolve_layout(layout, len(runs))  # a bad --layout fails before anything runs
        from robtrack.ownership import claim_output

        target = claim_output(out or Path("results") / slug(sweep.name), "sweep")
        from robtrack.ownership import marker_kind

        earlier = any((target / part).is_dir() for part in ("runs", "shards"))
        if not resume and not quiet and marker_kind(target) == "sweep" and earlier:
            typer.echo(f"robtrack: note: {target} holds an earlier sweep; its runs are run "
                       "again (--resume reuses the finished ones)", err=True)  # fmt: skip
        if not quiet:
            typer.echo(f"{sweep.name}: {len(runs)} runs into {target}/", err=True)
        outcome = run_sweep(
            sweep,
            runs,
            target,
            workers=workers,
            resume=resume,
            keep_traces=not no_traces,
            layout=layout,
            executor=executor,
            scheduler=scheduler,
            command=["robtrack", *sys.argv[1:]],
            progress=not quiet,
        )
        statuses = [row["status"] for row in outcome.rows]
        failed, diverged = statuses.count("error"), statuses.count("diverged")
        typer.echo(f"wrote {target / 'summary.csv'}")
        typer.echo(
            f"executed {outcome.executed}, reused {outcome.reused}; ok {statuses.count('ok')}, "
            f"diverged {diverged}, failed {failed}"
        )
        if failed:
            return EXIT_ERROR
        if diverged and not (expect_divergence or sweep.expect_divergence):
            return EXIT_DIVERGED
        return EXIT_OK

    _guard(body, "compare")


def _horizons(text: str | None) -> tuple[float, ...]:
    """``--horizons``' comma-separated seconds (checked further by TuneSettings.check)."""
    if text is None:
        return ()
    from robtrack.errors import InputError

    try:
        return tuple(float(part) for part in text.split(","))
    except ValueError:
        raise InputError("--horizons: needs comma-separated numbers [s], e.g. 10,30,100") from None


@app.command()
def tune(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file to tune on.")],
    law: Annotated[str, typer.Option("--law", help="The controller type to tune.")],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Study folder (default results/tune/<scenario>-<law>/)."),
    ] = None,
    trials: Annotated[int, typer.Option("--trials", help="Trials (the budget).")] = 40,
    seeds: Annotated[int, typer.Option("--seeds", help="Training seeds per trial.")] = 3,
    objective: Annotated[
        str,
        typer.Option(
            "--objective",
            help="final_error | front (error against peak |τ|) | front_variation (error against "
            "torque variation).",
        ),
    ] = "final_error",
    torque_budget: Annotated[
        float | None, typer.Option("--torque-budget", help="Peak |τ_j| ≤ this [N·m].")
    ] = None,
    variation_budget: Annotated[
        float | None,
        typer.Option(
            "--variation-budget", help="Torque variation after the transient ≤ this [N·m/s]."
        ),
    ] = None,
    sampler_seed: Annotated[int, typer.Option("--sampler-seed", help="The sampler's seed.")] = 0,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Worker processes (default: all cores).")
    ] = None,
    round_size: Annotated[
        int,
        typer.Option(
            "--round-size",
            help="Trials asked together and told in order: the study depends on it, not on "
            "the workers.",
        ),
    ] = 2,
    tolerance: Annotated[
        float | None,
        typer.Option(
            "--tolerance",
            help="Stop once the best feasible error improved by less than this fraction over "
            "the last --patience-per-parameter × (parameters) trials; --trials is then the most "
            "it may take (default: the fixed budget --trials).",
        ),
    ] = None,
    patience_per_parameter: Annotated[
        int,
        typer.Option("--patience-per-parameter", help="The convergence window per parameter."),
    ] = 10,
    horizons: Annotated[
        str | None,
        typer.Option(
            "--horizons",
            help="Multi-fidelity training horizons [s], increasing, e.g. 10,30,100,300: a trial "
            "goes on to the next only if feasible and among the best 1/--reduction-factor there "
            "(successive halving); only trials that finish the last can be chosen (default: the "
            "scenario's horizon).",
        ),
    ] = None,
    reduction_factor: Annotated[
        int, typer.Option("--reduction-factor", help="Successive halving's η.")
    ] = 3,
    no_drifting: Annotated[
        bool,
        typer.Option(
            "--no-drifting",
            help="A trial with a training run whose drift verdict is 'drifting' at the longest "
            "horizon is infeasible.",
        ),
    ] = False,
    hand_family: Annotated[
        bool,
        typer.Option(
            "--hand-family",
            help="Run the law's one-parameter hand family (its registry entry's hand_family, "
            "factors 1/8 … 8 in √2 steps) instead of sampling: the yardstick for a tuning.",
        ),
    ] = False,
    sampler: Annotated[
        str,
        typer.Option(
            "--sampler",
            help="tpe (Optuna's TPE, constraint-aware) or cmaes (CMA-ES from the best feasible "
            "trial told before it starts).",
        ),
    ] = "tpe",
    family_first: Annotated[
        bool,
        typer.Option(
            "--family-first",
            help="Run the law's hand family first (after the scenario's own values), then "
            "sample from there.",
        ),
    ] = False,
    widen: Annotated[
        int,
        typer.Option(
            "--widen",
            help="Push a range's end out (×4 on a log scale) while the incumbent sits at it, "
            "at most this many times per end (0: the declared ranges).",
        ),
    ] = 0,
    polish: Annotated[
        int,
        typer.Option(
            "--polish",
            help="After the sampler's trials, at most this many trials of compass search about "
            "the best feasible one, until its step is below 1/256 of each range (0: none).",
        ),
    ] = 0,
    executor: Annotated[str, typer.Option("--executor", help="local | dask")] = "local",
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler address.")
    ] = None,
    set_: SetOption = None,
    set_file: SetFileOption = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
) -> None:
    """Tune a law's declared gains (Optuna; resumable), starting from the scenario's own:
    tuned.yaml, study.json, trials.csv."""

    def body() -> int:
        import os

        from robtrack.names import slug
        from robtrack.tuning import TuneSettings, tune

        given = _overrides(set_file, set_)
        settings = TuneSettings(law=law, trials=trials, seeds=seeds, objective=objective,
                                torque_budget=torque_budget,
                                variation_budget=variation_budget, sampler_seed=sampler_seed,
                                workers=workers or os.cpu_count() or 1,
                                round_size=round_size, tolerance=tolerance,
                                patience_per_parameter=patience_per_parameter,
                                horizons=_horizons(horizons),
                                reduction_factor=reduction_factor,
                                no_drifting=no_drifting, hand_family=hand_family,
                                sampler=sampler, family_first=family_first,
                                widen=widen, polish=polish)  # fmt: skip
        settings.check()  # before anything heavy
        from robtrack.ownership import claim_output

        target = claim_output(out or Path("results") / "tune" /
                              f"{slug(scenario.stem)}-{slug(law)}", "tune")  # fmt: skip
        study = _in_file(scenario, lambda: tune(scenario, settings, target, given,
                                                progress=not quiet, executor=executor,
                                                scheduler=scheduler))  # fmt: skip
        best = study["best"]
        typer.echo(f"{law}: {study['trials_complete']} trials of {seeds} training seeds, "
                   f"{study['trials_feasible']} feasible")  # fmt: skip
        fidelity = study["fidelity"]
        if len(fidelity["horizons"]) > 1:
            typer.echo("horizons " + " / ".join(f"{h:g}" for h in fidelity["horizons"])
                       + " s reached by " + " / ".join(map(str, fidelity["trials_per_horizon"]))
                       + f" trials ({fidelity['share_of_single_fidelity']:.0%} of the "
                       "simulated time of every trial at the longest)")  # fmt: skip
        if best is None:
            typer.echo("robtrack: no feasible trial (every one diverged, failed or exceeded the "
                       "torque budget)", err=True)  # fmt: skip
            return EXIT_ERROR
        typer.echo(f"best: trial {best['trial']}, error {best['values'][0]:.4g} rad; "
                   f"wrote {target / 'tuned.yaml'}")  # fmt: skip
        if study["best_is_start"]:
            typer.echo("note: the scenario's own values are the best found (no trial beat them "
                       "on the training runs)")  # fmt: skip
        if study["limited_by_range"]:
            typer.echo(f"note: limited by its range: {', '.join(sorted(study['limited_by_range']))}"
                       " at an end of the searched range")  # fmt: skip
        if not study["convergence"]["converged"]:
            typer.echo(f"note: not converged by the rule ({study['convergence']['rule']})")
        return EXIT_OK

    _guard(body, "tune")


@app.command()
def report(
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("results/report"),
    quick: Annotated[
        bool, typer.Option("--quick", help="Short horizons and few seeds (CI).")
    ] = False,
    set_: SetOption = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Worker processes (default: all cores).")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
) -> None:
    """Reproduce the paper's figures and check its claims; writes REPORT.md with figures.

    The full report runs case 1 and case 2 over 300 s on 10 seeds each, tunes every law five
    times under each tested condition and runs the tuned laws on held-out seeds: 1 h 18 min on
    2 cores as last measured (docs/results.md), of which the tuning about 55 min; its runs are
    reused by content hash on the next call.
    """

    def body() -> int:
        from robtrack.ownership import claim_output

        claim_output(out, "report")  # before the report's heavy imports
        from robtrack.report import build_report

        # progress on stderr: a bar on a terminal, plain lines in a log (-q: none)
        path = build_report(out, quick=quick, overrides=set_ or [], workers=workers,
                            progress=not quiet)  # fmt: skip
        typer.echo(f"wrote {path}")
        return EXIT_OK

    _guard(body, "report")


@app.command()
def threshold(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file (theorem1 or theorem2).")],
    set_: SetOption = None,
    set_file: SetFileOption = None,
    horizon: Annotated[
        float, typer.Option("--horizon", help="Each frozen run's length [s].")
    ] = 20.0,
    low: Annotated[float, typer.Option("--low", help="The bracket's low end.")] = 0.1,
    high: Annotated[float, typer.Option("--high", help="The bracket's high end.")] = 1000.0,
    tolerance: Annotated[
        float, typer.Option("--tolerance", help="Stop once high/low ≤ 1 + this.")
    ] = 0.05,
    seeds: Annotated[
        list[int] | None,
        typer.Option(
            "--seed", help="Switching seeds to run each φ on (repeat; default: the scenario's)."
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """The frozen-estimate stability threshold φ*: the estimate held at φ (its start and its
    projection), the loop run for --horizon seconds at each trial φ, bisected on a log scale.
    Prints the bracket and every run; writes nothing."""

    def body() -> int:
        from robtrack.threshold import describe, frozen_threshold

        given = _overrides(set_file, set_)
        result = _in_file(scenario, lambda: frozen_threshold(
            scenario, given, low, high, tolerance, horizon, seeds))  # fmt: skip
        if as_json:
            typer.echo(result.as_json())
        else:
            for line in describe(result):
                typer.echo(line)
        return EXIT_OK

    _guard(body)


@app.command()
def examples(
    copy: Annotated[
        Path | None,
        typer.Option(
            "--copy",
            help="Copy every shipped scenario and sweep into this folder "
            "(created if absent; nothing is overwritten).",
            metavar="DIR",
        ),
    ] = None,
) -> None:
    """List the shipped scenarios and sweeps (run one by its path under configs/), or copy them
    all into a folder of yours to edit."""

    def body() -> int:
        from robtrack.examples import CONFIGS, copy_examples, shipped

        if copy is not None:
            written = copy_examples(copy)
            typer.echo(f"copied {len(written)} files into {copy}/ (e.g. robtrack run "
                       f"{copy / 'case1.yaml'})")  # fmt: skip
            return EXIT_OK
        typer.echo(f"shipped with robtrack, in {CONFIGS}:")
        for example in shipped():
            kind = "sweep   " if example.sweep else "scenario"
            typer.echo(f"  {example.path:<32} {kind} {example.summary}")
        typer.echo("robtrack examples --copy DIR copies them all into DIR to edit.")
        return EXIT_OK

    _guard(body)


@app.command()
def validate(
    files: Annotated[list[Path], typer.Argument(help="Scenario YAML files.")],
    set_: SetOption = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
) -> None:
    """Check scenarios without running them (a sweep: every run's scenario and P)."""

    def body() -> int:
        from robtrack.errors import InputError
        from robtrack.scenario import load_scenario, read_yaml
        from robtrack.sweep import load_sweep

        def check(path: Path) -> str:
            if "base" in read_yaml(path):
                _, runs = load_sweep(path, set_ or [])  # every cell's scenario validated
                # a cell's runs differ only in their seed, so each cell is built once
                cells = list({id(run.cell): run.cell for run in runs}.values())
                from robtrack.batch import Progress
                from robtrack.simulation import build_system

                bar = Progress(len(cells), enabled=not quiet and len(cells) > 1, verb="checked")
                try:
                    for cell in cells:
                        build_system(cell)
                        bar.update([{"status": "ok"}])
                finally:
                    bar.close()  # a refusal's line starts on a clean line
                scenarios = "scenario" if len(cells) == 1 else "scenarios"
                return f"sweep of {len(runs)} runs, {len(cells)} distinct {scenarios} checked"
            scenario = load_scenario(path, set_ or [])
            from robtrack.simulation import build_system

            build_system(scenario)
            return "scenario"

        failed = 0
        for path in files:
            try:
                kind = _in_file(path, lambda p=path: check(p))
            except InputError as exc:
                typer.echo(_error_line(exc), err=True)
                failed += 1
            else:
                typer.echo(f"{path}: ok ({kind})")
        return EXIT_INVALID if failed else EXIT_OK

    _guard(body)


@app.command()
def plot(
    trace: Annotated[Path, typer.Argument(help="A trace.h5 written by robtrack run.")],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default: figures/ beside the trace)."),
    ] = None,
    fmt: Annotated[str, typer.Option("--format", help="png | pdf | svg")] = "png",
) -> None:
    """Figures from a saved trace."""

    def body() -> int:
        from robtrack.errors import InputError
        from robtrack.ownership import claim_output

        if not trace.is_file():
            raise InputError(f"{trace}: file not found")
        # robtrack writes its figures only into a folder of figures it wrote (or a new one)
        folder = claim_output(out or trace.parent / "figures", "figures")
        from robtrack.io import read_trace
        from robtrack.plots import FORMATS, plot_run

        if fmt not in FORMATS:
            raise InputError(f"--format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
        try:
            data = read_trace(trace)
        except (OSError, KeyError) as exc:
            raise InputError(f"{trace}: not a robtrack trace ({exc})") from None
        from robtrack.ownership import mark_figures

        name = trace.parent.name
        mark_figures(folder)
        for path in plot_run(data, folder, name, fmt):
            typer.echo(f"wrote {path}")
        return EXIT_OK

    _guard(body)


def main() -> None:
    """Console-script entry point: a usage error is one line (exit 2), a run whose stdout
    reader left ends quietly."""
    try:  # recent typer vendors its own click
        from typer._click import exceptions as click_exceptions
    except ImportError:  # pragma: no cover - older typer on the real click
        from click import exceptions as click_exceptions

    try:
        code = app(standalone_mode=False)
    except click_exceptions.NoArgsIsHelpError as exc:
        typer.echo(exc.ctx.get_help() if exc.ctx else "robtrack --help")
        sys.exit(EXIT_INVALID)
    except click_exceptions.UsageError as exc:
        command = exc.ctx.command_path if exc.ctx else "robtrack"
        typer.echo(_error_line(f"{exc.format_message()} (see '{command} --help')"), err=True)
        sys.exit(EXIT_INVALID)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    sys.exit(code if isinstance(code, int) else EXIT_OK)
