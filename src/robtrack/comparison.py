"""The report's comparison at equal tuning effort: every law tuned by :mod:`robtrack.tuning`
under the conditions it is then tested under, run on held-out seeds and compared pairwise
(:mod:`robtrack.stats`).

The procedure, the same for every law of :data:`TUNED_LAWS`:

- tuned on case 1 under each condition of :func:`conditions` (``ideal``: exact sensing and
  continuous control; ``sensing``: :data:`SENSING`; ``long``: the long horizon), at each
  peak-torque budget of the plan
  (:data:`TORQUE_BUDGETS` [N·m] in the full report, the larger one alone in its quick form),
  with the torque variation after the transient capped at :data:`VARIATION_BUDGET` [N·m/s]
  (against gains that buy error with chattering): TPE with sampler seed 0, ``trials`` (at
  least ``trials_per_parameter`` per parameter searched) × ``seeds`` training runs on the
  training seeds 10¹² + k, reaching the condition's tested horizon by successive halving over
  its training horizons (:class:`Condition`), so gains that diverge or break a budget over the
  tested horizon are not chosen; then again, the same way, with each other sampler seed of the
  plan, whose gains run on the same held-out seeds to show whether a verdict survives another
  tuning run;
- each law's best feasible gains at a budget become a sweep variant ``<law>@<budget>``; a law
  with no feasible trial at a budget has no variant there (and the report says so);
- the variants run on seeds 0 … N−1, which the tuning never saw, under the condition they were
  tuned under (case 2 with the ideal condition's gains); every budget is checked again on
  those runs (:func:`broken_budgets`), and a variant that breaks one there is infeasible at
  this budget and not ranked;
- the paper's laws are compared with each other law at the same budget, seed by seed, on the
  final-window RMS error of each joint: Wilcoxon signed-rank, Holm over the table's family,
  bootstrap interval of the median difference, 5 % equivalence tolerance
  (:func:`robtrack.stats.compare_paired`); and over tuning runs × seeds, the probability of
  improvement (:func:`restart_comparisons`).
"""

from __future__ import annotations

import contextlib
import json
import statistics
from collections.abc import Collection, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

#: every law the report compares (the paper's two first)
TUNED_LAWS = ("theorem1", "theorem2", "hinf", "computed_torque", "adrc", "slotine_li",
              "pd_gravity_dirty", "dcal", "gsopd", "loria")  # fmt: skip
PAPER_LAWS = ("theorem1", "theorem2")
#: peak |τ_j| budgets [N·m] each law is tuned under (the default laws' peaks on case 1 are
#: about 55–215 N·m)
TORQUE_BUDGETS = (150.0, 300.0)
#: the cap on torque variation after the transient [N·m/s] (the default Theorem 1's is about
#: 350–850)
VARIATION_BUDGET = 500.0
#: realistic sensing for the held-out runs: a 12-bit encoder, control sampled at 1 kHz
SENSING = {"sensing.counts_per_revolution": 4096, "control.period": 0.001}


@dataclass(frozen=True)
class Condition:
    """What the laws are tuned under and then tested under: the held-out runs' conditions on
    top of case 1 (``overrides``), reached in training through ``horizons`` [s] (multi-fidelity
    successive halving, :mod:`robtrack.tuning`; the last is the held-out runs' horizon)."""

    name: str
    horizons: tuple[float, ...]
    overrides: Mapping[str, Any] = field(default_factory=dict)
    #: a trial with a training run that drifts at the longest horizon is infeasible
    no_drifting: bool = False


def conditions(short: tuple[float, ...], long: tuple[float, ...],
               sensing: bool) -> tuple[Condition, ...]:  # fmt: skip
    """The report's three conditions: ``ideal`` (exact sensing, continuous control, training
    horizons ``short``), ``sensing`` (:data:`SENSING`, the same horizons; when ``sensing``) and
    ``long`` (training horizons ``long``)."""
    found = [Condition("ideal", short)]
    if sensing:
        found.append(Condition("sensing", short, dict(SENSING)))
    # the drift verdict is measured on the held-out runs, not a constraint of the long
    # condition: over 300 s it calls training runs of every law drifting (Theorem 1's estimate
    # only grows; ADRC, without an estimate, had 2 of 3 and 1 of 3 training runs drifting at
    # its two candidates that reached 300 s), so it would leave no law feasible gains
    found.append(Condition("long", long))
    return tuple(found)


@dataclass(frozen=True)
class TuningPlan:
    """The budget every law gets: trials × training seeds under each condition, at each
    peak-torque budget of ``budgets`` [N·m]."""

    trials: int
    seeds: int
    conditions: tuple[Condition, ...]
    budgets: tuple[float, ...] = TORQUE_BUDGETS
    #: each law is tuned once per sampler seed: seed 0's gains are the report's tuned laws, the
    #: others replicate the tuning to test whether a comparison's verdict survives another run
    sampler_seeds: tuple[int, ...] = (0,)
    #: equal in effect, not in count: a law searching d parameters gets at least this many
    #: trials per parameter (TPE's ten random start-up trials leave a 13-parameter law few
    #: guided ones at 30); 0: ``trials`` for every law
    trials_per_parameter: int = 0
    #: successive halving's η over each condition's training horizons
    reduction_factor: int = 3
    #: each study's sampler (:data:`robtrack.tuning.SAMPLERS`)
    sampler: str = "tpe"
    #: each study runs the law's hand family first, then samples from its best
    family_first: bool = False
    #: after its sampler's trials, each study runs compass search about its best feasible trial
    #: (:mod:`robtrack.polish`) for at most this many trials per parameter searched (0: none)
    polish_per_parameter: int = 0

    def trials_for(self, parameters: int) -> int:
        """The trials of a law that searches ``parameters`` parameters."""
        return max(self.trials, self.trials_per_parameter * parameters)


def label(law: str, budget: float) -> str:
    """A tuned variant's name: ``adrc@150``."""
    return f"{law}@{budget:g}"


def study_folder(out: Path, condition: str, law: str, budget: float, seed: int) -> Path:
    """Where the tuning of ``law`` at ``budget`` under ``condition`` with sampler seed ``seed``
    lives: ``out/<condition>/<law>-<budget>/`` (seed 0) or
    ``out/<condition>/sampler-seed-<s>/<law>-<budget>/``."""
    folder = out / condition
    if seed != 0:
        folder = folder / f"sampler-seed-{seed}"
    return folder / f"{law}-{budget:g}"


#: studies tuned at once on the report's shared pool: one study's rounds leave the workers
#: idle while its sampler asks and its horizons wait for their slowest run, and a second
#: study's runs fill those gaps (each study stays a function of its own settings and seed)
STUDIES_AT_ONCE = 2


def tune_every_law(
    configs: Path, out: Path, plan: TuningPlan, user: Sequence[str], workers: int | None,
    progress: bool, hand_family: bool = False,
) -> dict[str, dict[int, dict[str, dict[str, Any]]]]:  # fmt: skip
    """Tune every law of :data:`TUNED_LAWS` at every budget with every sampler seed of the plan
    under every condition, into :func:`study_folder` (resumed when there), on one pool of
    workers, :data:`STUDIES_AT_ONCE` studies at a time; condition → sampler seed → label →
    study.json content. ``hand_family``: run each law's one-parameter hand family instead of
    sampling (the protocol's yardstick)."""
    import os
    import sys
    from concurrent.futures import ThreadPoolExecutor

    from robtrack.batch import worker_pool
    from robtrack.tuning import TuneSettings

    count = workers or os.cpu_count() or 1
    jobs = []
    for condition in plan.conditions:
        given = [f"{k}={json.dumps(v)}" for k, v in condition.overrides.items()]
        for seed in plan.sampler_seeds:
            for law in TUNED_LAWS:
                for budget in plan.budgets:
                    parameters = _parameters(configs / "case1.yaml", law)
                    settings = TuneSettings(
                        law=law,
                        trials=plan.trials_for(parameters),
                        seeds=plan.seeds,
                        torque_budget=budget,
                        variation_budget=VARIATION_BUDGET,
                        sampler_seed=seed,
                        workers=count,
                        horizons=condition.horizons,
                        reduction_factor=plan.reduction_factor,
                        no_drifting=condition.no_drifting,
                        hand_family=hand_family,
                        sampler=plan.sampler,
                        family_first=plan.family_first and not hand_family,
                        polish=0 if hand_family else plan.polish_per_parameter * parameters,
                    )
                    folder = study_folder(out, condition.name, law, budget, seed)
                    where = (condition.name, seed, label(law, budget))
                    jobs.append((where, (configs / "case1.yaml", settings, folder,
                                         [*given, *user])))  # fmt: skip

    def run(job: tuple[Any, Any], pool: Any) -> dict[str, Any]:
        (condition, seed, name), arguments = job
        if progress:
            what = "hand family of" if hand_family else "tuning"
            print(f"robtrack report: {what} {name} under {condition} ({arguments[1].trials} "
                  f"trials × {plan.seeds} seeds, sampler seed {seed})", file=sys.stderr,
                  flush=True)  # fmt: skip
        return _tune_or_retune(arguments, pool)

    # every condition and sampler seed has its entry, even with no law to tune
    studies: dict[str, dict[int, dict[str, dict[str, Any]]]] = {
        c.name: {seed: {} for seed in plan.sampler_seeds} for c in plan.conditions}  # fmt: skip
    with worker_pool("local", None, count) if count > 1 else contextlib.nullcontext() as pool:
        if pool is None:
            results = [run(job, None) for job in jobs]
        else:
            threads = ThreadPoolExecutor(STUDIES_AT_ONCE)
            try:
                results = list(threads.map(lambda job: run(job, pool), jobs))
            finally:
                # on Ctrl-C or a failure no study waits for another: the pool's exit stops
                # the workers, and the other thread's study ends with them
                threads.shutdown(wait=False, cancel_futures=True)
    for ((condition, seed, name), _), study in zip(jobs, results, strict=True):
        studies[condition][seed][name] = study
    return studies


def _tune_or_retune(arguments: tuple[Any, ...], pool: Any) -> dict[str, Any]:
    """One study (resumed when there); a study of other code or settings in the report's own
    folder is tuned again from scratch, as the report's sweeps re-run their runs after a change
    of code (only a folder robtrack's tune wrote is removed)."""
    import shutil

    from robtrack.ownership import marker_kind
    from robtrack.tuning import OtherStudyError, tune

    try:
        return tune(*arguments, progress=False, pool=pool)
    except OtherStudyError:
        folder = arguments[2]
        if marker_kind(folder) != "tune":
            raise
        shutil.rmtree(folder)
        return tune(*arguments, progress=False, pool=pool)


def _parameters(scenario: Path, law: str) -> int:
    """The parameters a study of ``law`` on ``scenario`` searches (per-joint keys count once
    per joint)."""
    from robtrack.scenario import load_scenario
    from robtrack.search_space import parameter_names, search_space

    loaded = load_scenario(scenario)
    names = parameter_names(search_space(law, loaded.observer.type), loaded.robot.joints)
    return sum(len(v) for v in names.values())


def tuned_variants(studies: Mapping[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Sweep variants from the studies' best feasible trials (label → overrides)."""
    from robtrack.controllers import CONTROLLERS

    variants = {}
    for name, study in studies.items():
        if study["best"] is None:
            continue
        law = study["law"]
        variant = {"controller.type": law, **study["best"]["overrides"]}
        if CONTROLLERS[law].needs_P:
            variant["controller.P"] = "solve"
        variants[name] = variant
    return variants


def _largest(summary: dict[str, Any], key: str) -> float:
    values = [v for v in summary[key] if v is not None]
    return max(values) if values else float("nan")


def budget_of(variant: str) -> float | None:
    """The peak-torque budget [N·m] a variant ``<law>@<budget>`` was tuned at (None: not a
    tuned variant)."""
    _, at, budget = variant.partition("@")
    try:
        return float(budget) if at else None
    except ValueError:
        return None


def broken_budgets(summaries: Sequence[dict[str, Any]], budget: float | None) -> list[str]:
    """The budgets a tuned variant's held-out runs break, each with its number, by the
    statistics the tuning held it to (:func:`robtrack.tuning.trial_metrics`): a run diverged,
    the peak |τ_j| over runs and joints above ``budget`` [N·m], the median over runs of the
    largest joint's torque variation after the transient above :data:`VARIATION_BUDGET`
    [N·m/s]. Empty: feasible at this budget."""
    broken = []
    diverged = sum(bool(s["diverged"]) for s in summaries)
    if diverged:
        broken.append(f"{diverged} of {len(summaries)} diverged")
    ok = [s for s in summaries if not s["diverged"]]
    if ok:
        peak = max(_largest(s, "peak_torque") for s in ok)
        if budget is not None and peak > budget:
            broken.append(f"peak {peak:.4g} > {budget:g} N·m")
        variation = _median([_largest(s, "torque_variation_rate") for s in ok])
        if variation > VARIATION_BUDGET:
            broken.append(f"variation {variation:.4g} > {VARIATION_BUDGET:g} N·m/s")
    return broken


def infeasible_variants(runs: Sequence[dict[str, Any]]) -> dict[str, list[str]]:
    """Per tuned variant of ``runs`` whose held-out runs break a budget: what they break."""
    by_variant: dict[str, list[dict[str, Any]]] = {}
    for run in runs:
        by_variant.setdefault(run["variant"], []).append(run["summary"])
    found = {}
    for variant, summaries in by_variant.items():
        broken = broken_budgets(summaries, budget_of(variant))
        if broken and budget_of(variant) is not None:
            found[variant] = broken
    return found


def variant_table(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per variant (in order): runs, diverged, drift verdicts of the ok runs, and per joint the
    median and 95 % bootstrap interval of the final-window RMS e, the median transient RMS e,
    peak |τ| and torque variation."""
    from collections import Counter

    from robtrack.stats import median_interval

    by_variant: dict[str, list[dict[str, Any]]] = {}
    for run in runs:
        by_variant.setdefault(run["variant"], []).append(run["summary"])
    rows = []
    for variant, summaries in by_variant.items():
        ok = [s for s in summaries if not s["diverged"]]
        verdicts = Counter(str(s.get("drift_verdict") or "–") for s in ok)
        row: dict[str, Any] = {
            "variant": variant, "runs": len(summaries), "diverged": len(summaries) - len(ok),
            "drift": ", ".join(f"{v} {n}" for v, n in sorted(verdicts.items())) or "–",
            "broken": broken_budgets(summaries, budget_of(variant)),
        }  # fmt: skip
        if ok:
            n = len(ok[0]["rms_error_final"])
            row["final"] = [median_interval([s["rms_error_final"][j] for s in ok])
                            for j in range(n)]  # fmt: skip
            for key, name in (("rms_error_transient", "transient"), ("peak_torque", "peak"),
                              ("torque_variation_rate", "variation")):  # fmt: skip
                row[name] = [_median([s[key][j] for s in ok]) for j in range(n)]
        rows.append(row)
    return rows


def _median(values: Sequence[float | None]) -> float:
    finite = [v for v in values if v is not None and v == v]
    return statistics.median(finite) if finite else float("nan")


def _law_pairs(by: Mapping[str, Any]) -> Iterator[tuple[float, str, str, Any, Any]]:
    """(budget, paper law, other law, the paper law's entry, the other's) of ``by`` (variant
    ``<law>@<budget>`` → anything), at the budgets the variants were tuned at, in order: each
    paper law against every other tuned law once (Theorem 2 is not compared with Theorem 1 a
    second time)."""
    budgets = dict.fromkeys(float(name.partition("@")[2]) for name in by if "@" in name)
    for budget in budgets:
        for index, paper in enumerate(PAPER_LAWS):
            a = by.get(label(paper, budget))
            if a is None:
                continue
            for other in TUNED_LAWS:
                b = by.get(label(other, budget))
                if other in PAPER_LAWS[: index + 1] or b is None:
                    continue
                yield budget, paper, other, a, b


def paired_comparisons(runs: Sequence[dict[str, Any]]) -> list[Any]:
    """Each paper law against each other law at the same budget, per joint, on final-window
    RMS e over the held-out seeds: one family (Holm) for the whole study. A variant whose
    held-out runs break a budget (:func:`infeasible_variants`: a divergence among them) is
    not ranked; :func:`unranked_pairs` names those pairs."""
    from robtrack.stats import compare_paired

    by = _finished_by_variant(runs, skip=set(infeasible_variants(runs)))
    family: dict[str, tuple[list[float], list[float]]] = {}
    for budget, paper, other, a, b in _law_pairs(by):
        _add_joints(family, f"{label(paper, budget)} vs {other}", a, b)
    return compare_paired(family) if family else []


def _finished_by_variant(runs: Sequence[dict[str, Any]], skip: Collection[str] = ()
                         ) -> dict[str, dict[int, dict[str, Any]]]:  # fmt: skip
    """Variant → seed → summary of the runs that did not diverge (variants in ``skip`` left
    out)."""
    by: dict[str, dict[int, dict[str, Any]]] = {}
    for run in runs:
        if not run["summary"]["diverged"] and run["variant"] not in skip:
            by.setdefault(run["variant"], {})[run["seed"]] = run["summary"]
    return by


def _add_joints(family: dict[str, tuple[list[float], list[float]]], name: str,
                a: Mapping[int, dict[str, Any]],
                b: Mapping[int, dict[str, Any]]) -> None:  # fmt: skip
    """``name, joint j`` → both sides' final-window RMS e over the seeds a and b share (none
    with fewer than two)."""
    seeds = sorted(set(a) & set(b))
    if len(seeds) < 2:
        return
    for j in range(len(a[seeds[0]]["rms_error_final"])):
        family[f"{name}, joint {j + 1}"] = (
            [a[s]["rms_error_final"][j] for s in seeds],
            [b[s]["rms_error_final"][j] for s in seeds],
        )


#: the yardsticks a tuning is checked against (held-out study suffix → what it is)
YARDSTICKS = {"family": "the law's one-parameter hand family", "4x": "4× the trials"}


def yardstick_plans(plan: TuningPlan) -> dict[str, TuningPlan]:
    """The tunings a protocol's result must be at least as good as, under its first condition
    with its first sampler seed: the hand family (run with ``hand_family``) and the same
    protocol given 4× its trials."""
    first = (plan.conditions[0],)
    seed = plan.sampler_seeds[:1]
    return {"family": replace(plan, conditions=first, sampler_seeds=seed),
            "4x": replace(plan, conditions=first, sampler_seeds=seed, trials=4 * plan.trials,
                          trials_per_parameter=4 * plan.trials_per_parameter,
                          polish_per_parameter=4 * plan.polish_per_parameter)}  # fmt: skip


def yardstick_comparisons(
    tuned: Sequence[dict[str, Any]], yardsticks: Mapping[str, Sequence[dict[str, Any]]]
) -> list[Any]:
    """Each tuned variant against the same variant of each yardstick (name → its held-out runs
    on the same seeds), per joint, on final-window RMS e over the seeds neither diverged: one
    Holm family. "larger": the protocol's gains are worse than the yardstick's beyond the 5 %
    tolerance: its budget is not enough for that law."""
    from robtrack.stats import compare_paired

    mine = _finished_by_variant(tuned)
    family: dict[str, tuple[list[float], list[float]]] = {}
    for name, runs in yardsticks.items():
        theirs = _finished_by_variant(runs)
        for variant, a in mine.items():
            _add_joints(family, f"{variant} vs {name}", a, theirs.get(variant, {}))
    return compare_paired(family) if family else []


def unranked_pairs(runs: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    """The pairs of :func:`paired_comparisons` left unranked, each with the reason: ("theorem1@150
    vs adrc", "adrc@150 infeasible at this budget (peak 406 > 150 N·m)")."""
    infeasible = infeasible_variants(runs)
    variants = {run["variant"]: True for run in runs}
    found = []
    for budget, paper, other, _, _ in _law_pairs(variants):
        reasons = [f"{name} infeasible at this budget ({'; '.join(infeasible[name])})"
                   for name in (label(paper, budget), label(other, budget))
                   if name in infeasible]  # fmt: skip
        if reasons:
            found.append((f"{label(paper, budget)} vs {other}", "; ".join(reasons)))
    return found


def restart_comparisons(by_restart: Mapping[int, Sequence[dict[str, Any]]]) -> list[Any]:
    """Each paper law against each other law at the same budget, per joint, on final-window
    RMS e over every restart (tuning run: sampler seed → its held-out runs) × the held-out seeds
    all of them ran; a diverged run is a loss (:func:`robtrack.stats.compare_restarts`), and so
    is every run of a tuning run whose gains break a budget on the held-out runs
    (:func:`infeasible_variants`): a procedure that picks infeasible gains loses there, and one
    that found no feasible gains (no variant in that restart) loses on every seed."""
    from robtrack.stats import compare_restarts

    # variant → restart → seed → the joint's metrics (None: diverged or infeasible)
    by: dict[str, dict[int, dict[int, list[float | None] | None]]] = {}
    for restart, runs in by_restart.items():
        infeasible = infeasible_variants(runs)
        for run in runs:
            summary = run["summary"]
            lost = summary["diverged"] or run["variant"] in infeasible
            metric = None if lost else list(summary["rms_error_final"])
            by.setdefault(run["variant"], {}).setdefault(restart, {})[run["seed"]] = metric
    # a tuning run that found no feasible gains for a variant has no runs of it: it lost on
    # every seed the others ran (dropping it would rank the law by its lucky tuning runs alone)
    held_out = sorted({run["seed"] for runs in by_restart.values() for run in runs})
    for restarts in by.values():
        for restart in by_restart:
            restarts.setdefault(restart, dict.fromkeys(held_out))
    found = []
    for budget, paper, other, a, b in _law_pairs(by):
        seeds = sorted(set.intersection(*(set(v) for v in [*a.values(), *b.values()])))
        if len(seeds) < 2:
            continue
        for j in range(_joints(a, b)):
            found.append(compare_restarts(f"{label(paper, budget)} vs {other}, joint {j + 1}",
                                          _rows(a, seeds, j), _rows(b, seeds, j)))  # fmt: skip
    return found


def _joints(*laws: Mapping[int, Mapping[int, Any]]) -> int:
    """The joints of the metrics of ``laws`` (restart → seed → per-joint list, or None)."""
    return next((len(metric) for law in laws for runs in law.values()
                 for metric in runs.values() if metric is not None), 0)  # fmt: skip


def _rows(law: Mapping[int, Mapping[int, Any]], seeds: Sequence[int], j: int) -> list[list[Any]]:
    """Joint ``j``'s metric per restart (in order) and seed (None: diverged)."""
    return [[None if law[r][s] is None else law[r][s][j] for s in seeds] for r in sorted(law)]


def effort_points(runs: Sequence[dict[str, Any]]) -> dict[str, list[tuple[float, float]]]:
    """Per variant: (largest joint's peak |τ| [N·m], largest joint's final-window RMS e [rad])
    of each run that did not diverge: one point per seed."""
    points: dict[str, list[tuple[float, float]]] = {}
    for run in runs:
        s = run["summary"]
        if not s["diverged"]:
            points.setdefault(run["variant"], []).append(
                (_largest(s, "peak_torque"), _largest(s, "rms_error_final"))
            )
    return points


def front_points(folder: Path) -> list[tuple[float, float]]:
    """A tuning study's feasible trials as (peak |τ| [N·m], training error [rad])."""
    from robtrack.rows import read_csv

    path = folder / "trials.csv"
    if not path.is_file():
        return []
    return [(float(r["peak_torque"]), float(r["error"])) for r in read_csv(path)
            if r["feasible"] == "True"]  # fmt: skip
