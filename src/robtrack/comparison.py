"""The report's comparison at equal tuning effort: every law tuned by :mod:`robtrack.tuning` with
one budget on case 1, then run on held-out seeds and compared pairwise (:mod:`robtrack.stats`).

The procedure, the same for every law of :data:`TUNED_LAWS`:

- tuned on case 1 at each peak-torque budget of the plan (:data:`TORQUE_BUDGETS` [N·m] in the
  full report, the larger one alone in its quick form), with the torque
  variation after the transient capped at :data:`VARIATION_BUDGET` [N·m/s] (against gains that
  buy error with chattering), TPE with sampler seed 0, ``trials`` × ``seeds`` training runs of
  ``horizon`` seconds (:class:`TuningPlan`), on the training seeds 10¹² + k; then again, the
  same way, with each other sampler seed of the plan (the report's 1 and 2), whose gains run
  on the same held-out seeds of case 1 to show whether a verdict survives another tuning run;
- each law's best feasible gains at a budget become a sweep variant ``<law>@<budget>``; a law
  with no feasible trial at a budget has no variant there (and the report says so);
- the variants run on seeds 0 … N−1, which the tuning never saw: case 1 and case 2 over the
  short horizon, case 1 over the long one, and case 1 under realistic sensing (:data:`SENSING`);
- the paper's laws are compared with each other law at the same budget, seed by seed, on the
  final-window RMS error of each joint: Wilcoxon signed-rank, Holm over the table's family,
  bootstrap interval of the median difference, 5 % equivalence tolerance
  (:func:`robtrack.stats.compare_paired`).
"""

from __future__ import annotations

import contextlib
import statistics
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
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
class TuningPlan:
    """The budget every law gets: trials × training seeds of ``horizon`` seconds, at each
    peak-torque budget of ``budgets`` [N·m]."""

    trials: int
    seeds: int
    horizon: float
    budgets: tuple[float, ...] = TORQUE_BUDGETS
    #: each law is tuned once per sampler seed: seed 0's gains are the report's tuned laws, the
    #: others replicate the tuning to test whether a comparison's verdict survives another run
    sampler_seeds: tuple[int, ...] = (0,)
    #: equal in effect, not in count: a law searching d parameters gets at least this many
    #: trials per parameter (TPE's ten random start-up trials leave a 13-parameter law few
    #: guided ones at 30); 0: ``trials`` for every law
    trials_per_parameter: int = 0

    def trials_for(self, parameters: int) -> int:
        """The trials of a law that searches ``parameters`` parameters."""
        return max(self.trials, self.trials_per_parameter * parameters)


def label(law: str, budget: float) -> str:
    """A tuned variant's name: ``adrc@150``."""
    return f"{law}@{budget:g}"


def training_overrides(plan: TuningPlan, transient: float) -> list[str]:
    """The training runs' horizon and windows, as ``--set`` texts."""
    return [f"simulation.t_final={plan.horizon}",
            f"output.final_window={min(5.0, plan.horizon / 2)}",
            f"output.transient={min(transient, plan.horizon / 4)}"]  # fmt: skip


def tune_every_law(
    configs: Path, out: Path, plan: TuningPlan, transient: float, user: Sequence[str],
    workers: int | None, progress: bool,
) -> dict[int, dict[str, dict[str, Any]]]:  # fmt: skip
    """Tune every law of :data:`TUNED_LAWS` at every budget with every sampler seed of the plan,
    into ``out/<law>-<budget>/`` (sampler seed 0) and ``out/sampler-seed-<s>/<law>-<budget>/``
    (resumed when there), on one pool of workers; sampler seed → label → study.json content."""
    import os
    import shutil
    import sys

    from robtrack.batch import worker_pool
    from robtrack.tuning import OtherStudyError, TuneSettings, tune

    count = workers or os.cpu_count() or 1
    studies: dict[int, dict[str, dict[str, Any]]] = {}
    with worker_pool("local", None, count) if count > 1 else contextlib.nullcontext() as pool:
        for seed in plan.sampler_seeds:
            found = studies.setdefault(seed, {})
            for law in TUNED_LAWS:
                for budget in plan.budgets:
                    settings = TuneSettings(
                        law=law,
                        trials=plan.trials_for(_parameters(configs / "case1.yaml", law)),
                        seeds=plan.seeds,
                        torque_budget=budget,
                        variation_budget=VARIATION_BUDGET,
                        sampler_seed=seed,
                        workers=count,
                    )
                    if progress:
                        print(f"robtrack report: tuning {label(law, budget)} ({settings.trials} "
                              f"trials × {plan.seeds} seeds, sampler seed {seed})",
                              file=sys.stderr, flush=True)  # fmt: skip
                    folder = out / f"{law}-{budget:g}"
                    if seed != 0:
                        folder = out / f"sampler-seed-{seed}" / folder.name
                    arguments = (configs / "case1.yaml", settings, folder,
                                 [*training_overrides(plan, transient), *user])  # fmt: skip
                    try:
                        found[label(law, budget)] = tune(*arguments, progress=False, pool=pool)
                    except OtherStudyError:
                        # a study of other code or settings in the report's own folder: as the
                        # report's sweeps re-run their runs after a change of code, its tuning
                        # starts over (only a folder robtrack's tune wrote is removed)
                        from robtrack.ownership import marker_kind

                        if marker_kind(folder) != "tune":
                            raise
                        shutil.rmtree(folder)
                        found[label(law, budget)] = tune(*arguments, progress=False, pool=pool)
    return studies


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
    RMS e over the seeds both ran without diverging: one family (Holm) for the whole study."""
    from robtrack.stats import compare_paired

    by: dict[str, dict[int, dict[str, Any]]] = {}
    for run in runs:
        if not run["summary"]["diverged"]:
            by.setdefault(run["variant"], {})[run["seed"]] = run["summary"]
    family: dict[str, tuple[list[float], list[float]]] = {}
    for budget, paper, other, a, b in _law_pairs(by):
        seeds = sorted(set(a) & set(b))
        if len(seeds) < 2:
            continue
        joints = len(a[seeds[0]]["rms_error_final"])
        for j in range(joints):
            family[f"{label(paper, budget)} vs {other}, joint {j + 1}"] = (
                [a[s]["rms_error_final"][j] for s in seeds],
                [b[s]["rms_error_final"][j] for s in seeds],
            )
    return compare_paired(family) if family else []


def restart_comparisons(by_restart: Mapping[int, Sequence[dict[str, Any]]]) -> list[Any]:
    """Each paper law against each other law at the same budget, per joint, on final-window
    RMS e over every restart (tuning run: sampler seed → its held-out runs) × the held-out seeds
    all of them ran; a diverged run is a loss (:func:`robtrack.stats.compare_restarts`)."""
    from robtrack.stats import compare_restarts

    # variant → restart → seed → the joint's metrics (None: diverged)
    by: dict[str, dict[int, dict[int, list[float | None] | None]]] = {}
    for restart, runs in by_restart.items():
        for run in runs:
            summary = run["summary"]
            metric = None if summary["diverged"] else list(summary["rms_error_final"])
            by.setdefault(run["variant"], {}).setdefault(restart, {})[run["seed"]] = metric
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
