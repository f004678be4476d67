"""Tuning a law's gains by one seeded procedure and one budget for every law (Optuna).

A comparison of control laws is only as fair as the effort spent on each: a law run at its
default gains against one tuned by hand says more about the defaults than about the law. So
every registered law declares the keys a tuner may search (``ControllerSpec.tunables``, with
ranges, log scale for gains, bandwidths and rates) and :func:`tune` searches them all the same
way:

- **budget**: ``trials`` trials × ``seeds`` training seeds, stated in every output; a trial
  interrupted by a kill is not counted and is run again on resume;
- **training seeds** ``TRAINING_SEED_BASE + k`` (k < ``seeds``): disjoint from every seed a
  result is reported on (:func:`check_held_out`; every shipped study's seeds are far below);
- **objectives** (:data:`OBJECTIVES`):

  - ``final_error``: minimise the steady-state error, the median over the training seeds of
    max_j RMS e_j over the final window (``output.final_window``) [rad], subject to a peak
    torque budget (``torque_budget``: max over seeds and joints of peak |τ_j| ≤ budget [N·m]),
    and optionally a cap on torque variation after the transient (``variation_budget``
  [N·m/s], against chattering), with Optuna's TPE sampler and its constraint handling;
  - ``front``: the Pareto front of that error against peak |τ| [N·m] (NSGA-II);
  - ``front_variation``: the front of that error against the torque variation after the
    transient [N·m/s], the chattering measure (NSGA-II);

  in both, a trial any of whose training runs diverged or failed is infeasible;
- **the sampler's seed** (``sampler_seed``) is recorded; trials run in parallel on the sweeps'
  workers (:func:`robtrack.batch.worker_pool`: local processes or a Dask cluster) in rounds of
  ``round_size`` (2): a round's trials are asked together and told in trial order once all have
  finished, so the sequence of trials depends on the seed and the round size, never on the
  workers' count or timing (a study tuned on 1 worker or 8 is the same study); each trial is
  asked by a sampler seeded from the sampler's seed and the trial's place in the sequence
  (:func:`trial_sampler_seed`), so the study lives in ``study.db`` (Optuna's SQLite storage)
  and resumes after a kill to the uninterrupted study's sequence (TPE; a kill between two
  tells of one round, a window of milliseconds, leaves a round split and the rest of it is
  asked anew).

Outputs in the study's folder: ``study.db``, ``trials.csv`` (every finished trial: its keys, its
metrics, feasible or not), ``tuned.yaml`` (the best feasible trial's keys as dotted
``--set`` keys, usable with ``robtrack run --set-file`` and ``compare --set-file``), ``front.csv``
(the Pareto front, objective ``front``) and ``study.json`` (settings, budget, seeds, sampler,
best trial, code hash).
"""

from __future__ import annotations

import itertools
import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from robtrack import polish
from robtrack.errors import InputError

#: training seeds are TRAINING_SEED_BASE + k: far above every seed a result is reported on
TRAINING_SEED_BASE = 10**12
#: what ``tune`` minimises (see the module's docstring)
OBJECTIVES = ("final_error", "front", "front_variation")
#: each front objective's second axis: the trial metric and its column name in front.csv
FRONT_EFFORT = {"front": "peak_torque", "front_variation": "torque_variation"}
#: the error [rad] an infeasible trial is told (diverged or failed runs; over the torque budget
#: its measured error is kept, the constraint marks it)
INFEASIBLE_ERROR = 1e3


@dataclass(frozen=True)
class TuneSettings:
    """How one law is tuned; equal for every law of a comparison but for ``law``."""

    law: str
    trials: int = 40
    #: training seeds per trial
    seeds: int = 3
    objective: str = "final_error"
    #: peak |τ_j| ≤ this [N·m] for a feasible trial (None: no budget)
    torque_budget: float | None = None
    #: the largest joint's torque variation after the transient ≤ this [N·m/s] (a cap on
    #: chattering; None: none). A run shorter than ``output.transient`` cannot meet it.
    variation_budget: float | None = None
    sampler_seed: int = 0
    workers: int = 1
    #: trials asked together, run in parallel and told in trial order once all have finished:
    #: the sequence of trials depends on the sampler's seed and this, never on the workers'
    #: count or timing (more workers than this idle)
    round_size: int = 2
    #: stop once the best feasible objective improved by less than this fraction over the last
    #: ``patience_per_parameter`` × (parameters searched) trials, ``trials`` being then the most
    #: it may take (None: the fixed budget ``trials``; the outputs say whether it converged by
    #: the rule at :data:`CONVERGENCE_TOLERANCE`)
    tolerance: float | None = None
    #: the convergence rule's window per parameter searched (a 7-parameter law looks back
    #: further than a 2-parameter one)
    patience_per_parameter: int = 10
    #: multi-fidelity training horizons [s], increasing: every trial runs the first; a trial
    #: goes on to the next only if it is feasible there and in the best 1/``reduction_factor``
    #: of the trials that reached it (asynchronous successive halving); only a trial that
    #: finished the last horizon can be feasible. Empty: the scenario's own horizon alone.
    horizons: tuple[float, ...] = ()
    #: successive halving's η: about one trial in η goes on to the next horizon
    reduction_factor: int = 3
    #: a trial one of whose training runs at the longest horizon has the drift verdict
    #: "drifting" (:mod:`robtrack.drift`) is infeasible: gains that drift are not chosen
    no_drifting: bool = False
    #: instead of sampling, run the law's one-parameter hand family
    #: (``ControllerSpec.hand_family``) at each factor of :data:`FAMILY_FACTORS` whose point
    #: lies within the searched ranges, after the scenario's own values (factor 1): the
    #: yardstick a tuned law must be at least as good as
    hand_family: bool = False
    #: the sampler after the queued trials: "tpe" (Optuna's TPE, which reads the trials'
    #: constraints) or "cmaes" (CMA-ES from the best feasible trial told before it starts,
    #: told :func:`ranked_value`: CMA-ES ranks values and knows no constraints)
    sampler: str = "tpe"
    #: queue the hand family's points after the scenario's own values, then sample: the search
    #: starts from the law's one-knob family (its best a sampler's start)
    family_first: bool = False
    #: the most times each end of a parameter's range is pushed out (× or ÷
    #: :data:`robtrack.search_space.WIDEN_FACTOR` on a log scale) while the incumbent sits at
    #: it (within 5 % of the range on its scale): the declared ranges do not decide where the
    #: search stops; 0: they do, and the outputs say which parameters were limited by them
    widen: int = 0
    #: after the sampler's ``trials``, at most this many trials of compass search about the best
    #: feasible one (:mod:`robtrack.polish`), until its step is below
    #: :data:`robtrack.polish.MIN_STEP` of each range: the phase that converges (0: none)
    polish: int = 0

    @property
    def budget(self) -> int:
        """Simulations the study runs at most: trials × training seeds."""
        return self.trials * self.seeds

    def check(self) -> None:
        from robtrack.controllers import CONTROLLERS

        if self.law not in CONTROLLERS:
            import difflib

            from robtrack.chain import safe_label

            close = difflib.get_close_matches(self.law, list(CONTROLLERS), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise InputError(f"--law: unknown controller {safe_label(self.law)!r}{hint}; known: "
                             f"{', '.join(CONTROLLERS)}")  # fmt: skip
        if not CONTROLLERS[self.law].tunables:
            raise InputError(f"--law: {self.law} declares nothing to tune (its registry "
                             "entry's tunables)")  # fmt: skip
        if self.objective not in OBJECTIVES:
            raise InputError(f"--objective: expected one of {', '.join(OBJECTIVES)}, "
                             f"got {self.objective!r}")  # fmt: skip
        if self.tolerance is not None and not 0 < self.tolerance < 1:
            raise InputError("--tolerance: needs a fraction between 0 and 1")
        for name in ("trials", "seeds", "workers", "round_size", "patience_per_parameter"):
            if getattr(self, name) < 1:
                raise InputError(f"--{name.replace('_', '-')}: needs a positive number")
        if self.torque_budget is not None and not self.torque_budget > 0:
            raise InputError("--torque-budget: needs a positive number [N·m]")
        if self.variation_budget is not None and not self.variation_budget > 0:
            raise InputError("--variation-budget: needs a positive number [N·m/s]")
        horizons = self.horizons
        if len(horizons) > MAX_HORIZONS or not all(
            isinstance(h, int | float) and math.isfinite(h) and h > 0 for h in horizons
        ):
            raise InputError(f"--horizons: needs at most {MAX_HORIZONS} positive numbers [s]")
        if any(b <= a for a, b in itertools.pairwise(horizons)):
            raise InputError("--horizons: needs increasing horizons [s]")
        if self.reduction_factor < 2:
            raise InputError("--reduction-factor: needs a whole number of at least 2")
        if self.sampler not in SAMPLERS:
            from robtrack.chain import safe_label

            raise InputError(f"--sampler: expected one of {', '.join(SAMPLERS)}, "
                             f"got {safe_label(str(self.sampler))!r}")  # fmt: skip
        if self.sampler == "cmaes" and self.objective in FRONT_EFFORT:
            raise InputError("--sampler: cmaes minimises one objective; a front needs tpe")
        if not 0 <= self.widen <= MAX_WIDENINGS:
            raise InputError(f"--widen: needs a whole number from 0 to {MAX_WIDENINGS}")
        if self.widen and self.sampler == "cmaes":
            raise InputError("--widen: CMA-ES keeps one search space; widening needs tpe")
        if not 0 <= self.polish <= MAX_POLISH_TRIALS:
            raise InputError(f"--polish: needs a whole number of trials from 0 to "
                             f"{MAX_POLISH_TRIALS}")  # fmt: skip
        if self.polish and (self.objective in FRONT_EFFORT or self.hand_family):
            raise InputError("--polish: refines one objective's best trial; not with a front "
                             "objective or --hand-family")  # fmt: skip
        if (self.hand_family or self.family_first) and not CONTROLLERS[self.law].hand_family:
            raise InputError(f"--hand-family: {self.law} declares no hand family (its registry "
                             "entry's hand_family)")  # fmt: skip


#: the samplers a study may use (:class:`TuneSettings`' ``sampler``)
SAMPLERS = ("tpe", "cmaes")
#: the most times a study may push out each end of a range (4⁴ = 256× on a log scale)
MAX_WIDENINGS = 4
#: the most compass-search trials a study may take after its sampler's
MAX_POLISH_TRIALS = 100_000
#: the most training horizons a multi-fidelity study may have
MAX_HORIZONS = 8
#: the hand family's factors s: √2 steps from 1/8 to 8
FAMILY_FACTORS = tuple(2.0 ** (k / 2) for k in range(-6, 7))
#: the user attribute that holds a hand-family trial's factor
FAMILY_ATTRIBUTE = "family_factor"


class OtherStudyError(InputError):
    """The study folder holds a study of other settings (or of other code: the scenario hash
    covers robtrack's sources), which a resume must not extend."""


def training_seeds(count: int) -> list[int]:
    """The training seeds of a study with ``count`` seeds per trial."""
    return [TRAINING_SEED_BASE + k for k in range(count)]


def check_held_out(test_seeds: Sequence[int], seeds_per_trial: int) -> None:
    """Refuse test seeds that a tuning study trained on (InputError naming one)."""
    shared = sorted(set(test_seeds) & set(training_seeds(seeds_per_trial)))
    if shared:
        raise InputError(f"seed {shared[0]} is a training seed of the tuning study: results "
                         "must be reported on held-out seeds")  # fmt: skip


def checked_overrides(trial: Any, space: Mapping[str, Any], n: int,
                      ranges: Mapping[str, tuple[float, float]], law: str,
                      db: Path, widen: int = 0) -> dict[str, Any]:  # fmt: skip
    """The scenario keys of ``trial``, rebuilt from its Optuna parameters: exactly the study's
    search space for ``n`` joints (:mod:`robtrack.search_space`), each a finite number within
    the study's range (pushed out at most ``widen`` times at each end) and drawn from the
    distribution robtrack asks with."""
    from optuna.distributions import FloatDistribution

    from robtrack.search_space import suggested_values, widenings
    from robtrack.study_storage import UntrustedStudyError

    used: set[str] = set()

    def value(name: str, low: float, high: float, log: bool) -> float:
        found = trial.params.get(name)
        distribution = trial.distributions.get(name)
        asked = (getattr(distribution, "low", None), getattr(distribution, "high", None))
        if (not isinstance(found, int | float) or isinstance(found, bool)
                or not isinstance(distribution, FloatDistribution)
                or widenings(asked, (low, high), log, widen) is None
                or distribution != FloatDistribution(*asked, log=log)
                or not math.isfinite(found) or not asked[0] <= found <= asked[1]):  # fmt: skip
            raise UntrustedStudyError(f"{db}: trial {trial.number}'s parameter {name} is "
                                      f"not within {law}'s declared range "
                                      f"[{low:g}, {high:g}]")  # fmt: skip
        used.add(name)
        return float(found)

    overrides = suggested_values(value, space, n, ranges)
    if set(trial.params) != used:
        raise UntrustedStudyError(f"{db}: trial {trial.number} holds parameters that are not "
                                  f"{law}'s tunables")  # fmt: skip
    return overrides


#: the relative improvement under which a study's best is taken as settled (the convergence
#: rule's default tolerance, also used to say whether a fixed budget converged)
CONVERGENCE_TOLERANCE = 0.01


def best_curve(trials: Sequence[Any]) -> list[float | None]:
    """The best feasible objective after each of ``trials`` (completed, in number order):
    None until a trial is feasible."""
    best = math.inf
    curve: list[float | None] = []
    for trial in trials:
        if trial.values and _feasible(trial):
            best = min(best, trial.values[0])
        curve.append(None if math.isinf(best) else best)
    return curve


def converged(curve: Sequence[float | None], patience: int, tolerance: float) -> bool:
    """Whether the best objective improved by less than ``tolerance`` (relative) over the last
    ``patience`` trials of ``curve`` (and there were that many after the first feasible one)."""
    if len(curve) <= patience:
        return False
    now, then = curve[-1], curve[-1 - patience]
    if now is None or then is None:
        return False
    return now >= (1.0 - tolerance) * then


def trial_metrics(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """A trial's outcome from its training runs' results (as the sweep's workers return them):
    ``error`` [rad] (median over seeds of max_j RMS e_j over the final window), ``peak_torque``
    [N·m] (max over seeds and joints), ``torque_variation`` [N·m/s] (median over seeds of the
    largest joint's) and how many runs ``diverged`` or ``failed``."""
    summaries = [r["summary"] for r in results if r["status"] == "ok"]
    diverged = sum(r["status"] == "diverged" for r in results)
    failed = sum(r["status"] == "error" for r in results)

    def largest(summary: dict[str, Any], key: str) -> float:
        values = [v for v in summary[key] if v is not None and not math.isnan(v)]
        return max(values) if values else math.nan

    metrics: dict[str, Any] = {"diverged": diverged, "failed": failed,
                               "error": math.nan, "peak_torque": math.nan,
                               "torque_variation": math.nan}  # fmt: skip
    if summaries and not diverged and not failed:
        metrics["error"] = statistics.median(largest(s, "rms_error_final") for s in summaries)
        metrics["peak_torque"] = max(largest(s, "peak_torque") for s in summaries)
        metrics["torque_variation"] = statistics.median(
            largest(s, "torque_variation_rate") for s in summaries
        )
    errors = [r["error"] for r in results if r["error"]]
    if errors:
        metrics["first_error"] = errors[0]
    return metrics


def _objective_values(metrics: dict[str, Any], objective: str) -> list[float]:
    feasible = not metrics["diverged"] and not metrics["failed"]
    error = metrics["error"] if feasible and math.isfinite(metrics["error"]) else INFEASIBLE_ERROR
    if objective in FRONT_EFFORT:
        effort = metrics[FRONT_EFFORT[objective]]
        return [error, effort if feasible and math.isfinite(effort) else 1e12]
    return [error]


#: the names of a trial's constraints, in :func:`_constraints`' order
CONSTRAINTS = ("runs_lost", "over_torque_budget", "over_variation_budget", "horizons_short",
               "runs_drifting")  # fmt: skip


def _constraints(metrics: dict[str, Any], settings: TuneSettings, horizons_short: int = 0,
                 drifting: int = 0) -> list[float]:  # fmt: skip
    """≤ 0 each when the trial is feasible (Optuna's convention): no training run lost, the
    peak torque and the torque variation within their budgets, every training horizon reached
    (``horizons_short``: those it did not go on to) and, with ``settings.no_drifting``, no
    training run drifting at the longest (``drifting``: how many did)."""

    def over(value: float, budget: float | None) -> float:
        if budget is None:
            return 0.0
        return value - budget if math.isfinite(value) else 1e12

    return [float(metrics["diverged"] + metrics["failed"]),
            over(metrics["peak_torque"], settings.torque_budget),
            over(metrics["torque_variation"], settings.variation_budget),
            float(horizons_short), float(drifting if settings.no_drifting else 0)]  # fmt: skip


def drifting_runs(results: Sequence[dict[str, Any]]) -> int:
    """How many of a trial's training runs finished with the drift verdict "drifting"."""
    return sum(r["status"] == "ok" and r["summary"].get("drift_verdict") == "drifting"
               for r in results)  # fmt: skip


def promoted(value: float | None, competing: Sequence[float | None], reduction_factor: int) -> bool:
    """Successive halving's promotion rule (asynchronous, as Li et al. 2020's ASHA and Optuna's
    SuccessiveHalvingPruner state it): a trial whose objective at a horizon is ``value`` (None:
    infeasible there) goes on when it is among the best ⌊n/η⌋ of the ``competing`` values of
    the n trials that reached that horizon, itself included (the best one while n < 2η)."""
    if value is None or not math.isfinite(value):
        return False
    ranked = sorted(math.inf if v is None else v for v in competing)
    index = max(0, len(ranked) // reduction_factor - 1)
    return value <= ranked[index]


def rung_overrides(horizon: float, final_window: float, transient: float) -> list[tuple[str, Any]]:
    """A training run's horizon and windows at a multi-fidelity horizon [s]: the scenario's
    final window and transient, shortened to half and a quarter of the horizon when longer."""
    return [("simulation.t_final", float(horizon)),
            ("output.final_window", min(final_window, horizon / 2)),
            ("output.transient", min(transient, horizon / 4))]  # fmt: skip


#: the trial metrics trials.csv shows (what :func:`trial_metrics` measures)
_METRIC_COLUMNS = ("diverged", "failed", "error", "peak_torque", "torque_variation")


def _feasible(trial: Any) -> bool:
    return all(c <= 0.0 for c in trial.user_attrs.get("constraints", [1.0]))


def _best_feasible(trials: Sequence[Any]) -> Any:
    """The feasible trial of smallest objective among completed ``trials`` (None: none is)."""
    return min((t for t in trials if _feasible(t)), key=lambda t: t.values[0], default=None)


def _study_key(settings: TuneSettings, scenario_hash: str,
               ranges: Mapping[str, tuple[float, float]]) -> dict[str, Any]:  # fmt: skip
    # what a resumed study must share with the stored one (the worker count may change); the
    # ranges searched, so that a resume searches the same space
    key = {k: v for k, v in asdict(settings).items() if k != "workers"}
    key["horizons"] = list(settings.horizons)  # as the storage's JSON gives it back
    return {**key, "scenario_hash": scenario_hash,
            "ranges": {name: list(bounds) for name, bounds in ranges.items()}}  # fmt: skip


def tune(
    scenario_path: str | Path,
    settings: TuneSettings,
    out: str | Path,
    overrides: Sequence[str] = (),
    progress: bool = True,
    stop_after: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    pool: Any = None,
) -> dict[str, Any]:
    """Tune ``settings.law`` on the scenario (with ``overrides``) into ``out``, resuming the
    study found there; returns study.json's content. ``stop_after``: tell at most that many
    trials in this call (tests; an interrupted study). The trials run on ``executor``'s workers
    (:func:`robtrack.batch.worker_pool`: "local" processes, or "dask" with ``scheduler``'s
    cluster or a local one), or on ``pool``, a worker pool the caller opened and keeps open
    across studies (each pool's start costs its workers about a second)."""
    if executor not in ("local", "dask"):
        raise InputError(f"--executor: expected 'local' or 'dask', got {executor!r}")
    import warnings

    from robtrack import provenance
    from robtrack.io import write_json, write_text
    from robtrack.scenario import parse_override, scenario_from_dict
    from robtrack.sweep import scenario_hash
    from robtrack.yaml_files import dump_yaml, read_yaml

    settings.check()
    from robtrack.controllers import CONTROLLERS

    spec = CONTROLLERS[settings.law]
    base = read_yaml(scenario_path)
    base.setdefault("name", Path(scenario_path).stem)
    applied: list[tuple[str, Any]] = []
    for text in overrides:
        parts, value = parse_override(text)
        applied.append((".".join(parts), value))
    applied.append(("controller.type", settings.law))
    if spec.needs_P:  # new gains need their own P: solved per run, as robtrack run would
        applied.append(("controller.P", "solve"))
    where = str(scenario_path)
    base_dir = Path(scenario_path).resolve().parent
    # a relative robot description is the scenario file's: resolve it once, for every run
    scenario = scenario_from_dict(base, where, [f"{k}={json.dumps(v)}" for k, v in applied],
                                  base_dir)  # fmt: skip
    # the workers rebuild each run's scenario from this tree (a resolved description path)
    base = scenario.model_dump()
    n = scenario.robot.joints
    seeds = training_seeds(settings.seeds)
    from robtrack.search_space import search_space, start_point, study_ranges

    space = search_space(settings.law, scenario.observer.type)
    # the scenario's own values are the first trial; the ranges are widened to hold them
    start = start_point(scenario, space, n)
    ranges = study_ranges(space, n, start)
    key = _study_key(settings, scenario_hash(scenario), ranges)
    out = Path(out)
    if any(c in str(out.absolute()) for c in "?#%"):
        # the study's storage is an SQLite URL: these would be read as its query or fragment
        raise InputError(f"--out: a study folder's path cannot hold '?', '#' or '%' "
                         f"({out.name!r})")  # fmt: skip

    import optuna

    from robtrack.io import owned_folder
    from robtrack.study_storage import (
        RoundWriter,
        Snapshot,
        StoredStudy,
        check_binding,
        open_study,
        retire_unfinished,
        working_copy,
    )

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    # the constraints are set for the outputs and the feasibility of the best trial; CMA-ES is
    # told ranked_value, which carries them
    warnings.filterwarnings("ignore", message="Constraints have been set, but CmaEsSampler")

    directions = ["minimize"] * (2 if settings.objective in FRONT_EFFORT else 1)
    with owned_folder(out, "tune") as out:
        db = out / "study.db"
        sampler = _sampler(settings, settings.sampler_seed)
        stored_study = open_study(db, directions, sampler)
        # a kill between a round's tells and its study.json leaves at most a round's trials
        # unvouched for: a round of the sampler, or of compass search (two polls a parameter)
        slack = max(settings.round_size, 2 * len(ranges) if settings.polish else 0)
        check_binding(db, out / "study.json", stored_study, key, slack=slack)
        stored = stored_study.user_attrs.get("settings")
        if stored is None:
            stored_study.set_user_attr("settings", key)
        elif stored != key:
            changed = sorted(k for k in key if stored.get(k) != key[k])
            raise OtherStudyError(f"{out}: holds a study of other settings "
                                  f"({', '.join(changed)}): tune into another folder")  # fmt: skip
        # trials a killed process left queued or running never finished: they do not count
        retire_unfinished(stored_study)
        # the rounds work on a copy in memory, written back to study.db after each round
        study = working_copy(stored_study, sampler)
        store = StoredStudy(stored_study)
        _enqueue_start(study, start)
        trials = settings.trials
        if settings.hand_family or settings.family_first:
            if start is None:
                option = "--hand-family" if settings.hand_family else "--family-first"
                raise InputError(f"{option}: the scenario's {settings.law} gains are not a "
                                 "point of the search space: no family starts there")  # fmt: skip
            points = family_points(space, n, start, ranges, spec.hand_family)
            _enqueue_family(study, points)
            if settings.hand_family:
                trials = len(points) + 1  # the start is the family's factor 1
        done = len(study.get_trials(deepcopy=False,
                                    states=(optuna.trial.TrialState.COMPLETE,)))  # fmt: skip
        remaining = max(0, trials - done)
        if stop_after is not None:
            remaining = min(remaining, stop_after)

        context = _StudyContext(
            settings, space, ranges, n, start, settings.horizons or (scenario.simulation.t_final,)
        )
        if stop_after is None and _should_stop(study, context):
            remaining = 0  # converged before (a resume of a finished study runs nothing)

        def record() -> Callable[[], dict[str, Any]]:
            # the study as this round left it, taken here: the writer reads the snapshot while
            # the next round's trials are asked and told
            snapshot = Snapshot.of(study)
            return lambda: _write_outputs(snapshot, context, out, store, seeds,
                                          scenario_path, overrides, key, spec,
                                          provenance.code_hash(), write_json, write_text,
                                          dump_yaml)  # fmt: skip

        with RoundWriter() as writer:

            def after_round() -> bool:
                writer.submit(record())
                return _should_stop(study, context)

            def persist_round() -> bool:  # a polish round: its step, not the rule, stops it
                writer.submit(record())
                return False

            rungs = [rung_overrides(h, scenario.output.final_window, scenario.output.transient)
                     for h in settings.horizons] or [[]]  # fmt: skip
            _run_trials(study, remaining, settings, base, applied, seeds, n, where, progress,
                        done, time.perf_counter(), executor, scheduler, pool, after_round,
                        context, rungs)  # fmt: skip
            told = len(_complete(study)) - done
            allowance = None if stop_after is None else stop_after - told
            while settings.polish and (allowance is None or allowance > 0):
                complete = _complete(study)
                if len(complete) < trials and not _should_stop(study, context):
                    break  # the sampler's phase was cut short (stop_after): it comes first
                spent = polish.state(complete, _best_feasible(complete)).trials
                if spent >= settings.polish:
                    break  # its budget spent: the next round is not worked out
                poll = _polish_round(complete, context)
                if poll is None:
                    break
                points = poll.points[: settings.polish - spent]
                if allowance is not None:  # a round runs whole or not at all in this call
                    if len(points) > allowance:
                        break
                    allowance -= len(points)
                for point in points:
                    study.enqueue_trial(
                        point,
                        user_attrs={
                            polish.STEP_ATTRIBUTE: poll.step,
                            polish.ROUND_ATTRIBUTE: poll.index,
                        },
                    )
                # one round of every poll, run together; the convergence rule is the step's
                phase = f" (compass search, round {poll.index + 1}, step {poll.step:.3g})"
                _run_trials(study, len(points), replace(settings, round_size=len(points)), base,
                            applied, seeds, n, where, progress, len(complete),
                            time.perf_counter(), executor, scheduler, pool, persist_round,
                            context, rungs, phase)  # fmt: skip
            if writer.last is None:  # a study with nothing to run writes its outputs now
                writer.submit(record())
        summary = writer.last.result()
    return summary


@dataclass(frozen=True)
class _StudyContext:
    """What a study searches: its settings, space, ranges and joints, and its start point."""

    settings: TuneSettings
    space: Mapping[str, Any]
    ranges: Mapping[str, tuple[float, float]]
    n: int
    start: Mapping[str, float] | None
    #: the training horizons [s] (one: the scenario's own)
    horizons: tuple[float, ...]

    @property
    def dimensions(self) -> int:
        return len(self.ranges)

    @property
    def patience(self) -> int:
        return self.settings.patience_per_parameter * self.dimensions


def _polish_round(complete: Sequence[Any], context: _StudyContext) -> Any:
    """The compass search's next round after ``complete`` (None: converged or no start), its
    steps measured on the study's ranges, its polls within the ranges the next trial is asked
    with."""
    from robtrack.search_space import parameters

    settings = context.settings
    allowed = (next_ranges(complete, context.space, context.n, context.ranges, settings.widen)
               if settings.widen else context.ranges)  # fmt: skip
    return polish.next_round(
        complete,
        _best_feasible(complete),
        parameters(context.space, context.n),
        context.ranges,
        allowed,
    )


def asked_ranges(trial: Any) -> dict[str, tuple[float, float]]:
    """The ranges ``trial`` was asked with (its Optuna distributions)."""
    return {name: (d.low, d.high) for name, d in trial.distributions.items()}


def next_ranges(complete: Sequence[Any], space: Mapping[str, Any], n: int,
                base: Mapping[str, tuple[float, float]], widen: int) -> dict[str, Any]:  # fmt: skip
    """The ranges the next trial is asked with, from the trials told (``complete``, by number):
    :func:`robtrack.search_space.widened_ranges` from the last one's, about the best feasible."""
    from robtrack.search_space import widened_ranges

    last = asked_ranges(complete[-1]) if complete else None
    best = _best_feasible(complete)
    return widened_ranges(space, n, base, last, None if best is None else best.params, widen)


def _complete(study: Any) -> list[Any]:
    import optuna

    return sorted(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)),
                  key=lambda t: t.number)  # fmt: skip


def _should_stop(study: Any, context: _StudyContext) -> bool:
    tolerance = context.settings.tolerance
    return tolerance is not None and converged(best_curve(_complete(study)), context.patience,
                                               tolerance)  # fmt: skip


#: the user attribute of a trial's kernel time [s] (robtrack.metrics' wall_time_s, summed)
KERNEL_ATTRIBUTE = "kernel_s"
#: the user attribute that marks the trial of the scenario's own values
START_ATTRIBUTE = "scenario_start"


def _enqueue_start(study: Any, start: Mapping[str, float] | None) -> None:
    """Queue the scenario's own values as the next trial, unless a completed or queued trial
    holds them already (a resume after a kill during it queues them again)."""
    import optuna

    if start is None:
        return
    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.WAITING)
    if any(t.user_attrs.get(START_ATTRIBUTE) for t in study.get_trials(deepcopy=False,
                                                                       states=states)):  # fmt: skip
        return
    study.enqueue_trial(dict(start), user_attrs={START_ATTRIBUTE: True})


def family_points(space: Mapping[str, Any], n: int, start: Mapping[str, float],
                  ranges: Mapping[str, tuple[float, float]],
                  family: Mapping[str, float]) -> list[tuple[float, dict[str, float]]]:  # fmt: skip
    """The hand family's points but the start (factor 1): (s, parameters) for each factor s
    of :data:`FAMILY_FACTORS` whose point lies within ``ranges``, each family key × s**its
    exponent (every joint of a per-joint key), the other parameters at ``start``."""
    from robtrack.search_space import parameter_names

    names = parameter_names(space, n)
    found = []
    for factor in FAMILY_FACTORS:
        if factor == 1.0:
            continue
        point = dict(start)
        for key, exponent in family.items():
            for name in names[f"controller.{key}"]:
                point[name] = start[name] * factor**exponent
        if all(ranges[name][0] <= v <= ranges[name][1] for name, v in point.items()):
            found.append((factor, point))
    return found


def _enqueue_family(study: Any, points: Sequence[tuple[float, dict[str, float]]]) -> None:
    """Queue the family's points not yet completed or queued (a resume queues the rest)."""
    import optuna

    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.WAITING)
    had = {t.user_attrs.get(FAMILY_ATTRIBUTE) for t in study.get_trials(deepcopy=False,
                                                                       states=states)}  # fmt: skip
    for factor, point in points:
        if factor not in had:
            study.enqueue_trial(point, user_attrs={FAMILY_ATTRIBUTE: factor})


def trial_sampler_seed(sampler_seed: int, index: int) -> int:
    """The seed of the sampler that asks a study's trial ``index`` (0-based, in the order trials
    are asked, counting the completed ones only): numpy's ``SeedSequence([sampler_seed,
    index])``. A sampler's only state is its random stream (what it learns is the study's
    completed trials, read from the storage), so a resumed study asks what the uninterrupted
    one asked."""
    import numpy as np

    return int(np.random.SeedSequence([sampler_seed, index]).generate_state(1)[0])


def _sampler(settings: TuneSettings, seed: int, study: Any = None) -> Any:
    import optuna

    # the trials' constraints (trial.set_constraint) reach TPE and NSGA-II: ≤ 0 is feasible
    if settings.objective in FRONT_EFFORT:
        return optuna.samplers.NSGAIISampler(seed=seed)
    if settings.sampler == "cmaes":
        import warnings

        best = None if study is None else _best_feasible(_complete(study))
        with warnings.catch_warnings():  # x0 and sigma0: deprecated in Optuna 5, kept until 6
            warnings.simplefilter("ignore", FutureWarning)
            return optuna.samplers.CmaEsSampler(
                x0=None if best is None else dict(best.params), sigma0=CMAES_SIGMA,
                seed=seed, n_startup_trials=0, warn_independent_sampling=False)  # fmt: skip
    return optuna.samplers.TPESampler(seed=seed)


#: CMA-ES's initial step on the search space mapped to [0, 1] per parameter (log parameters in
#: log): a tenth of each range about its start
CMAES_SIGMA = 0.1


def ranked_value(error: float, constraints: Sequence[float]) -> float:
    """What CMA-ES is told: the error [rad] of a feasible trial; else ``INFEASIBLE_ERROR`` ×
    the weight of what it violated (a horizon not reached 1, each budget broken 2, a run lost
    8, :data:`CONSTRAINTS`' order), plus the error reached, so that a trial good at a short
    horizon that did not go on ranks after every feasible trial and before one that broke a
    budget, and a lost run last."""
    lost, torque, variation, short, drifting = constraints
    violated = 8 if lost > 0 else (2 * ((torque > 0) + (variation > 0) + (drifting > 0))
                                   + (short > 0))  # fmt: skip
    if not violated:
        return error
    reached = error if math.isfinite(error) else INFEASIBLE_ERROR
    return INFEASIBLE_ERROR * violated + min(reached, INFEASIBLE_ERROR)


def _run_trials(study: Any, count: int, settings: TuneSettings, base: dict[str, Any],
                applied: list[tuple[str, Any]], seeds: list[int], n: int, where: str,
                progress: bool, done_before: int, start: float, executor: str,
                scheduler: str | None, pool: Any = None,
                after_round: Callable[[], bool] | None = None,
                context: _StudyContext | None = None,
                rungs: Sequence[Sequence[tuple[str, Any]]] = ((),),
                phase: str = "") -> None:  # fmt: skip
    """Ask, run and tell at most ``count`` trials, ``settings.workers`` at a time, over the
    search space of ``context``; ``after_round`` is called once each round's trials are all
    told, and no further round starts once it returns True (the study converged).

    ``rungs``: each training horizon's overrides, shortest first (one empty entry: a single
    horizon). A round's trials run a horizon together; which go on is decided in trial order
    from the trials told before and this round's earlier ones (:func:`promoted`), so the
    study stays independent of the workers' count and timing. ``phase``: what the progress
    line adds after the law's name (a compass-search round)."""
    from robtrack import provenance
    from robtrack.batch import RunTask, _refuse_other_code
    from robtrack.search_space import search_space, suggested_values

    expected = provenance.code_hash()
    space = context.space if context is not None else search_space(settings.law, None)
    ranges = context.ranges if context is not None else None
    stop = [False]
    last = len(rungs) - 1

    def end_round() -> None:
        if after_round is not None and after_round():
            stop[0] = True

    def suggestions(trial: Any) -> dict[str, Any]:
        def suggest(name: str, low: float, high: float, log: bool) -> float:
            return trial.suggest_float(name, low, high, log=log)

        asked = ranges
        if settings.widen and ranges is not None:
            asked = next_ranges(_complete(study), space, n, ranges, settings.widen)
        values = suggested_values(suggest, space, n, asked)
        trial.set_user_attr("overrides", values)
        return values

    from robtrack.controllers import CONTROLLERS

    needs_P = CONTROLLERS[settings.law].needs_P

    def solved_P(trial: Any, values: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
        # a law's P depends on its gains, not on the seed or horizon: solved here once per
        # trial, not in each worker that runs one of its runs (a solve costs 40 ms, about a
        # 10 s run's kernel time); the same solver on the same inputs gives the same P. Gains
        # the solve refuses are left to the runs, which fail with its message as before.
        if not needs_P:
            return ()
        from robtrack.lmi.for_scenario import resolve_P
        from robtrack.sweep import build_run_scenario

        try:
            scenario = build_run_scenario(base, (*applied, *values.items()), "P", where)
            return (("controller.P", resolve_P(scenario).P.tolist()),)
        except InputError:
            return ()

    solved: dict[int, tuple[tuple[str, Any], ...]] = {}  # trial number → its P's override

    def tasks_of(trial: Any, values: dict[str, Any], rung: int) -> list[RunTask]:
        if trial.number not in solved:
            solved[trial.number] = solved_P(trial, values)
        suffix = f"__h{rung}" if last else ""
        return [RunTask(f"trial{trial.number:05d}__seed{seed}{suffix}", base,
                        (*applied, *rungs[rung], *values.items(), *solved[trial.number],
                         ("switching.seed", seed)),
                        f"tune-{settings.law}/trial{trial.number}", where, "", None, False)
                for seed in seeds]  # fmt: skip

    def checked(results: list[dict[str, Any]]) -> dict[str, Any]:
        for result in results:
            _refuse_other_code(result, expected)
        return trial_metrics(results)

    def finish(trial: Any, metrics: dict[str, Any], reached: int, rung_errors: list[Any],
               drifting: int, kernel_s: float) -> None:  # fmt: skip
        trial.set_user_attr("metrics", metrics)
        # the kernels' own time over every horizon the trial ran [s]: what the tuning would
        # cost if nothing but the simulation took time (a measure, never an input)
        trial.set_user_attr(KERNEL_ATTRIBUTE, kernel_s)
        if last:
            trial.set_user_attr("rung_errors", rung_errors)
        limits = _constraints(metrics, settings, last - reached, drifting)
        trial.set_user_attr("constraints", limits)
        for name, value in zip(CONSTRAINTS, limits, strict=True):
            trial.set_constraint(name, value)
        values = _objective_values(metrics, settings.objective)
        if settings.sampler == "cmaes":
            values = [ranked_value(metrics["error"], limits)]
        study.tell(trial, values)

    told = 0
    terminal = progress and count > 0 and sys.stderr.isatty()
    bar = None
    if terminal:  # rich's live bar, up before the first round's compiles and runs
        from robtrack.batch import Progress

        bar = Progress(count, label=f"robtrack tune {settings.law}{phase}", verb="trials told",
                       first="starting (compiles, workers)")  # fmt: skip

    def report() -> None:
        if not progress:
            return
        elapsed = time.perf_counter() - start
        left = elapsed / told * (count - told) if told else math.nan
        eta = "?" if math.isnan(left) else f"{left:.0f} s"
        feasible = [t for t in study.get_trials(deepcopy=False) if t.values and _feasible(t)]
        best = min((t.values[0] for t in feasible), default=math.nan)
        shown = "no feasible trial yet" if math.isnan(best) else f"best error {best:.4g} rad"
        if bar is not None:
            bar.note = shown
            bar.update([{"status": "ok"}])
            return
        sys.stderr.write(
            f"robtrack tune {settings.law}{phase}: trial {done_before + told}/"
            f"{done_before + count}, {shown}, left {eta}\n"
        )
        sys.stderr.flush()

    if count == 0:
        return

    def ask(index: int) -> Any:
        study.sampler = _sampler(settings, trial_sampler_seed(settings.sampler_seed, index),
                                 study)  # fmt: skip
        return study.ask()

    def rounds() -> Iterator[list[Any]]:
        # each round's trials are asked before any of them is told, and told in trial order
        asked = 0
        while asked < count and not stop[0]:
            size = min(settings.round_size, count - asked)
            yield [ask(done_before + asked + k) for k in range(size)]
            asked += size

    def run_round(trials: list[Any],
                  run_all: Callable[[Iterable[list[RunTask]]], list[Any]]) -> None:  # fmt: skip
        nonlocal told
        values = [suggestions(trial) for trial in trials]
        # the objective at each horizon of every trial told before (None: infeasible there)
        before = [t.user_attrs.get("rung_errors") or [] for t in _complete(study)] if last else []
        state = [{"reached": 0, "errors": [], "metrics": None, "drifting": 0, "kernel_s": 0.0}
                 for _ in trials]  # fmt: skip
        live = list(range(len(trials)))
        for rung in range(last + 1):
            # a generator: on a pool, a trial's runs start as soon as its P is solved, and the
            # next trial's solve overlaps them (every trial was asked before: no number moves)
            results = run_all(tasks_of(trials[i], values[i], rung) for i in live)
            going = []
            for i, result in zip(live, results, strict=True):
                metrics = checked(result)
                entry = state[i]
                entry["reached"], entry["metrics"] = rung, metrics
                entry["kernel_s"] += sum(float(r["summary"].get("wall_time_s") or 0.0)
                                         for r in result if r["summary"])  # fmt: skip
                if rung == last:
                    entry["drifting"] = drifting_runs(result)
                    continue
                ok = all(v <= 0 for v in _constraints(metrics, settings)[:3])
                error = metrics["error"] if ok and math.isfinite(metrics["error"]) else None
                entry["errors"].append(error)
                # competitors: the trials told before that reached this horizon, and this
                # round's earlier trials (the decision is made in trial order)
                competing = [e[rung] for e in before if len(e) > rung]
                competing += [state[k]["errors"][rung] for k in range(i + 1)
                              if len(state[k]["errors"]) > rung]  # fmt: skip
                if promoted(error, competing, settings.reduction_factor):
                    going.append(i)
            live = going
            if not live:
                break
        for trial, entry in zip(trials, state, strict=True):
            finish(
                trial,
                entry["metrics"],
                entry["reached"],
                entry["errors"],
                entry["drifting"],
                entry["kernel_s"],
            )
            told += 1
            report()
        end_round()

    try:
        _execute(rounds, run_round, settings, executor, scheduler, pool)
    finally:
        if bar is not None:
            bar.close()


def _execute(rounds: Callable[[], Iterator[list[Any]]], run_round: Callable[..., None],
             settings: TuneSettings, executor: str, scheduler: str | None,
             pool: Any) -> None:  # fmt: skip
    """Run every round: here (one worker), on ``pool``, or on a pool of its own."""
    from robtrack.batch import execute_batch

    if pool is None and executor != "dask" and settings.workers <= 1:
        for trials in rounds():
            run_round(trials, lambda batches: [execute_batch(b) for b in batches])
        return

    def run_rounds(workers: Any) -> None:
        def run_all(batches: Iterable[list[Any]]) -> list[Any]:
            # one future per run, not per trial: a round's last horizon often holds one trial,
            # whose seeds then share the workers instead of waiting on one of them
            futures = [[workers.submit([task]) for task in batch] for batch in batches]
            pending = {future for batch in futures for future in batch}
            while pending:
                pending -= workers.first_done(pending)
            return [[row for future in batch for row in future.result()] for batch in futures]

        for trials in rounds():
            run_round(trials, run_all)

    if pool is not None:
        run_rounds(pool)
        return
    from robtrack.batch import worker_pool

    with worker_pool(executor, scheduler, settings.workers) as opened:
        run_rounds(opened)


def _write_outputs(snapshot: Any, context: _StudyContext, out: Path, stored: Any,
                   seeds: list[int], scenario_path: str | Path, overrides: Sequence[str],
                   key: dict[str, Any], spec: Any, code_hash: str, write_json: Any,
                   write_text: Any, dump_yaml: Any) -> dict[str, Any]:  # fmt: skip
    """Store the snapshot's new trials in ``stored`` (study.db, a
    :class:`robtrack.study_storage.StoredStudy`), then write the outputs that vouch for them
    and read them: trials.csv, front.csv, tuned.yaml, study.json."""
    import optuna

    from robtrack import __version__
    from robtrack.rows import write_csv
    from robtrack.search_space import limited_by_range, parameters
    from robtrack.study_storage import binding

    stored.persist(snapshot.trials)
    settings, n = context.settings, context.n
    tunables = parameters(context.space, n)
    complete = snapshot.complete
    db = out / "study.db"
    # every trial's keys rebuilt from its parameters, checked against the study's space and
    # ranges: what the outputs say never comes from what the storage holds besides
    keys = {t.number: checked_overrides(t, context.space, n, context.ranges, settings.law, db,
                                        settings.widen)
            for t in complete}  # fmt: skip
    rows = []
    for trial in complete:
        metrics = trial.user_attrs.get("metrics", {})
        metrics = metrics if isinstance(metrics, dict) else {}
        reached = _reached(trial, context)
        rows.append({"trial": trial.number, "feasible": _feasible(trial),
                     **({"horizon": context.horizons[reached]} if len(context.horizons) > 1
                        else {}),
                     **{k: v for k, v in metrics.items() if k in _METRIC_COLUMNS},
                     **{f"param_{k}": v for k, v in sorted(trial.params.items())}})  # fmt: skip
    write_csv(out / "trials.csv", rows)
    feasible = [t for t in complete if _feasible(t)]
    best = _best_feasible(feasible)
    front: list[Any] = []
    if settings.objective in FRONT_EFFORT:
        effort = FRONT_EFFORT[settings.objective]
        front = sorted((t for t in snapshot.best_trials if _feasible(t)),
                       key=lambda t: t.values[0])  # fmt: skip
        write_csv(out / "front.csv", [{"trial": t.number, "error": t.values[0],
                                       effort: t.values[1],
                                       **keys[t.number]} for t in front])  # fmt: skip
        # tuned.yaml: the front's smallest error (its members all meet the budgets)
    start = next((t for t in complete if t.user_attrs.get(START_ATTRIBUTE)), None)
    curve = best_curve(complete)
    tolerance = settings.tolerance or CONVERGENCE_TOLERANCE
    # the ranges the search had at its end (the last trial's: the declared ones but where the
    # study pushed an end out)
    searched = asked_ranges(complete[-1]) if complete and settings.widen else dict(context.ranges)
    limited = {} if best is None else limited_by_range(best.params, context.space, n,
                                                        searched)  # fmt: skip
    if best is not None:
        tuned = {"controller.type": settings.law, **keys[best.number]}
        if spec.needs_P:
            tuned["controller.P"] = "solve"
        header = (f"# robtrack tune: {settings.law}, trial {best.number} of {len(complete)}, "
                  f"objective {settings.objective}; use with --set-file\n")  # fmt: skip
        if start is not None and best.number == start.number:
            header += "# the scenario's own values: no trial was better on the training runs\n"
        if limited:
            header += (f"# limited by its range: {', '.join(sorted(limited))} at an end of the "
                       "searched range\n")  # fmt: skip
        write_text(out / "tuned.yaml", header + dump_yaml(tuned, sort_keys=False))
    elif (out / "tuned.yaml").exists():
        (out / "tuned.yaml").unlink()  # no feasible trial: no stale gains either
    summary = {
        "law": settings.law,
        "scenario": str(scenario_path),
        "overrides": list(overrides),
        "settings": key,
        "sampler": {
            "name": snapshot.sampler,
            "seed": settings.sampler_seed,
            "seed_of_trial": "numpy SeedSequence([seed, index]).generate_state(1)[0]",
            "library": f"optuna {optuna.__version__}",
        },
        "budget": {
            "trials": settings.trials,
            "seeds_per_trial": settings.seeds,
            "simulations": settings.budget,
        },
        "training_seeds": seeds,
        "trials_complete": len(complete),
        "trials_feasible": len(feasible),
        "best": None
        if best is None
        else {
            "trial": best.number,
            "values": list(best.values),
            "overrides": keys[best.number],
            "metrics": best.user_attrs["metrics"],
        },
        "storage": binding(key, complete),
        "search_space": {
            name: {"low": low, "high": high, "log": tunables[name].log}
            for name, (low, high) in context.ranges.items()
        },
        # where the study pushed an end out (settings.widen): each such parameter's range as
        # the last trial was asked it
        "widened": {
            name: {"low": searched[name][0], "high": searched[name][1]}
            for name in context.ranges
            if tuple(searched[name]) != tuple(context.ranges[name])
        },
        "start": None
        if start is None
        else {
            "trial": start.number,
            "parameters": dict(start.params),
            "feasible": _feasible(start),
            "values": list(start.values),
            "metrics": start.user_attrs.get("metrics"),
        },
        "start_unavailable": (
            None
            if context.start is not None
            else "a scenario value is not a point of the search space (a full "
            "matrix gain, an unset value, or ≤ 0 on a log scale)"
        ),
        "best_is_start": best is not None and start is not None and best.number == start.number,
        "hand_family": None
        if not settings.hand_family
        else {
            "keys": {f"controller.{k}": e for k, e in spec.hand_family.items()},
            "factors": sorted({float(t.user_attrs.get(FAMILY_ATTRIBUTE, 1.0)) for t in complete}),
            "best_factor": None
            if best is None
            else float(best.user_attrs.get(FAMILY_ATTRIBUTE, 1.0)),
        },
        "limited_by_range": limited,
        "convergence": {
            "rule": (
                f"best feasible objective improved by less than {tolerance:g} (relative) "
                f"over the last {context.patience} trials "
                f"({settings.patience_per_parameter} per parameter searched)"
            ),
            "tolerance": tolerance,
            "patience": context.patience,
            "stopping": settings.tolerance is not None,
            "converged": converged(curve, context.patience, tolerance),
        },
        "polish": None
        if not settings.polish
        else polish.summary(
            complete,
            best,
            settings.polish,
            best is not None and _polish_round(complete, context) is None,
        ),
        "convergence_curve": curve,
        "fidelity": _fidelity(complete, context),
        # Σ of the trials' kernel time [s]: the study's kernel-bound time is this / workers
        "kernel_seconds": sum(float(t.user_attrs.get(KERNEL_ATTRIBUTE) or 0.0) for t in complete),
        "front_size": len(front),
        "provenance": {"robtrack_version": __version__, "code_hash": code_hash},
    }
    write_json(out / "study.json", summary)
    return summary


def _reached(trial: Any, context: _StudyContext) -> int:
    """The index of the longest training horizon a trial ran."""
    if len(context.horizons) < 2:
        return 0
    constraints = trial.user_attrs.get("constraints") or []
    where = CONSTRAINTS.index("horizons_short")
    short = int(constraints[where]) if len(constraints) > where else 0
    return len(context.horizons) - 1 - short


def _fidelity(complete: Sequence[Any], context: _StudyContext) -> dict[str, Any]:
    """The study's training horizons, how many trials ran each, and what they cost in simulated
    seconds (against every trial running every seed at the longest horizon)."""
    horizons = context.horizons
    seeds = context.settings.seeds
    reached = [_reached(t, context) for t in complete]
    simulated = sum(sum(horizons[: k + 1]) for k in reached) * seeds
    full = len(complete) * horizons[-1] * seeds
    return {
        "horizons": list(horizons),
        "reduction_factor": context.settings.reduction_factor if len(horizons) > 1 else None,
        "trials_per_horizon": [sum(k >= i for k in reached) for i in range(len(horizons))],
        "simulated_seconds": simulated,
        "share_of_single_fidelity": simulated / full if full else None,
        "no_drifting": context.settings.no_drifting,
    }
