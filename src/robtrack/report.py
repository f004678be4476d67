"""The reproduction report: the paper's claims checked by robtrack's own runs (`robtrack report`).

The report is a set of *studies*, each a sweep (:class:`robtrack.sweep.SweepFile`) run by the
sweep machinery under ``OUT/studies/<study>/``: in parallel, and resumed by content hash (the
scenario and the code), so a second report reuses every run that is still valid. It writes
``OUT/REPORT.md`` with its figures under ``OUT/figures/`` and every number it used in
``OUT/measurements.json``.

Every verdict is computed from the runs by the explicit thresholds below, over the horizon it
names, and none is granted from a run that diverged. ``quick=True`` uses short horizons and few
seeds (for CI); its verdicts are about those short runs only, and the report says so.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import statistics
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robtrack import __version__

#: the shipped scenarios, package data (the repository's configs/ links here), so the report runs
#: from an installed wheel too
CONFIGS = Path(__file__).resolve().parent / "configs"
#: the repository's docs, embedded in the report when robtrack runs from a source checkout
DOCS = Path(__file__).resolve().parents[2] / "docs"

# --- verdict thresholds ------------------------------------------------------------------------
#: "converges to zero" is granted when no long run diverged and max |e_j| over the final window
#: of every long run is below [rad]
CONVERGED_RAD = 0.01
#: "the estimate is bounded" is granted when no long run diverged and the estimate's slope over
#: the final window of every long run is below [1/s]
BOUNDED_SLOPE = 0.01
#: "no velocity measurement needed": no observer run diverged where the true-velocity reference
#: did not, and the median final error with the observer is within this factor of the reference's
OBSERVER_FACTOR = 1.2
#: "torque range significantly reduced": the median over seeds of Theorem 2's range over the
#: baseline's is below this fraction on every joint
TORQUE_RANGE_FRACTION = 0.9
#: the start-up transient left out of the post-transient torque range [s] (output.transient)
TRANSIENT_S = 2.0

EPS_VALUES = (0.0025, 0.005, 0.01, 0.02)
#: the observer's ε over the long horizon (0.005, the default, is in the long-horizon study)
LONG_EPS_VALUES = (0.0005, 0.001, 0.0025)
HINF = {"controller.type": "hinf", "controller.beta": 0.01, "controller.nominal_load": 1}
#: the baselines study: the paper's laws against the laws a reviewer asks for, as sweep variants
#: (nominal models from the unloaded arm, defaults of docs/control-law.md)
PAPER_LAWS = ("theorem1", "theorem2")
BASELINES = {
    "theorem1": {"controller.type": "theorem1"},
    "theorem2": {"controller.type": "theorem2"},
    "hinf": HINF,
    **{name: {"controller.type": name, "controller.nominal_load": 1}
       for name in ("computed_torque", "adrc", "slotine_li", "pd_gravity_dirty", "dcal",
                    "gsopd", "loria")},
}  # fmt: skip
#: the paper's Theorem 1 and the published output-feedback laws on the n-joint arms (section 8),
#: each at its defaults and the arm's config otherwise (the configs' gains are Theorem 1's)
CHAIN_LAWS = {
    "theorem1": {},
    **{name: {"controller.type": name, "controller.nominal_load": 1}
       for name in ("dcal", "gsopd", "loria")},
}  # fmt: skip
#: realistic sensing (section 10): the grid of configs/sweeps/eps_sensing.yaml; a cell of it
#: "tracks" when none of its runs diverged and max |e_j| over the final window of every run is
#: below SENSING_TRACKING_RAD (about 1°: a few times the true-velocity reference's 0.0034 rad
#: and over ten times a 4096-count encoder's half count, 7.7e-4 rad)
SENSING_SWEEP = CONFIGS / "sweeps" / "eps_sensing.yaml"
SENSING_TRACKING_RAD = 0.02
#: the realistic cells the verdict rests on: an encoder of at least this many counts per
#: revolution, sampled at this period [s]
REALISTIC_COUNTS = 4096
REALISTIC_PERIOD = 0.001
#: "free of chattering": the median share of τ's power above output.chatter_frequency is below
#: this on every joint
CHATTER_SHARE = 0.01


@dataclass(frozen=True)
class Horizons:
    """How long and over how many seeds the report's studies run."""

    short: float  # [s] the paper's figures, the comparison, the seed and ε sensitivity
    long: float  # [s] the long-horizon study
    seeds: int  # seed sensitivity (case 1)
    long_seeds: int  # long-horizon study, per case
    eps_seeds: int  # per ε
    compare_seeds: int  # Theorem 2 against the baseline
    baseline_seeds: int  # every law of BASELINES, per case
    sensing_seeds: int  # per cell of the realistic-sensing grid
    divergence: float  # [s] the time-to-divergence study's horizon
    divergence_seeds: int  # per ε of it
    tune_trials: int  # the tuned comparison's budget per law and torque budget: trials …
    tune_seeds: int  # … × training seeds per trial …
    tune_horizon: float  # [s] … of this length (robtrack.comparison) …
    tune_budgets: tuple[float, ...]  # … at each of these peak-torque budgets [N·m] …
    tune_sampler_seeds: tuple[int, ...]  # … once per sampler seed (the first: the tuned laws)
    tune_trials_per_parameter: int  # at least this many trials per parameter a law searches
    tuned_seeds: int  # held-out seeds per tuned law, short horizon, case 1 and case 2
    tuned_long_seeds: int  # held-out seeds per tuned law, long horizon and realistic sensing
    tuned_full: bool  # the tuned laws also on case 2 and under realistic sensing
    chain_seeds: int  # per law of CHAIN_LAWS on each arm of CHAIN_ROBOTS …
    chain_robots: tuple[str, ...]  # … these shipped configs (the n-joint arms)
    checked: tuple[float, ...]  # [s] the horizons the drift verdicts are read at (horizons_*)
    threshold_horizon: float  # [s] each frozen-estimate run of the φ* bisection per ε …
    threshold_tolerance: float  # … until the bracket's ratio is within 1 + this


FULL = Horizons(short=20.0, long=300.0, seeds=20, long_seeds=10, eps_seeds=5, compare_seeds=20,
                baseline_seeds=50, sensing_seeds=3, divergence=3000.0,
                divergence_seeds=5, tune_trials=30, tune_seeds=3, tune_horizon=10.0,
                tune_budgets=(150.0, 300.0), tune_sampler_seeds=(0, 1, 2),
                tune_trials_per_parameter=6,
                tuned_seeds=20, tuned_long_seeds=5, tuned_full=True,
                chain_seeds=5, chain_robots=("puma560", "panda"),
                checked=(300.0, 1000.0, 3000.0), threshold_horizon=20.0,
                threshold_tolerance=0.05)  # fmt: skip
QUICK = Horizons(short=2.0, long=6.0, seeds=3, long_seeds=2, eps_seeds=2, compare_seeds=2,
                 baseline_seeds=2, sensing_seeds=1, divergence=6.0,
                 divergence_seeds=1, tune_trials=2, tune_seeds=1, tune_horizon=1.0,
                 tune_budgets=(300.0,), tune_sampler_seeds=(0, 1),
                 tune_trials_per_parameter=0,
                 tuned_seeds=2, tuned_long_seeds=1, tuned_full=False,
                 chain_seeds=1, chain_robots=("puma560",),
                 checked=(2.0, 4.0, 6.0), threshold_horizon=2.0,
                 threshold_tolerance=0.5)  # fmt: skip
#: the robustness modifications and a retuning, each on its own, against the long horizon's
#: divergence at the shipped ε = 0.005 (case 1): variant → overrides
REMEDIES = {
    "none": {},
    "boundary_floor_0.05": {"controller.boundary_floor": 0.05},
    "leakage_0.1": {"controller.leakage": 0.1},
    "e_modification_1": {"controller.e_modification": 1.0},
    "dead_zone_0.05": {"controller.dead_zone": 0.05},
    "projection_10": {"controller.projection": 10.0},
    # the gains of the issue that reported the drift: kp = 100, kv = 20, M0 the nominal
    # inertia's diagonal, P solved for them
    "retuned": {
        "controller.kp": [100.0, 100.0],
        "controller.kv": [20.0, 20.0],
        "controller.M0": [5.33, 1.33],
        "controller.P": "solve",
    },
}
#: each modification of REMEDIES swept over its parameter, a decade (or a factor of 2–4) either
#: side of the value REMEDIES uses (the ideal loop's study only)
REMEDY_SWEEP = {
    f"{key.split('.')[1]}_{value:g}": {key: value}
    for key, values in (
        ("controller.boundary_floor", (0.01, 0.2)),
        ("controller.leakage", (0.01, 1.0)),
        ("controller.e_modification", (0.1, 10.0)),
        ("controller.dead_zone", (0.01, 0.2)),
        ("controller.projection", (5.0, 20.0)),
    )
    for value in values
}
#: the sensor of the remedies' second study: a 12-bit encoder, the law sampled at 1 kHz
SENSED_REMEDY_BASE = {"sensing.counts_per_revolution": REALISTIC_COUNTS,
                      "control.period": REALISTIC_PERIOD}  # fmt: skip
#: remedies only a sensed, sampled loop has: sampling 5× faster, and the observer's output
#: saturated, ŝ = sat_L(ê2), at L [rad/s]
SENSED_REMEDIES = {
    "sampling_2.5khz": {"control.period": 0.0004},
    "sampling_5khz": {"control.period": 0.0002},
    "saturation_2": {"observer.saturation": 2.0},
    "saturation_0.5": {"observer.saturation": 0.5},
    "saturation_0.25": {"observer.saturation": 0.25},
}
#: the time-to-divergence map at the shipped ε = 0.005: the adaptation gain γ against the
#: control's sample period (null: continuous), up to MAP_HORIZON [s]
MAP_GRID = {"controller.gamma": [0.2, 0.7, 2.0], "control.period": [None, 0.001, 0.005]}
MAP_HORIZON = 1000.0
#: the multi-horizon studies (horizons_case1, horizons_case2): the shipped ε, two smaller ones and
#: the true-velocity reference (ε → 0, not realizable), each read at every horizon of
#: Horizons.checked from one run of the longest
HORIZON_VARIANTS = {
    "observer": {},
    "eps_0.001": {"observer.eps": 0.001},
    "eps_0.0005": {"observer.eps": 0.0005},
    "true_velocity": {"observer.type": "none"},
}
#: the time-to-divergence map against the scale of P at the shipped ε = 0.005: P solved by
#: solve-p's max_margin objective under each cap λ_max(P) ≤ c (the scale acts as a gain,
#: z = BᵀP[e; ŝ]; configs/sweeps/p_scale.yaml), up to MAP_HORIZON [s]
MAP_P_CAPS = (1.0, 2.0, 3.0, 5.0, 10.0)
#: the time-to-divergence study's ε values [s] (from well below to above the shipped 0.005)
DIVERGENCE_EPS = (0.0005, 0.001, 0.002, 0.003, 0.005, 0.01)


def _swept_remedies() -> dict[str, dict[str, Any]]:
    """REMEDIES with each modification's sweep beside it (the ideal study's variants)."""
    found: dict[str, dict[str, Any]] = {}
    for name, overrides in REMEDIES.items():
        found[name] = overrides
        for swept, more in REMEDY_SWEEP.items():
            if more.keys() == overrides.keys() and swept not in found:
                found[swept] = more
    return dict(sorted(found.items(), key=lambda item: _remedy_order(item[0], item[1])))


def _remedy_order(name: str, overrides: dict[str, Any]) -> tuple[int, float]:
    keys = list(REMEDIES)
    base = next((i for i, k in enumerate(keys) if REMEDIES[k].keys() == overrides.keys()),
                len(keys))  # fmt: skip
    value = next(iter(overrides.values()), 0.0)
    return base, value if isinstance(value, float) else 0.0


def _figure_seed() -> int:
    """The shipped scenarios' seed: the figures use the run a user gets from `robtrack run`."""
    from robtrack.scenario import load_scenario

    return load_scenario(CONFIGS / "case1.yaml").switching.seed


def studies(h: Horizons) -> dict[str, dict[str, Any]]:
    """The report's sweeps (as SweepFile content, ``base`` relative to configs/)."""
    seed = _figure_seed()
    short_window = min(5.0, h.short / 2)
    long_window = min(5.0, h.long / 2)
    short = {"simulation.t_final": h.short, "output.final_window": short_window,
             "output.transient": min(TRANSIENT_S, h.short / 4)}  # fmt: skip
    long_ = {"simulation.t_final": h.long, "output.final_window": long_window}
    compare = {"theorem2": {}, "hinf": HINF}

    def study(base: str, overrides: dict, seeds: Any, **more: Any) -> dict[str, Any]:
        return dict(base=base, overrides=overrides, seeds=seeds, **more)

    observer_variants = {"observer": {}, "true_velocity": {"observer.type": "none"}}
    return {
        "figures_case1": study("case1.yaml", short, [seed]),
        "figures_case2": study("case2.yaml", short, [seed]),
        "figures_compare": study("case2.yaml", short, [seed], variants=compare),
        "kv12-2": study("case1_kv12-2.yaml", short, [seed]),
        "seeds": study("case1.yaml", short, h.seeds),
        "eps": study("case1.yaml", short, h.eps_seeds, grid={"observer.eps": list(EPS_VALUES)}),
        "compare": study("case2.yaml", short, h.compare_seeds, variants=compare),
        "long_case1": study("case1.yaml", long_, h.long_seeds, variants=observer_variants),
        "long_case2": study("case2.yaml", long_, h.long_seeds),
        "long_eps": study(
            "case1.yaml", long_, h.long_seeds, grid={"observer.eps": list(LONG_EPS_VALUES)}
        ),
        "baselines_case1": study("case1.yaml", short, h.baseline_seeds, variants=BASELINES),
        "baselines_case2": study("case2.yaml", short, h.baseline_seeds, variants=BASELINES),
        **{
            f"chains_{robot}": study(f"{robot}.yaml", short, h.chain_seeds, variants=CHAIN_LAWS)
            for robot in h.chain_robots
        },
        # Theorem 1 over the long horizon is long_case1's observer variant
        "long_baselines": study(
            "case1.yaml",
            long_,
            h.long_seeds,
            variants={k: v for k, v in BASELINES.items() if k not in PAPER_LAWS},
        ),
        "sensing": study("case1.yaml", long_, h.sensing_seeds, grid=sensing_grid()),
        # each remedy to the divergence horizon, judged at every checked horizon; again under a
        # 12-bit encoder and 1 kHz sampled control, with faster sampling and the observer's
        # saturation as remedies of their own
        **{
            name: study(
                "case1.yaml",
                {
                    "simulation.t_final": h.divergence,
                    "simulation.record_dt": 0.01,
                    "output.final_window": min(5.0, h.divergence / 2),
                    "output.drift_horizons": list(h.checked),
                    **sensed,
                },
                h.divergence_seeds,
                variants=variants,
            )
            for name, sensed, variants in (
                ("remedies", {}, _swept_remedies()),
                ("remedies_sensed", SENSED_REMEDY_BASE, {**REMEDIES, **SENSED_REMEDIES}),
            )
        },
        # how long the realizable loop survives, against ε, up to the divergence horizon
        "divergence_eps": study(
            "case1.yaml",
            {
                "simulation.t_final": h.divergence,
                "simulation.record_dt": 0.01,
                "output.final_window": min(5.0, h.divergence / 2),
            },
            h.divergence_seeds,
            grid={"observer.eps": list(DIVERGENCE_EPS)},
        ),
        # the drift verdict of case 1 and case 2 at each checked horizon, from runs of the longest
        **{
            f"horizons_case{k}": study(
                f"case{k}.yaml",
                {
                    "simulation.t_final": max(h.checked),
                    "simulation.record_dt": 0.01,
                    "output.final_window": min(5.0, max(h.checked) / 2),
                    "output.drift_horizons": list(h.checked),
                },
                h.divergence_seeds,
                variants=HORIZON_VARIANTS,
            )
            for k in (1, 2)
        },
        # … and with the scale of P?
        "divergence_p_scale": study(
            "case1.yaml",
            {
                "simulation.t_final": min(h.divergence, MAP_HORIZON),
                "simulation.record_dt": 0.01,
                "output.final_window": min(5.0, h.divergence / 2),
                "controller.P": "solve",
            },
            h.divergence_seeds,
            grid={"controller.lmi.max_eigenvalue": list(MAP_P_CAPS)},
        ),
        # does the divergence at the shipped ε move with the adaptation gain or with sampling?
        "divergence_map": study(
            "case1.yaml",
            {
                "simulation.t_final": min(h.divergence, MAP_HORIZON),
                "simulation.record_dt": 0.01,
                "output.final_window": min(5.0, h.divergence / 2),
            },
            h.divergence_seeds,
            grid=dict(MAP_GRID),
        ),
    }


#: the held-out studies run again with the gains of every other sampler seed's tuning
REPLICATED = ("tuned_case1", "tuned_long")


def replicate_name(study: str, seed: int | str) -> str:
    """A held-out study run with the gains of sampler seed ``seed``'s tuning (seed > 0)."""
    return f"{study}_sampler_seed{seed}"


def tuned_studies(h: Horizons, variants: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The tuned laws' held-out studies (seeds 0 … N−1; the tuning trained on 10¹² + k)."""
    from robtrack.comparison import SENSING

    short = {"simulation.t_final": h.short, "output.final_window": min(5.0, h.short / 2),
             "output.transient": min(TRANSIENT_S, h.short / 4)}  # fmt: skip
    long_ = {"simulation.t_final": h.long, "output.final_window": min(5.0, h.long / 2)}
    found = {
        "tuned_case1": dict(base="case1.yaml", overrides=short, seeds=h.tuned_seeds),
        "tuned_long": dict(base="case1.yaml", overrides=long_, seeds=h.tuned_long_seeds),
    }
    if h.tuned_full:  # case 2 with the gains tuned on case 1, and realistic sensing
        found["tuned_case2"] = dict(base="case2.yaml", overrides=short, seeds=h.tuned_seeds)
        found["tuned_sensing"] = dict(base="case1.yaml", overrides={**short, **SENSING},
                                      seeds=h.tuned_long_seeds)  # fmt: skip
    return {name: {**study, "variants": variants} for name, study in found.items()}


def sensing_grid() -> dict[str, list[Any]]:
    """The realistic-sensing grid (ε × encoder counts × sample period), from the shipped sweep
    configs/sweeps/eps_sensing.yaml, so the report runs what a user runs."""
    from robtrack.scenario import read_yaml

    return read_yaml(SENSING_SWEEP)["grid"]


def run_studies(
    out: Path, h: Horizons, overrides: Sequence[str], workers: int | None, progress: bool
) -> dict[str, Any]:
    """Run (or reuse) every study; returns the measurements the report is written from."""
    from robtrack.batch import run_sweep
    from robtrack.scenario import parse_override
    from robtrack.sweep import SweepFile, expand_sweep

    user = {".".join(parts): value for parts, value in map(parse_override, overrides)}
    m: dict[str, Any] = {"overrides": list(overrides), "horizons": asdict(h), "studies": {},
                         "t_final": {}}  # fmt: skip

    def run(name: str, content: dict[str, Any]) -> None:
        content = {**content, "overrides": {**content["overrides"], **user}}
        sweep = SweepFile.model_validate({"name": name, **content})
        runs = expand_sweep(sweep, CONFIGS, f"report study {name}")
        keep = name.startswith("figures")
        if progress:
            print(f"robtrack report: study {name} ({len(runs)} runs)", file=sys.stderr,
                  flush=True)  # fmt: skip
        outcome = run_sweep(sweep, runs, out / "studies" / name, workers=workers, resume=True,
                            keep_traces=keep, progress=progress, figures=False)  # fmt: skip
        failed = [row for row in outcome.rows if row["status"] == "error"]
        if failed:
            raise RuntimeError(f"report study {name}: {failed[0]['run_id']}: {failed[0]['error']}")
        m["t_final"][name] = sorted({run.cell.simulation.t_final for run in runs})
        m["studies"][name] = [
            {"run_id": run.run_id, "variant": run.variant, "seed": run.seed,
             "grid": run.grid_values, "eps": run.cell.observer.eps,
             "dir": str(Path("studies") / name / "runs" / run.run_id),
             "summary": json.loads((out / "studies" / name / "runs" / run.run_id /
                                    "summary.json").read_text())}
            for run in runs
        ]  # fmt: skip

    for name, content in studies(h).items():
        run(name, content)
    # every law tuned by one procedure and budget, then run on held-out seeds
    from robtrack.comparison import TuningPlan, tune_every_law, tuned_variants

    plan = TuningPlan(h.tune_trials, h.tune_seeds, h.tune_horizon, h.tune_budgets,
                      h.tune_sampler_seeds, h.tune_trials_per_parameter)  # fmt: skip
    tunings = tune_every_law(CONFIGS, out / "tuning", plan, TRANSIENT_S, list(overrides),
                             workers, progress)  # fmt: skip
    first, *others = h.tune_sampler_seeds
    tuning = tunings[first]
    m["tuning"] = tuning
    m["tuning_replicates"] = {str(seed): tunings[seed] for seed in others}
    variants = tuned_variants(tuning)
    m["tuned_variants"] = variants
    from robtrack.tuning import check_held_out

    check_held_out(range(max(h.tuned_seeds, h.tuned_long_seeds)), plan.seeds)
    if variants:
        for name, content in tuned_studies(h, variants).items():
            run(name, content)
    # the tuning again with the other sampler seeds, on the same held-out seeds of case 1, over
    # the short and the long horizon
    for seed in others:
        replicated = tuned_variants(tunings[seed])
        if replicated:
            found = tuned_studies(h, replicated)
            for study in REPLICATED:
                run(replicate_name(study, seed), found[study])
    m["thresholds"] = thresholds(h, overrides)
    return m


#: the bracket the φ* bisection starts from (the shipped gains' φ* lies within it for every ε
#: of DIVERGENCE_EPS)
THRESHOLD_BRACKET = (1.0, 1000.0)


def thresholds(h: Horizons, overrides: Sequence[str]) -> dict[str, dict[str, Any]]:
    """The frozen-estimate stability threshold φ* of case 1 for each ε of the time-to-divergence
    study (robtrack.threshold): ε (as text) → its bracket, the runs that decided it and the
    settings; {} when the overrides change the law to one without the paper's estimate."""
    from robtrack.scenario import load_scenario
    from robtrack.threshold import FROZEN_LAWS, frozen_threshold

    found: dict[str, dict[str, Any]] = {}
    for eps in DIVERGENCE_EPS:
        given = [*overrides, f"observer.eps={eps!r}"]
        if load_scenario(CONFIGS / "case1.yaml", given).controller.type not in FROZEN_LAWS:
            return {}
        result = frozen_threshold(CONFIGS / "case1.yaml", given, *THRESHOLD_BRACKET,
                                  tolerance=h.threshold_tolerance,
                                  horizon=h.threshold_horizon)  # fmt: skip
        found[f"{eps:g}"] = {"low": result.low, "high": result.high, "runs": len(result.runs),
                             "horizon": result.horizon, "tolerance": result.tolerance,
                             "seeds": list(result.seeds)}  # fmt: skip
    return found


# --- verdicts ----------------------------------------------------------------------------------


def _seeds(count: int) -> str:
    """``count`` seeds, in words that read right for one."""
    return f"{count} seed" if count == 1 else f"{count} seeds"


def _fmt(values: Sequence[float], digits: int = 3) -> str:
    return " / ".join(f"{v:.{digits}g}" for v in values)


def _runs(m: dict[str, Any], study: str, variant: str | None = None) -> list[dict[str, Any]]:
    return [r for r in m["studies"][study] if variant is None or r["variant"] == variant]


def _split(runs: list[dict[str, Any]]) -> tuple[list[dict], list[dict]]:
    ok = [r["summary"] for r in runs if not r["summary"]["diverged"]]
    diverged = [r["summary"] for r in runs if r["summary"]["diverged"]]
    return ok, diverged


def _median_joints(summaries: list[dict[str, Any]], key: str) -> list[float]:
    # null in summary.json (NaN in memory) is a metric a run could not measure: left out
    values = np.array([[np.nan if v is None else v for v in s[key]] for s in summaries], float)
    if np.isnan(values).all(axis=0).any():
        return [float("nan")] * values.shape[1]
    return np.nanmedian(values, axis=0).tolist()


def _divergence_text(diverged: list[dict[str, Any]], total: int) -> str:
    times = [s["divergence_time"] for s in diverged]
    reasons = sorted({s["divergence_reason"] for s in diverged})
    return (f"{len(diverged)}/{total} runs diverged, at {statistics.median(times):.4g} s (median; "
            f"{min(times):.4g}–{max(times):.4g} s; bound passed: {', '.join(reasons)})")  # fmt: skip


def _best_text(summaries: list[dict[str, Any]], window: float) -> str:
    best = [s["best_window_error"] for s in summaries if s["best_window_error"] is not None]
    when = [s["best_window_end"] for s in summaries if s["best_window_end"] is not None]
    if not best:
        return ""
    return (f"; the smallest max \\|e\\| over a {window:g} s window was {statistics.median(best):.3g} "
            f"rad (median), reached at t ≈ {statistics.median(when):.3g} s")  # fmt: skip


def verdicts(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """(claim, verdict, evidence) rows from the measurements, by the module's thresholds.

    A verdict is "shown", "partly", "not shown", or "undecided" when the runs it would rest on
    diverged (no verdict is granted from a diverged run).
    """
    rows = []
    long_t = m["t_final"]["long_case1"][0]
    for case, study, variant in (
        ("case1", "long_case1", "observer"),
        ("case2", "long_case2", None),
    ):
        runs = _runs(m, study, variant)
        ok, diverged = _split(runs)
        window = runs[0]["summary"]["final_window_s"]
        horizon = f"over {long_t:g} s, {_seeds(len(runs))}"
        if diverged:
            rows.append((f"{case}: tracking error converges to zero", "not shown",
                         f"{horizon}: {_divergence_text(diverged, len(runs))}"
                         f"{_best_text(diverged + ok, window)}"))  # fmt: skip
        elif _drifting(ok):
            rows.append((f"{case}: tracking error converges to zero", "not shown",
                         f"{horizon}: no run diverged, but {_drift_text(ok)}"))  # fmt: skip
        else:
            worst = max(max(s["max_abs_error_final"]) for s in ok)
            rows.append((f"{case}: tracking error converges to zero",
                         "shown" if worst < CONVERGED_RAD else "not shown",
                         f"{horizon}: max \\|e\\| over the last {window:g} s "
                         f"{_fmt(_median_joints(ok, 'max_abs_error_final'))} rad (median), worst "
                         f"{worst:.3g} (threshold {CONVERGED_RAD} rad){_best_text(ok, window)}"))  # fmt: skip
        if diverged:
            at = [s["final_estimate"] for s in diverged]
            rows.append((f"{case}: adaptive estimate bounded", "not shown",
                         f"{horizon}: the runs diverged (above) with the estimate at "
                         f"{statistics.median(at):.3g} (median) when they did"))  # fmt: skip
        elif _drifting(ok):
            rows.append((f"{case}: adaptive estimate bounded", "not shown",
                         f"{horizon}: no run diverged, but {_drift_text(ok)}"))  # fmt: skip
        else:
            slopes = [s["estimate_slope_final"] for s in ok]
            worst = max(abs(x) for x in slopes)
            rows.append((f"{case}: adaptive estimate bounded",
                         "shown" if worst < BOUNDED_SLOPE else "not shown",
                         f"{horizon}: slope over the last {window:g} s up to {worst:.3g} /s "
                         f"(threshold {BOUNDED_SLOPE} /s), final value "
                         f"{statistics.median(s['final_estimate'] for s in ok):.3g} (median)"))  # fmt: skip
    rows = [_held_at_every_horizon(m, row) for row in rows]
    rows.append(_observer_verdict(m, long_t))
    rows += _comparison_verdicts(m)
    return rows


def _held_at_every_horizon(m: dict[str, Any], row: tuple[str, str, str]) -> tuple[str, str, str]:
    """A case's "converges" or "bounded" row with the drift verdicts at every checked horizon
    (the shipped ε) added to its evidence: "shown" needs settled at each of them."""
    claim, verdict, evidence = row
    case = 1 if claim.startswith("case1") else 2
    counts = checked_verdicts(m, case, "observer")
    settled = all(set(c) == {"settled"} for c in counts.values())
    text = "; ".join(f"{h:g} s: {_counts_text(c)}" for h, c in counts.items())
    evidence += f"; the drift verdicts at each checked horizon ({text}; section 5)"
    return claim, verdict if settled or verdict != "shown" else "not shown", evidence


def questions(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """(question, verdict, evidence) rows for what robtrack asks beyond the paper: realistic
    sensing, the baselines at their defaults, and every law at equal tuning effort."""
    return [_sensing_verdict(m), *_baseline_verdicts(m), *_tuned_verdicts(m)]


def tuning_runs(m: dict[str, Any], study: str = "tuned_case1") -> dict[int, list[dict[str, Any]]]:
    """Sampler seed → the runs of held-out ``study`` (one of :data:`REPLICATED`) with the gains
    that seed's tuning found (the first seed's: ``study`` itself)."""
    first = m["horizons"]["tune_sampler_seeds"][0]
    found = {first: m["studies"].get(study, [])}
    for seed in m.get("tuning_replicates", {}):
        found[int(seed)] = m["studies"].get(replicate_name(study, seed), [])
    return found


def _tuned_status(comparisons: list[Any], law: str) -> tuple[str, list[str], list[str]]:
    """Whether ``law`` tracks at least as well as every other tuned law in ``comparisons``
    (status, the laws it is larger than, those it is smaller than; "law@budget (joint …)")."""
    mine = [c for c in comparisons if c.label.split(" vs ")[0].split("@")[0] == law]

    def others(verdict: str) -> list[str]:
        # "theorem1@150 vs adrc, joint 1" → "adrc@150 (joint 1)"
        found: dict[str, list[str]] = {}
        for c in mine:
            if c.verdict == verdict:
                pair, joint = c.label.split(", joint ")
                left, other = pair.split(" vs ")
                found.setdefault(f"{other}@{left.split('@')[1]}", []).append(joint)
        return [f"{name} (joint {', '.join(joints)})" for name, joints in found.items()]

    larger, smaller = others("larger"), others("smaller")
    if not mine:
        return "undecided", larger, smaller
    level = all(c.verdict in ("smaller", "equal") for c in mine)
    return ("not shown" if larger else ("shown" if level else "undecided")), larger, smaller


def _tuned_verdicts(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Per paper law: at equal tuning effort, is its final-window error no larger than any
    other law's at the same torque budget (held-out seeds, case 1, short horizon), with the
    tuning's first sampler seed and again with each other one? A verdict that changes with the
    sampler seed is undecided: it depends on the tuning run."""
    from robtrack.comparison import PAPER_LAWS as PAPER
    from robtrack.comparison import label, paired_comparisons

    by_seed = {seed: paired_comparisons(runs) for seed, runs in tuning_runs(m).items()}
    from robtrack.comparison import restart_comparisons

    restarts = tuning_runs(m)
    over_restarts = restart_comparisons(restarts) if len(restarts) > 1 else []
    first = m["horizons"]["tune_sampler_seeds"][0]
    runs = m["studies"].get("tuned_case1", [])
    comparisons = by_seed[first]
    seeds = len({r["seed"] for r in runs})
    t_final = m["t_final"].get("tuned_case1", [float("nan")])[0]
    rows = []
    for law in PAPER:
        claim = (f"{law} at equal tuning effort tracks at least as well as every other law "
                 "(final-window RMS e, every joint)")  # fmt: skip
        missing = [label(law, b) for b in m["horizons"]["tune_budgets"]
                   if label(law, b) not in m.get("tuned_variants", {})]  # fmt: skip
        status, larger, smaller = _tuned_status(comparisons, law)
        if not any(c.label.startswith(f"{law}@") for c in comparisons):
            rows.append((claim, "undecided", f"no tuned comparison ran (no feasible gains: "
                         f"{', '.join(missing) or 'none'})"))  # fmt: skip
            continue
        evidence = (f"case 1, {t_final:g} s, {seeds} held-out seeds, Holm over "
                    f"{len(comparisons)} comparisons, sampler seed {first}: larger than "
                    f"{', '.join(larger) or 'none'}; smaller than {', '.join(smaller) or 'none'}; "
                    "the rest undecided or equal; the long horizon and realistic sensing in "
                    "section 10"
                    + (f"; no feasible gains for {', '.join(missing)}" if missing else ""))  # fmt: skip
        statuses = {first: status}
        for seed, replicated in by_seed.items():
            if seed == first:
                continue
            again, larger_again, _ = _tuned_status(replicated, law)
            statuses[seed] = again
            evidence += f"; tuned again with sampler seed {seed}: {again}" + (
                f" (larger than {', '.join(larger_again)})" if larger_again else ""
            )
        if len(set(statuses.values())) > 1:
            status = "undecided"
            evidence += "; so the verdict depends on the tuning run"
        over = [c for c in over_restarts if c.label.split(" vs ")[0].split("@")[0] == law]
        if over:
            counts = {v: sum(c.verdict == v for c in over)
                      for v in ("smaller", "larger", "undecided: depends on the tuning run")}  # fmt: skip
            evidence += (f"; over all {len(by_seed)} tuning runs × seeds (probability of "
                         f"improvement): smaller in {counts['smaller']}, larger in "
                         f"{counts['larger']}, depending on the tuning run in "
                         f"{counts['undecided: depends on the tuning run']} of {len(over)}")  # fmt: skip
            if counts["undecided: depends on the tuning run"] and status == "shown":
                status = "undecided"
        rows.append((claim, status, evidence))
    return rows


def _drifting(summaries: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The runs the drift diagnostic does not call settled ("converges" and "bounded" need
    settled at every horizon run; robtrack.drift)."""
    return [s for s in summaries if s.get("drift_verdict") != "settled"]


def _drift_text(summaries: list[dict[str, Any]]) -> str:
    drifting = _drifting(summaries)
    growing = sorted({name for s in drifting for name in s.get("drift_growing", [])})
    rates = [s.get(f"drift_rate_{name}") for s in drifting for name in s.get("drift_growing", [])]
    fastest = max((r for r in rates if r is not None and math.isfinite(r)), default=None)
    return (
        f"{len(drifting)} of {len(summaries)} runs are not settled by the drift diagnostic "
        f"(growing: {', '.join(growing) or 'undetermined'}; "
        + (
            f"fastest {fastest:.2g} /s against 2e-4 /s)"
            if fastest is not None
            else "no drift rate measurable: the runs are too short)"
        )
    )


def _variant_medians(m: dict[str, Any], study: str) -> dict[str, dict[str, Any]]:
    """Per variant: its runs, how many diverged, and the medians over its ok runs."""
    keys = ("rms_error", "rms_error_final", "max_abs_error_final", "peak_torque",
            "torque_range_after_transient", "torque_variation_rate",
            "torque_high_frequency_share")  # fmt: skip
    table = {}
    for variant in dict.fromkeys(r["variant"] for r in m["studies"][study]):
        ok, diverged = _split(_runs(m, study, variant))
        medians = {key: np.asarray(_median_joints(ok, key)) for key in keys} if ok else {}
        table[variant] = {"runs": len(ok) + len(diverged), "diverged": diverged, **medians}
    return table


def _baseline_verdicts(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Where the paper's laws stand among the baselines: error, chattering, long horizon."""
    rows = []
    claim = ("the paper's laws at their defaults track at least as well as the baselines at "
             "theirs (final-window RMS e, every joint, paired over seeds)")  # fmt: skip
    from robtrack.stats import compare_paired

    for case in ("case1", "case2"):
        study = f"baselines_{case}"
        table = _variant_medians(m, study)
        t_final = m["t_final"][study][0]
        horizon = f"{case} over {t_final:g} s, {_seeds(table['theorem1']['runs'])} per law"
        paper = [table[k] for k in PAPER_LAWS]
        if any(t["diverged"] for t in paper):
            rows.append((f"{case}: {claim}", "not shown",
                         f"{horizon}: a run of the paper's laws diverged"))  # fmt: skip
            continue
        by: dict[str, dict[int, Any]] = {}
        for r in m["studies"][study]:
            if not r["summary"]["diverged"]:
                by.setdefault(r["variant"], {})[r["seed"]] = r["summary"]["rms_error_final"]
        others = [name for name in table if name not in PAPER_LAWS and name in by]
        family = {}
        for law in PAPER_LAWS:
            for other in others:
                seeds = sorted(set(by[law]) & set(by[other]))
                for j in range(len(by[law][seeds[0]]) if seeds else 0):
                    family[(law, other, j)] = ([by[law][s][j] for s in seeds],
                                               [by[other][s][j] for s in seeds])  # fmt: skip
        results = dict(zip(family, compare_paired({str(k): v for k, v in family.items()}),
                           strict=True))  # fmt: skip
        joints = len(next(iter(by[PAPER_LAWS[0]].values())))
        # a baseline tracks better when both paper laws are "larger" on every joint
        better = [o for o in others if all(results[(law, o, j)].verdict == "larger"
                                           for law in PAPER_LAWS for j in range(joints))]  # fmt: skip
        best_paper = np.minimum(paper[0]["rms_error_final"], paper[1]["rms_error_final"])
        evidence = (f"{horizon}: median final-window RMS e of the better paper law per joint "
                    f"{_fmt(best_paper)} rad; " + (
                        "smaller on every joint than both paper laws (Holm over "
                        f"{len(results)} paired comparisons): " + ", ".join(
                            f"{name} {_fmt(table[name]['rms_error_final'])}" for name in better)
                        if better else "no baseline is significantly smaller than both on "
                        "every joint") + "; at equal tuning effort: section 10")  # fmt: skip
        # shown only when, against every baseline on every joint, a paper law is smaller or
        # equal: "no significant difference" with few seeds is undecided, not shown
        level = all(any(results[(law, o, j)].verdict in ("smaller", "equal") for law in PAPER_LAWS)
                    for o in others for j in range(joints))  # fmt: skip
        verdict = "not shown" if better else ("shown" if level else "undecided")
        rows.append((f"{case}: {claim}", verdict, evidence))
        shares = [float(np.max(t["torque_high_frequency_share"])) for t in paper]
        rough = [name for name, t in table.items() if t.get("torque_high_frequency_share")
                 is not None and np.max(t["torque_high_frequency_share"]) >= CHATTER_SHARE]  # fmt: skip
        measured = not any(np.isnan(shares))
        verdict = (
            ("shown" if max(shares) < CHATTER_SHARE else "not shown") if measured else ("undecided")
        )  # a run too short for the window after the transient
        rows.append((f"{case}: the paper's laws' torque is free of chattering", verdict,
                     f"{horizon}: median share of τ power above "
                     f"{_chatter_frequency(m, study):g} Hz, largest joint, theorem1 / theorem2 "
                     f"{shares[0]:.3g} / {shares[1]:.3g} (threshold {CHATTER_SHARE}); at or "
                     f"above it: {', '.join(rough) or 'none'}"))  # fmt: skip
    long_table = _variant_medians(m, "long_baselines")
    _, paper_div = _split(_runs(m, "long_case1", "observer"))
    # a law that did not diverge is named with its runs' drift verdicts: surviving the horizon
    # is not settling (robtrack.drift)
    survivors = [f"{name} ({_verdict_counts(_split(_runs(m, 'long_baselines', name))[0])})"
                 for name, t in long_table.items() if not t["diverged"]]  # fmt: skip
    long_t = m["t_final"]["long_baselines"][0]
    runs = len(_runs(m, "long_case1", "observer"))
    horizon = f"case 1 over {long_t:g} s, {_seeds(runs)}"
    if paper_div:
        rows.append(("Theorem 1 stays bounded where the baselines do", "not shown",
                     f"{horizon}: Theorem 1 {_divergence_text(paper_div, runs)}; no run "
                     f"diverged for {', '.join(survivors) or 'no baseline'}"))  # fmt: skip
    else:
        rows.append(("Theorem 1 stays bounded where the baselines do", "shown",
                     f"{horizon}: no Theorem 1 run diverged (nor any of "
                     f"{', '.join(survivors) or 'no baseline'})"))  # fmt: skip
    return rows


def _chatter_frequency(m: dict[str, Any], study: str) -> float:
    """The chatter frequency [Hz] the study's runs used."""
    return float(m["studies"][study][0]["summary"].get("chatter_frequency_hz", 20.0))


def _observer_verdict(m: dict[str, Any], long_t: float) -> tuple[str, str, str]:
    claim = "no velocity measurement needed (observer vs true velocity)"
    observer = _runs(m, "long_case1", "observer")
    reference = _runs(m, "long_case1", "true_velocity")
    obs_ok, obs_div = _split(observer)
    ref_ok, ref_div = _split(reference)
    horizon = f"case 1 over {long_t:g} s, {_seeds(len(observer))}"
    if obs_div and not ref_div:
        return (claim, "not shown", f"{horizon}: with the observer "
                f"{_divergence_text(obs_div, len(observer))}; with true velocity none did")  # fmt: skip
    if obs_div or ref_div:
        parts = [f"with the observer {_divergence_text(obs_div, len(observer))}" if obs_div else
                 "with the observer none diverged",
                 f"with true velocity {_divergence_text(ref_div, len(reference))}"]  # fmt: skip
        return (claim, "undecided", f"{horizon}: {'; '.join(parts)}: the loop itself diverges, so "
                "the observer cannot be judged against it over this horizon")  # fmt: skip
    obs = _median_joints(obs_ok, "max_abs_error_final")
    ref = _median_joints(ref_ok, "max_abs_error_final")
    ratio = max(obs) / max(ref)
    return (claim, "shown" if ratio <= OBSERVER_FACTOR else "not shown",
            f"{horizon}: final max \\|e\\| with the observer {_fmt(obs)} vs true velocity "
            f"{_fmt(ref)} rad (medians; ratio {ratio:.3g}, threshold {OBSERVER_FACTOR})")  # fmt: skip


def sensing_cells(m: dict[str, Any]) -> list[dict[str, Any]]:
    """Per cell (ε, counts, period) of the sensing study: its runs split, whether it tracks,
    and the medians over its ok runs."""
    grid = sensing_grid()
    keys = ("observer.eps", "sensing.counts_per_revolution", "control.period")
    cells = []
    for values in itertools.product(*(grid[k] for k in keys)):
        runs = [r for r in _runs(m, "sensing") if tuple(r["grid"][k] for k in keys) == values]
        ok, diverged = _split(runs)
        worst = max((max(s["max_abs_error_final"]) for s in ok), default=float("nan"))
        cells.append({
            "eps": values[0], "counts": values[1], "period": values[2], "runs": len(runs),
            "ok": ok, "diverged": diverged,
            "tracks": bool(ok) and not diverged and worst < SENSING_TRACKING_RAD,
            "worst_error": worst,
            "error": _median_joints(ok, "max_abs_error_final") if ok else None,
            "velocity_error": (_median_joints(ok, "velocity_estimate_error_rms")
                               if ok else None),
            "peak_torque": _median_joints(ok, "peak_torque") if ok else None,
        })  # fmt: skip
    return cells


def _cell_label(cell: dict[str, Any]) -> str:
    counts = "exact q" if cell["counts"] is None else f"{cell['counts']} counts"
    period = "continuous" if cell["period"] is None else f"T = {cell['period'] * 1e3:g} ms"
    return f"ε = {cell['eps']:g}, {counts}, {period}"


def _sensing_verdict(m: dict[str, Any]) -> tuple[str, str, str]:
    claim = (f"no velocity measurement needed under realistic sensing (an encoder of "
             f"{REALISTIC_COUNTS} counts or finer, control sampled at "
             f"{REALISTIC_PERIOD * 1e3:g} ms)")  # fmt: skip
    cells = sensing_cells(m)
    t_final = m["t_final"]["sensing"][0]
    realistic = [c for c in cells if c["counts"] is not None and c["counts"] >= REALISTIC_COUNTS
                 and c["period"] is not None and c["period"] >= REALISTIC_PERIOD]  # fmt: skip
    by_eps: dict[float, list[dict[str, Any]]] = {}
    for cell in realistic:
        by_eps.setdefault(cell["eps"], []).append(cell)
    every = [eps for eps, group in by_eps.items() if all(c["tracks"] for c in group)]
    tracking = [c for c in realistic if c["tracks"]]
    failing = [c for c in realistic if not c["tracks"]]
    horizon = f"case 1 over {t_final:g} s, {_seeds(realistic[0]['runs'])} per cell"

    def describe(cell: dict[str, Any]) -> str:
        if cell["diverged"]:
            times = [s["divergence_time"] for s in cell["diverged"]]
            return (f"{_cell_label(cell)}: {len(cell['diverged'])}/{cell['runs']} diverged "
                    f"(median {statistics.median(times):.4g} s)")  # fmt: skip
        return f"{_cell_label(cell)}: worst max \\|e\\| {cell['worst_error']:.3g} rad"

    verdict = "shown" if every else ("partly" if tracking else "not shown")
    evidence = (f"{horizon}; a cell tracks when no run diverged and max \\|e\\| over the last "
                f"window stays below {SENSING_TRACKING_RAD} rad. "
                + (f"Tracking in every realistic cell at ε = {', '.join(f'{e:g}' for e in every)}"
                   if every else "At no ε does it track in every realistic cell")
                + ". Tracking: "
                f"{'; '.join(map(describe, tracking)) or 'none'}. Not tracking: "
                f"{'; '.join(map(describe, failing)) or 'none'}")  # fmt: skip
    return (claim, verdict, evidence)


def _comparison_verdicts(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    thm2 = {r["seed"]: r["summary"] for r in _runs(m, "compare", "theorem2")}
    hinf = {r["seed"]: r["summary"] for r in _runs(m, "compare", "hinf")}
    pairs = [
        (thm2[s], hinf[s]) for s in thm2 if not thm2[s]["diverged"] and not hinf[s]["diverged"]
    ]
    left_out = len(thm2) - len(pairs)
    t_final = m["t_final"]["compare"][0]
    horizon = (f"case 2 over {t_final:g} s, {_seeds(len(pairs))}"
               + (f" ({left_out} left out: a run diverged)" if left_out else ""))  # fmt: skip
    torque_claim = "torque range reduced versus the H∞ baseline (stand-in for ref 25)"
    error_claim = (
        "Theorem 2's error smaller than the baseline's (RMS over the final window, "
        "per joint; paired over seeds)"
    )
    if not pairs:
        why = f"case 2 over {t_final:g} s: every pair of runs had a diverged run"
        return [(torque_claim, "undecided", why), (error_claim, "undecided", why)]

    def fractions(key: str) -> list[float]:
        return np.median([np.divide(a[key], b[key]) for a, b in pairs], axis=0).tolist()

    whole = fractions("torque_range")
    after = fractions("torque_range_after_transient")
    transient = pairs[0][0]["transient_s"]
    reduced_whole = all(f < TORQUE_RANGE_FRACTION for f in whole)
    reduced_after = all(f < TORQUE_RANGE_FRACTION for f in after)
    if reduced_whole and reduced_after:
        verdict, carried = "shown", "both over the whole run and after the start-up transient"
    elif reduced_whole:
        verdict = "partly"
        carried = ("over the whole run only, which the baseline's start-up peak sets; after the "
                   "transient the ranges are not reduced")  # fmt: skip
    elif reduced_after:
        verdict, carried = "partly", "after the start-up transient only"
    else:
        verdict, carried = "not shown", "neither over the whole run nor after the transient"
    torque = (torque_claim, verdict,
              f"{horizon}: range fraction Theorem 2 / baseline {_fmt(whole)} over the whole run, "
              f"{_fmt(after)} for t ≥ {transient:g} s (medians per joint; threshold "
              f"{TORQUE_RANGE_FRACTION}): reduced {carried}")  # fmt: skip
    # steady state and transient apart: the verdict judges the final window; the whole run's
    # RMS, which the start-up from e(0) dominates, is stated beside it. "Smaller" needs the
    # paired signed-rank test (Holm over the joints) and a difference beyond the tolerance
    from robtrack.stats import TOLERANCE, compare_paired

    def family(key: str) -> list:
        joints = len(pairs[0][0][key])
        return compare_paired({f"joint {j + 1}": ([a[key][j] for a, _ in pairs],
                                                  [b[key][j] for _, b in pairs])
                               for j in range(joints)})  # fmt: skip

    final, whole_run = family("rms_error_final"), family("rms_error")
    smaller = [c.verdict == "smaller" for c in final]
    window = pairs[0][0]["final_window_s"]
    error = (error_claim,
             "shown" if all(smaller) else ("partly" if any(smaller) else "not shown"),
             f"{horizon}, final {window:g} s: "
             + "; ".join(c.text(" rad") for c in final)
             + f" (tolerance {TOLERANCE:.0%} of the baseline). Whole run, labelled, not judged: "
             + "; ".join(f"{c.label} {c.verdict}" for c in whole_run))  # fmt: skip
    return [torque, error]


# --- the document ------------------------------------------------------------------------------


def _links_from(out: Path, text: str) -> str:
    """A doc's relative links (``[x](control-law.md#y)``) made relative to the report's folder,
    so that they still lead to the docs when the text is embedded in REPORT.md."""
    import os

    def moved(match: re.Match[str]) -> str:
        target, anchor = match.group(2), match.group(3) or ""
        if "://" in target or target.startswith(("/", "#")):
            return match.group(0)
        where = os.path.relpath(DOCS / target, out.resolve())
        return f"{match.group(1)}({where}{anchor})"

    return re.sub(r"(\[[^\]]*\])\(([^)#\s]+)(#[^)\s]*)?\)", moved, text)


def _summary(m: dict[str, Any], study: str, variant: str | None = None) -> dict[str, Any]:
    return _runs(m, study, variant)[0]["summary"]


def _header(m: dict[str, Any], quick: bool) -> list[str]:
    from robtrack.provenance import code_hash, run_provenance

    prov = run_provenance(m["overrides"])
    command = "robtrack report" + (" --quick" if quick else "")
    command += "".join(f" --set {o}" for o in m["overrides"])
    commit = prov["git_commit"] or "not a git checkout"
    if prov["git_dirty"]:
        commit += " (with uncommitted changes)"
    host = ", ".join(f"{k} {v}" for k, v in prov["host"].items())
    horizons = ", ".join(f"{name} {'/'.join(f'{t:g}' for t in ts)} s"
                         for name, ts in m["t_final"].items())  # fmt: skip
    lines = ["# robtrack reproduction report", "",
             f"Generated by `{command}` (robtrack {__version__}, code {code_hash()}) on "
             f"{prov['created']}.", "",
             f"- Source: git commit {commit}; host: {host}.",
             f"- Overrides: {', '.join(f'`{o}`' for o in m['overrides']) or 'none'} (applied to "
             "every run, after the study's own horizon; a grid or variant of a study still sets "
             "its own key).",
             f"- Horizons as run, per study: {horizons}.",
             f"- Seeds: {m['horizons']['long_seeds']} per case in the long-horizon study, "
             f"{m['horizons']['compare_seeds']} in the comparison, {m['horizons']['seeds']} for "
             f"the seed spread, {m['horizons']['eps_seeds']} per ε."]  # fmt: skip
    if quick:
        lines.append("- **Quick mode: short horizons and few seeds; the verdicts are about these "
                     "short runs only.**")  # fmt: skip
    return [*lines, ""]


def _in_short(m: dict[str, Any], quick: bool, lines: list[str]) -> None:
    """The answer on the first screen: every claim's and question's verdict with the runs it
    rests on (the same verdicts as §6, whose evidence column gives the numbers), and φ*."""
    lines += ["## In short", ""]
    if quick:
        lines += ["**Quick mode: every verdict below is about runs of a few seconds and a few "
                  "seeds, not the paper's horizons; run `robtrack report` for the report.**",
                  ""]  # fmt: skip
    lines += ["| the paper's claim, or robtrack's question | verdict | on |", "|---|---|---|"]
    for claim, verdict, evidence in [*verdicts(m), *questions(m)]:
        basis = evidence.split(":", 1)[0].split(";")[0] if ":" in evidence else "–"
        lines.append(f"| {claim} | **{verdict}** | {basis} |")
    found = {eps: _threshold_value(b) for eps, b in (m.get("thresholds") or {}).items()}
    shown = [f"{value:.3g} at ε = {eps}" for eps, value in found.items() if value is not None]
    lines.append("")
    if shown:
        lines.append("Why the paper's loop diverges: its estimate only grows, and with the "
                     "estimate frozen the loop of case 1 is stable only below a threshold φ* ("
                     + ", ".join(shown) + "; §5, time to divergence against ε).")  # fmt: skip
        lines.append("")
    lines += ["The evidence of each verdict, with its numbers, is in §6 and the sections it "
              "names.", ""]  # fmt: skip


def _table1(lines: list[str]) -> None:
    from robtrack.models import parameter_table
    from robtrack.scenario import load_scenario

    scenario = load_scenario(CONFIGS / "case1.yaml")
    theta, alpha = parameter_table("planar2", [{**(ld.model_extra or {}), "alpha": ld.alpha}
                                               for ld in scenario.robot.loads])  # fmt: skip
    lines += ["## 1. Table 1 as used (OCR-corrected)", "",
              "| σ | m1 | r1 | l1 | m2 | r2 | α | J1 | J2 | m2 r2 l1 | ‖φ_σ‖ |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for k, load in enumerate(scenario.robot.loads):
        x = load.model_extra or {}
        lines.append(f"| {k + 1} | {x['m1']} | {x['r1']} | {x['l1']} | {x['m2']} | {x['r2']} | "
                     f"{load.alpha} | {theta[k, 0]:.4g} | {theta[k, 1]:.4g} | {theta[k, 2]:.4g} | "
                     f"{np.linalg.norm(np.concatenate([theta[k], alpha[k]])):.4g} |")  # fmt: skip
    lines.append("")


def _p_section(lines: list[str]) -> None:
    from robtrack import lmi
    from robtrack.scenario import load_scenario

    case1 = load_scenario(CONFIGS / "case1.yaml")
    mats = lmi.scenario_matrices(case1)
    paper_13 = lmi.evaluate_13(lmi.PAPER_P, mats["A"], mats["B"], np.zeros((4, 4)), mats["c"])
    mats_kv = lmi.scenario_matrices(load_scenario(CONFIGS / "case1_kv12-2.yaml"))
    paper_kv = lmi.evaluate_13(
        lmi.PAPER_P, mats_kv["A"], mats_kv["B"], np.zeros((4, 4)), mats_kv["c"]
    )
    solved = lmi.solve_for_scenario(case1)
    rho_star, _ = lmi.minimum_rho(mats["A"], mats["B"], mats["Q"], case1.controller.r)
    settings = case1.controller.lmi
    lines += ["## 2. P", "",
              f"The paper's P against (13) with Q = 0: λ_max(AᵀP + PA + cPBBᵀP) = "
              f"{paper_13.lambda_max_unweighted:.4g} for kv = diag(12, 12) and "
              f"{paper_kv.lambda_max_unweighted:.4g} for kv = diag(12, 2) (c = {mats['c']:.4g}).",
              f"robtrack's solved P (`controller.P: solve`: objective {settings.objective}, "
              f"λ_max(P) ≤ {settings.max_eigenvalue:g}, Q = {settings.Q}): eigenvalues "
              f"{_fmt(np.linalg.eigvalsh(solved.P), 4)}, margin {solved.margin:.3g}. Smallest "
              f"attainable ρ for these gains, r and Q: ρ* = {rho_star:.4g} (the paper uses ρ = 0.7).",
              ""]  # fmt: skip


def _figures(out: Path, m: dict[str, Any], lines: list[str]) -> None:
    from robtrack.io import read_trace
    from robtrack.plots import plot_comparison, plot_run

    lines += ["## 3. Figures 3 and 4 (Cases 1 and 2, the shipped seed)", ""]
    for study, case, title in (("figures_case1", "case1", "Case 1, Theorem 1"),
                               ("figures_case2", "case2", "Case 2, Theorem 2")):  # fmt: skip
        run = _runs(m, study)[0]
        trace = read_trace(out / run["dir"] / "trace.h5")
        paths = plot_run(trace, out / "figures" / case, title)
        s = run["summary"]
        lines += [f"### {title}", "",
                  f"max |e| final {_fmt(s['max_abs_error_final'])} rad, peak |τ| "
                  f"{_fmt(s['peak_torque'])} N·m, final estimate {s['final_estimate']:.3g}.", ""]  # fmt: skip
        lines += [f"![{p.stem}]({p.relative_to(out).as_posix()})" for p in paths] + [""]
    lines += ["## 4. Figures 5 and 6: Theorem 2 against the H∞ baseline", "",
              "The paper's ref 25 law is not printed: `hinf` (Chen, Lee & Feng 1994, β = 0.01, "
              "nominal model = load 1) stands in for it.", "",
              "| controller | max \\|e\\| final [rad] | RMS e whole run [rad] | peak \\|τ\\| [N·m] | "
              "torque range [N·m] | after the transient [N·m] |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    traces = {}
    for name in ("theorem2", "hinf"):
        run = _runs(m, "figures_compare", name)[0]
        s = run["summary"]
        traces[name] = read_trace(out / run["dir"] / "trace.h5")
        lines.append(f"| {name} | {_fmt(s['max_abs_error_final'])} | {_fmt(s['rms_error'])} | "
                     f"{_fmt(s['peak_torque'])} | {_fmt(s['torque_range'])} | "
                     f"{_fmt(s['torque_range_after_transient'])} |")  # fmt: skip
    comparison = plot_comparison(traces, out / "figures")
    lines += [""] + [f"![{p.stem}](figures/{p.name})" for p in comparison] + [""]


def divergence_fit(points: list[tuple[float, float]]) -> dict[str, float] | None:
    """log(time to divergence) = a + k log ε fitted by least squares over the diverged runs
    (ε [s], t [s]): k, its 95 % interval (Student t on the slope's standard error), a and the
    count; None with fewer than three runs or one ε. Censored runs are left out, so where some
    ε did not diverge the fit describes only those that did."""
    from scipy import stats

    if len(points) < 3 or len({eps for eps, _ in points}) < 2:
        return None
    x = np.log([eps for eps, _ in points])
    y = np.log([t for _, t in points])
    fit = stats.linregress(x, y)
    half = float(stats.t.ppf(0.975, len(points) - 2) * fit.stderr)
    return {"exponent": float(fit.slope), "low": float(fit.slope - half),
            "high": float(fit.slope + half), "intercept": float(fit.intercept),
            "runs": len(points)}  # fmt: skip


def checked_verdicts(m: dict[str, Any], case: int, variant: str) -> dict[float, Counter]:
    """Horizon [s] → the drift verdicts (counted) of ``variant`` of case 1 or 2 at that
    horizon, each run judged on its prefix (robtrack.drift.verdicts_at)."""
    horizons = m["horizons"]["checked"]
    runs = _runs(m, f"horizons_case{case}", variant)
    return {h: Counter(r["summary"]["drift_verdict_at"].get(f"{h:g}", "not reached")
                       for r in runs) for h in horizons}  # fmt: skip


def _counts_text(counts: Counter) -> str:
    return ", ".join(f"{verdict} {n}" for verdict, n in sorted(counts.items())) or "–"


def _checked_section(m: dict[str, Any], lines: list[str]) -> None:
    """The drift verdict of case 1 and case 2 at every checked horizon: "converges" and
    "bounded" need settled at each of them."""
    horizons = m["horizons"]["checked"]
    seeds = len({r["seed"] for r in _runs(m, "horizons_case1")})
    lines += [f"### The drift verdict at {', '.join(f'{h:g}' for h in horizons)} s (case 1 and "
              f"case 2, {seeds} seed{'s' if seeds != 1 else ''} each)", "",
              "One run of each seed to the longest horizon, judged as if it had ended at each "
              "(its first H seconds are the run of H seconds): `diverged` from its divergence "
              "on, otherwise the drift diagnostic on the samples up to H. No setting below is "
              "called bounded or converging unless it is settled at every horizon.", "",
              "| case | variant | " + " | ".join(f"at {h:g} s" for h in horizons) + " |",
              "|---|---|" + "---|" * len(horizons)]  # fmt: skip
    for case in (1, 2):
        for variant in HORIZON_VARIANTS:
            counts = checked_verdicts(m, case, variant)
            label = variant.replace("_", " ").replace("eps ", "ε = ")
            if variant == "observer":
                label = f"ε = {_runs(m, f'horizons_case{case}', variant)[0]['eps']:g} (shipped)"
            lines.append(
                f"| case {case} | {label} | "
                + " | ".join(_counts_text(counts[h]) for h in horizons)
                + " |"
            )
    lines.append("")


def _map_section(m: dict[str, Any], lines: list[str]) -> None:
    """Time to divergence at ε = 0.005 over γ × the sample period (MAP_GRID)."""
    runs = _runs(m, "divergence_map")
    horizon = m["t_final"]["divergence_map"][0]
    seeds = len({r["seed"] for r in runs})
    gammas, periods = MAP_GRID["controller.gamma"], MAP_GRID["control.period"]

    def period_label(period: float | None) -> str:
        return "continuous" if period is None else f"T = {period * 1e3:g} ms"

    lines += [f"### Time to divergence against γ and the sample period (ε = 0.005, case 1, up to "
              f"{horizon:g} s, {_seeds(seeds)} per cell)", "",
              "Median time to divergence [s] of the runs that diverged (how many of the cell's), "
              "or the drift verdicts of the runs that reached the horizon.", "",
              "| γ | " + " | ".join(period_label(p) for p in periods) + " |",
              "|---|" + "---|" * len(periods)]  # fmt: skip
    for gamma in gammas:
        cells = []
        for period in periods:
            cell = [r["summary"] for r in runs if r["grid"]["controller.gamma"] == gamma
                    and r["grid"]["control.period"] == period]  # fmt: skip
            hit = [s["time_to_divergence"] for s in cell if s["diverged"]]
            alive = [s for s in cell if not s["diverged"]]
            text = f"{statistics.median(hit):.4g} ({len(hit)} of {len(cell)})" if hit else ""
            if alive:
                text += ("; " if text else "") + f"reached {horizon:g} s: {_verdict_counts(alive)}"
            cells.append(text or "–")
        lines.append(f"| {gamma:g} | " + " | ".join(cells) + " |")
    lines.append("")


def _p_scale_section(m: dict[str, Any], lines: list[str]) -> None:
    """Time to divergence at ε = 0.005 against the scale of a solved P (MAP_P_CAPS)."""
    runs = _runs(m, "divergence_p_scale")
    horizon = m["t_final"]["divergence_p_scale"][0]
    seeds = len({r["seed"] for r in runs})
    lines += [f"### Time to divergence against the scale of P (ε = 0.005, case 1, up to "
              f"{horizon:g} s, {_seeds(seeds)} per scale)", "",
              "P solved by `robtrack solve-p` (objective max_margin) under each cap λ_max(P) ≤ c: "
              "the scale of P is a gain of the robust term and of the adaptation "
              "(z = BᵀP[e; ŝ]). λ_max(P) is the solved P's, as the runs used it.", "",
              "| cap c | λ_max(P) | runs | diverged: time to divergence [s], median (min–max) "
              "| reached the horizon: drift verdicts |", "|---|---|---|---|---|"]  # fmt: skip
    for cap in MAP_P_CAPS:
        group = [r["summary"] for r in runs if r["grid"]["controller.lmi.max_eigenvalue"] == cap]
        if not group:
            continue
        largest = float(np.linalg.eigvalsh(np.array(group[0]["P"])).max())
        hit = [s["time_to_divergence"] for s in group if s["diverged"]]
        alive = [s for s in group if not s["diverged"]]
        times = (f"{statistics.median(hit):.4g} ({min(hit):.4g}–{max(hit):.4g}), {len(hit)} of "
                 f"{len(group)}" if hit else "–")  # fmt: skip
        lines.append(f"| {cap:g} | {largest:.3g} | {len(group)} | {times} | "
                     f"{_verdict_counts(alive) if alive else '–'} |")  # fmt: skip
    lines.append("")


def _remedies_section(m: dict[str, Any], lines: list[str]) -> None:
    """Each robustness modification (and a retuning) alone, at the shipped ε, to the
    divergence horizon, ideal and sensed: does the loop still diverge, and does what survives
    settle at every checked horizon? Then which remedy, if any, keeps it settled."""
    horizons = m["horizons"]["checked"]
    lines += ["### Remedies at ε = 0.005 (case 1)", "",
              "Each modification alone (`robtrack.report.REMEDIES`): the boundary layer's floor "
              "δ0 = 0.05, σ-modification σ_l = 0.1, e-modification σ_e = 1, a dead zone "
              "‖z‖ < 0.05, a projection at φ_max = 10, and retuned gains (kp = 100, kv = 20, "
              "M0 = diag(5.33, 1.33), P solved); in the ideal loop each modification also at "
              "the values of `REMEDY_SWEEP` (variant `<setting>_<value>`); under the sensor (12-bit encoder, the law "
              "sampled at 1 kHz) also sampling at 2.5 and 5 kHz and the observer's output "
              "saturated at L = 2, 0.5 and 0.25 rad/s (`SENSED_REMEDIES`). Each run goes to the divergence horizon "
              "and is judged at every checked horizon on its prefix; not diverging is not "
              "settling. The error, torque and estimate columns are medians over the runs that "
              "reached the horizon.", ""]  # fmt: skip
    settled_by_study = {}
    for study, label in (("remedies", "ideal sensing, continuous control"),
                         ("remedies_sensed", "12-bit encoder, 1 kHz sampled control")):  # fmt: skip
        runs = _runs(m, study)
        horizon = m["t_final"][study][0]
        seeds = len({r["seed"] for r in runs})
        lines += [f"#### {label} ({horizon:g} s, {_seeds(seeds)} each)", "",
                  "| remedy | runs | diverged (median time [s]) | "
                  + " | ".join(f"drift at {h:g} s" for h in horizons)
                  + " | max \\|e\\| final [rad] | peak \\|τ\\| [N·m] | τ power above the "
                  "chatter frequency | estimate at the end |",
                  "|---|---|---|" + "---|" * len(horizons) + "---|---|---|---|"]  # fmt: skip
        settled: dict[str, list[str]] = {"every": [], "last": [], "not": []}
        for name in dict.fromkeys(r["variant"] for r in runs):
            group = _runs(m, study, name)
            ok, diverged = _split(group)
            when = (f" ({statistics.median(s['divergence_time'] for s in diverged):.4g})"
                    if diverged else "")  # fmt: skip
            at = [_counts_text(Counter(r["summary"]["drift_verdict_at"].get(f"{h:g}", "–")
                                       for r in group)) for h in horizons]  # fmt: skip
            cells = [_fmt(_median_joints(ok, key)) if ok else "–" for key in
                     ("max_abs_error_final", "peak_torque",
                      "torque_high_frequency_share")]  # fmt: skip
            est = f"{statistics.median(s['final_estimate'] for s in ok):.3g}" if ok else "–"
            lines.append(f"| {name} | {len(group)} | {len(diverged)}{when} | {' | '.join(at)} | "
                         f"{' | '.join(cells)} | {est} |")  # fmt: skip
            verdicts_at = [r["summary"]["drift_verdict_at"] for r in group]
            longest = f"{max(horizons):g}"
            if group and all(list(v.values()) == ["settled"] * len(horizons)
                             for v in verdicts_at):  # fmt: skip
                settled["every"].append(name)
            elif group and all(v.get(longest) == "settled" for v in verdicts_at):
                settled["last"].append(name)
            else:
                settled["not"].append(name)
        settled_by_study[label] = (settled, horizon, seeds)
        lines.append("")
    for label, (settled, horizon, seeds) in settled_by_study.items():
        parts = [f"settled in all {seeds} runs at every checked horizon: "
                 f"{', '.join(settled['every']) or 'none'}",
                 f"settled in all {seeds} runs at {horizon:g} s, after drifting at a shorter "
                 f"horizon in some: {', '.join(settled['last']) or 'none'}",
                 f"diverged or not settled at {horizon:g} s in some run: "
                 f"{', '.join(settled['not']) or 'none'}"]  # fmt: skip
        lines.append(f"- {label}: " + "; ".join(parts) + ".")
    lines.append("")


def _divergence_section(out: Path, m: dict[str, Any], lines: list[str]) -> None:
    """Time to divergence against ε, with censored runs marked, the drift verdict of those that
    survived, a log–log fit and its figure."""
    from robtrack.plots import plot_time_to_divergence

    runs = _runs(m, "divergence_eps")
    horizon = m["t_final"]["divergence_eps"][0]
    seeds = len({r["seed"] for r in runs})
    lines += [f"### Time to divergence against ε (case 1, up to {horizon:g} s, {_seeds(seeds)} "
              "per ε)", "",
              "A run that does not diverge is censored at the horizon: no divergence was seen "
              "up to then, which is not convergence (its drift verdict says whether it had "
              "settled).", "",
              "| ε [s] | runs | diverged | time to divergence [s], median (min–max) | "
              "censored at the horizon: drift verdicts |", "|---|---|---|---|---|"]  # fmt: skip
    points, censored = [], []
    for eps in DIVERGENCE_EPS:
        group = [r["summary"] for r in runs if r["grid"]["observer.eps"] == eps]
        hit = [s["time_to_divergence"] for s in group if s["diverged"]]
        alive = [s for s in group if not s["diverged"]]
        points += [(eps, t) for t in hit]
        censored += [(eps, s["time_to_divergence"]) for s in alive]
        times = (f"{statistics.median(hit):.4g} ({min(hit):.4g}–{max(hit):.4g})" if hit
                 else "–")  # fmt: skip
        verdicts_alive = ", ".join(f"{v} {n}" for v, n in sorted(
            Counter(s["drift_verdict"] for s in alive).items())) or "–"  # fmt: skip
        lines.append(f"| {eps:g} | {len(group)} | {len(hit)} | {times} | {verdicts_alive} |")
    fit = divergence_fit(points)
    lines.append("")
    if fit is None:
        lines.append("Too few diverged runs at distinct ε for a fit of time to divergence "
                     "against ε.")  # fmt: skip
    else:
        lines.append(f"Fitted over the {fit['runs']} diverged runs: time to divergence ∝ "
                     f"ε^k with k = {fit['exponent']:.3g} (95 % interval {fit['low']:.3g} to "
                     f"{fit['high']:.3g}); the censored runs are left out of the fit.")  # fmt: skip
    _threshold_ratios(m, runs, lines)
    if points:
        figure = plot_time_to_divergence(points, censored, fit, horizon,
                                         out / "figures" / "time_to_divergence.png")  # fmt: skip
        lines += ["", f"![time to divergence against ε](figures/{figure.name})", ""]
    else:  # an empty figure says nothing: no run diverged within the horizon
        lines += ["", f"No run diverged within {horizon:g} s: no figure of time to divergence.",
                  ""]  # fmt: skip
    _horizons_table(out, runs, horizon, lines)


def _threshold_value(bracket: dict[str, Any]) -> float | None:
    """The geometric middle of a found bracket of φ* (None when the search found no bracket)."""
    low, high = bracket.get("low"), bracket.get("high")
    return None if low is None or high is None else math.sqrt(low * high)


def _threshold_ratios(m: dict[str, Any], runs: list[dict[str, Any]], lines: list[str]) -> None:
    """φ̂ at divergence of every diverged run of the study beside φ*, per ε: the mechanism."""
    found = m.get("thresholds") or {}
    if not found:
        return
    any_bracket = next(iter(found.values()))
    lines += ["", "#### The estimate at divergence against the frozen-estimate threshold φ*", "",
              "φ*: with the estimate frozen at φ (`controller.estimate0 = controller.projection "
              f"= φ`), the loop of case 1 is run {any_bracket['horizon']:g} s on the shipped "
              "seed, and the bracket is bisected on log φ until its ratio is within "
              f"{1 + any_bracket['tolerance']:g} (`robtrack threshold`, docs/control-law.md). "
              "Beside it the estimate at the end of every diverged run of the table above "
              "(its value when the run passed a divergence bound).", "",
              "| ε [s] | φ* bracket | runs of the bisection | diverged runs | φ̂ at divergence, "
              "median (min–max) | φ̂ at divergence / φ*, median (min–max) |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    ratios_all = []
    for eps in DIVERGENCE_EPS:
        bracket = found.get(f"{eps:g}")
        if bracket is None:
            continue
        threshold = _threshold_value(bracket)
        shown = ("–" if threshold is None
                 else f"{bracket['low']:.4g}–{bracket['high']:.4g}")  # fmt: skip
        hit = [r["summary"]["final_estimate"] for r in runs
               if r["grid"]["observer.eps"] == eps and r["summary"]["diverged"]]  # fmt: skip
        if hit and threshold is not None:
            ratios = [v / threshold for v in hit]
            ratios_all += ratios
            estimate = f"{statistics.median(hit):.4g} ({min(hit):.4g}–{max(hit):.4g})"
            ratio = (f"{statistics.median(ratios):.3g} ({min(ratios):.3g}–"
                     f"{max(ratios):.3g})")  # fmt: skip
        else:
            estimate = ratio = "–"
        lines.append(f"| {eps:g} | {shown} | {bracket['runs']} | {len(hit)} | {estimate} | "
                     f"{ratio} |")  # fmt: skip
    lines.append("")
    if ratios_all:
        below = sum(r < 1.0 for r in ratios_all)
        lines.append(f"Over the {len(ratios_all)} diverged runs, the estimate at divergence is "
                     f"{min(ratios_all):.3g}–{max(ratios_all):.3g} times φ* (median "
                     f"{statistics.median(ratios_all):.3g}).")  # fmt: skip
        if below == 0:
            lines[-1] += (" Every run diverged after its growing estimate had passed the level "
                          "at which the loop with the estimate frozen is unstable (the estimate "
                          "keeps growing while the run leaves its bounds, so its value at the "
                          "bound overshoots φ*).")  # fmt: skip
        else:
            lines[-1] += (f" {below} of them ended with the estimate below φ*: the frozen "
                          "threshold on the shipped seed does not explain those.")  # fmt: skip
    else:
        lines.append("No run of the study diverged: nothing to hold against φ*.")
    lines.append("")


#: the horizons [s] the long runs' error is read at (those within the study's horizon)
READ_AT = (300.0, 1000.0, 3000.0)


def _horizons_table(out: Path, runs: list[dict[str, Any]], horizon: float,
                    lines: list[str]) -> None:  # fmt: skip
    """‖e‖ over the window before each horizon of :data:`READ_AT`, from the runs' curves
    (‖e(t)‖ every 10 ms): whether the error stays put, grows, or the run is gone by then; and
    the long-horizon figure, one seed per ε."""
    from robtrack.plots import plot_long_horizon

    at = [h for h in READ_AT if h <= horizon] or [horizon]
    window = min(100.0, at[0] / 3)
    lines += [f"Max ‖e‖ [rad] over the {window:g} s before each horizon, median over the runs "
              "that reached it (n: how many did), from the runs' ‖e(t)‖ curves:", "",
              "| ε [s] | " + " | ".join(f"by {h:g} s" for h in at) + " |",
              "|---|" + "---|" * len(at)]  # fmt: skip
    curves = {}
    for eps in DIVERGENCE_EPS:
        group = [r for r in runs if r["grid"]["observer.eps"] == eps]
        cells = []
        loaded = []
        for r in group:
            curve = np.load(out / r["dir"] / "curve.npy")
            loaded.append((r, curve))
        for h in at:
            reached = [c for r, c in loaded if r["summary"]["t_end"] >= h - 1e-9]
            values = [float(c[(c[:, 0] > h - window) & (c[:, 0] <= h + 1e-9), 1].max())
                      for c in reached if ((c[:, 0] > h - window) & (c[:, 0] <= h + 1e-9)).any()]  # fmt: skip
            cells.append(f"{statistics.median(values):.3g} (n = {len(values)})" if values
                         else "diverged before")  # fmt: skip
        lines.append(f"| {eps:g} | " + " | ".join(cells) + " |")
        if loaded:
            r, c = loaded[0]
            diverged = r["summary"]["divergence_time"] if r["summary"]["diverged"] else None
            curves[f"ε = {eps:g}"] = (c[:, 0], c[:, 1], diverged)
    figure = plot_long_horizon(curves, out / "figures" / "long_horizon.png")
    lines += ["", f"![the error over the long horizon](figures/{figure.name})", ""]


def _long_horizon(m: dict[str, Any], lines: list[str]) -> None:
    t_long = m["t_final"]["long_case1"][0]
    lines += [f"## 5. The long horizon ({t_long:g} s)", "",
              "Each run of the long-horizon study: when and why it diverged (the first divergence "
              "bound it passed: `simulation.error_bound`, `torque_bound`, `estimate_bound`, "
              "`position_bound`), the best tracking it achieved (the smallest max \\|e\\| over a "
              "window of `output.final_window` seconds, and when that window ended), and the "
              "estimate at the end of the run (at divergence, for a diverged run).", "",
              "| case | variant | seed | status | ended at [s] | divergence | best max \\|e\\| "
              "[rad] | at [s] | estimate at the end |",
              "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for study, case in (("long_case1", "case 1"), ("long_case2", "case 2")):
        for run in _runs(m, study):
            s = run["summary"]
            best = s["best_window_error"]
            at = s["best_window_end"]
            lines.append(
                f"| {case} | {run['variant']} | {run['seed']} | {s['status']} | {s['t_end']:.4g} | "
                f"{s['divergence_reason'] or '–'} | {'–' if best is None else f'{best:.3g}'} | "
                f"{'–' if at is None else f'{at:.3g}'} | {s['final_estimate']:.4g} |"
            )
    lines.append("")
    lines += [f"Case 1 over {t_long:g} s for smaller ε (the default is 0.005; the true-velocity "
              "reference is the limit ε → 0):", "",
              "| ε | runs ok | diverged (at [s]) | max \\|e\\| over the last window [rad] | "
              "estimate at the end | largest \\|slope\\| over the last window [1/s] |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    groups = [(eps, [r for r in _runs(m, "long_eps") if r["grid"]["observer.eps"] == eps])
              for eps in LONG_EPS_VALUES]  # fmt: skip
    groups += [(_runs(m, "long_case1", "observer")[0]["eps"], _runs(m, "long_case1", "observer")),
               ("true velocity", _runs(m, "long_case1", "true_velocity"))]  # fmt: skip
    for eps, group in groups:
        ok, diverged = _split(group)
        times = [s["divergence_time"] for s in diverged]
        when = f" ({statistics.median(times):.4g}, median)" if times else ""
        err = _fmt(_median_joints(ok, "max_abs_error_final")) if ok else "–"
        est = f"{statistics.median(s['final_estimate'] for s in ok):.3g}" if ok else "–"
        slope = f"{max(abs(s['estimate_slope_final']) for s in ok):.3g}" if ok else "–"
        label = eps if isinstance(eps, str) else f"{eps:g}"
        lines.append(f"| {label} | {len(ok)} | {len(diverged)}{when} | {err} | "
                     f"{est} | {slope} |")  # fmt: skip
    lines.append("")


def _sensitivity(m: dict[str, Any], lines: list[str]) -> None:
    ok, diverged = _split(_runs(m, "seeds"))
    t_short = m["t_final"]["seeds"][0]
    lines += ["## 7. Sensitivity", ""]
    if ok:
        errs = np.array([s["max_abs_error_final"] for s in ok])
        lines.append(f"Over {len(ok)} switching seeds that finished ok (case 1, {t_short:g} s; "
                     f"{len(diverged)} diverged, left out): max |e| final median "
                     f"{_fmt(np.median(errs, 0))}, min {_fmt(errs.min(0))}, max "
                     f"{_fmt(errs.max(0))} rad.")  # fmt: skip
    else:
        lines.append(f"Every one of the {len(diverged)} seed runs diverged within {t_short:g} s.")
    lines += ["", "| ε | runs ok | diverged (at [s]) | median max \\|e\\| final over the ok runs "
              "[rad] |", "|---|---|---|---|"]  # fmt: skip
    for eps in EPS_VALUES:
        group = [r for r in _runs(m, "eps") if r["grid"]["observer.eps"] == eps]
        ok, diverged = _split(group)
        med = _fmt(_median_joints(ok, "max_abs_error_final")) if ok else "–"
        when = ", ".join(f"{s['divergence_time']:.3g}" for s in diverged)
        lines.append(f"| {eps:g} | {len(ok)} | {len(diverged)}{f' ({when})' if when else ''} | "
                     f"{med} |")  # fmt: skip
    kv = _summary(m, "kv12-2")
    lines += ["", f"Both kv readings run: kv = diag(12, 2) ends at "
              f"{_fmt(kv['max_abs_error_final'])} rad (diverged: {kv['diverged']}).", ""]  # fmt: skip


def _verdict_counts(summaries: list[dict[str, Any]]) -> str:
    """'settled 3, drifting 2': the drift verdicts of runs (robtrack.drift)."""
    counts = Counter(str(s.get("drift_verdict") or "–") for s in summaries)
    return ", ".join(f"{verdict} {n}" for verdict, n in sorted(counts.items())) or "–"


def _baselines_section(m: dict[str, Any], lines: list[str]) -> None:
    lines += ["## 8. Against the baselines that need no velocity sensor, at their defaults", "",
              "Every law at its default gains (each law's defaults differ in bandwidth: section "
              "10 tunes every law by one procedure). "
              "Every law fed the same measured q; ADRC and the dirty-derivative PD estimate the "
              "velocity themselves, the others use the high-gain observer. Medians over the runs "
              "that finished ok, per joint; chattering after the transient (`torque_variation_rate`,"
              " `torque_high_frequency_share`). See docs/control-law.md for each law.", ""]  # fmt: skip
    for study in ("baselines_case1", "baselines_case2"):
        t_final = m["t_final"][study][0]
        lines += [f"### {study.split('_')[1]}, {t_final:g} s", "",
                  "| law | runs | diverged | RMS e final [rad], median [95 % CI] | RMS e whole run "
                  "[rad] | max \\|e\\| final [rad] | peak \\|τ\\| [N·m] | τ range after the "
                  "transient [N·m] | τ variation [N·m/s] | τ power above the chatter frequency |",
                  "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
        from robtrack.stats import median_interval

        for name, t in _variant_medians(m, study).items():
            ok, _ = _split(_runs(m, study, name))
            final = (_interval_cells([median_interval([s["rms_error_final"][j] for s in ok])
                                      for j in range(len(ok[0]["rms_error_final"]))])
                     if ok else "–")  # fmt: skip
            cells = [_fmt(t[k]) if k in t else "–" for k in (
                "rms_error", "max_abs_error_final", "peak_torque", "torque_range_after_transient",
                "torque_variation_rate", "torque_high_frequency_share")]  # fmt: skip
            lines.append(f"| {name} | {t['runs']} | {len(t['diverged'])} | {final} | "
                         f"{' | '.join(cells)} |")  # fmt: skip
        lines.append("")
    chains = [k for k in m["studies"] if k.startswith("chains_")]
    if chains:
        t_final = m["t_final"][chains[0]][0]
        lines += [f"### The n-joint arms, {t_final:g} s", "",
                  "Theorem 1 and the published output-feedback laws (docs/control-law.md) on the "
                  "shipped PUMA 560 and Panda configs (payloads switching), each law at its "
                  "defaults: the configs' gains are Theorem 1's, so this shows that the designs "
                  "run on n joints, not which is best there (section 10 tunes on case 1 only). "
                  "Medians over the runs that finished ok, per joint.", "",
                  "| arm | law | runs | diverged | drift of the ok runs | max \\|e\\| final [rad] "
                  "| peak \\|τ\\| [N·m] |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        for study in chains:
            robot = study.removeprefix("chains_")
            for name, t in _variant_medians(m, study).items():
                ok, _ = _split(_runs(m, study, name))
                cells = [_fmt(t[k]) if k in t else "–" for k in ("max_abs_error_final",
                                                                  "peak_torque")]  # fmt: skip
                lines.append(f"| {robot} | {name} | {t['runs']} | {len(t['diverged'])} | "
                             f"{_verdict_counts(ok)} | {' | '.join(cells)} |")  # fmt: skip
        lines.append("")
    long_t = m["t_final"]["long_baselines"][0]
    lines += [f"### The long horizon (case 1, {long_t:g} s)", "",
              "| law | runs | diverged (median time [s]) | drift of the ok runs | max \\|e\\| "
              "over the last window [rad] |", "|---|---|---|---|---|"]  # fmt: skip
    rows = [("theorem1", _runs(m, "long_case1", "observer"))]
    rows += [(name, _runs(m, "long_baselines", name)) for name in
             dict.fromkeys(r["variant"] for r in m["studies"]["long_baselines"])]  # fmt: skip
    for name, runs in rows:
        ok, diverged = _split(runs)
        when = (f" ({statistics.median(s['divergence_time'] for s in diverged):.4g})"
                if diverged else "")  # fmt: skip
        err = _fmt(_median_joints(ok, "max_abs_error_final")) if ok else "–"
        lines.append(f"| {name} | {len(runs)} | {len(diverged)}{when} | {_verdict_counts(ok)} "
                     f"| {err} |")  # fmt: skip
    lines.append("")


def _interval_cells(values: Sequence[tuple[float, float, float]]) -> str:
    return " / ".join(f"{mid:.3g} [{low:.3g}, {high:.3g}]" for mid, low, high in values)


def _tuned_section(out: Path, m: dict[str, Any], lines: list[str]) -> None:
    from robtrack.comparison import (
        TUNED_LAWS,
        VARIATION_BUDGET,
        effort_points,
        front_points,
        label,
        paired_comparisons,
        variant_table,
    )
    from robtrack.plots import plot_tuned_effort, plot_tuned_fronts

    h = m["horizons"]
    tuning = m["tuning"]
    any_study = next(iter(tuning.values()))
    lines += ["## 10. Every law tuned by the same procedure", "",
              f"Each law of {', '.join(TUNED_LAWS)} tuned on case 1 by `robtrack tune` "
              f"({any_study['sampler']['library']}, {any_study['sampler']['name']}, seed "
              f"{any_study['sampler']['seed']}): at least {h['tune_trials']} trials"
              + (f", {h['tune_trials_per_parameter']} per parameter searched"
                 if h.get("tune_trials_per_parameter") else "")
              + f", × {h['tune_seeds']} training seeds of {h['tune_horizon']:g} s per law and "
              "torque budget, the first trial the config's own gains "
              f"(peak \\|τ_j\\| ≤ {', '.join(f'{b:g}' for b in h['tune_budgets'])} N·m; torque "
              f"variation after the transient ≤ {VARIATION_BUDGET:g} N·m/s), minimising the "
              "median final-window RMS e of the largest joint; the training seeds are 10¹² + k, "
              "every result below is on seeds 0 … N−1 (`robtrack.comparison`, docs/recipes.md). "
              "The defaults-only comparison is section 8.", "",
              "| law @ budget | feasible trials | training error [rad] | converged | "
              "limited by its range | tuned keys |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for name, study in tuning.items():
        best = study["best"]
        if best is None:
            lines.append(f"| {name} | 0 of {study['trials_complete']} | – | – | – | no feasible "
                         "gains |")  # fmt: skip
            continue
        keys = ", ".join(f"{k.split('.')[-1]} = " + (" / ".join(f"{x:.3g}" for x in v)
                         if isinstance(v, list) else f"{v:.3g}")
                         for k, v in best["overrides"].items())  # fmt: skip
        if study.get("best_is_start"):
            keys += " (the config's own)"
        convergence = study.get("convergence") or {}
        converged = "yes" if convergence.get("converged") else "no"
        limited = ", ".join(f"{k} ({side})" for k, side in
                            sorted((study.get("limited_by_range") or {}).items())) or "no"  # fmt: skip
        lines.append(f"| {name} | {study['trials_feasible']} of {study['trials_complete']} | "
                     f"{best['values'][0]:.3g} | {converged} | {limited} | {keys} |")  # fmt: skip
    lines.append("")
    titles = {"tuned_case1": "case 1", "tuned_case2": "case 2 (gains tuned on case 1)",
              "tuned_long": "case 1, long horizon",
              "tuned_sensing": "case 1, 12-bit encoder, control sampled at 1 kHz"}  # fmt: skip
    for study, title in titles.items():
        if study not in m["studies"]:
            if study == "tuned_sensing":
                lines += ["On case 2 and under realistic sensing the tuned laws run in the full "
                          "report only (each law's sampled kernel is a compile of its own).",
                          ""]  # fmt: skip
            continue
        runs = m["studies"][study]
        t_final = m["t_final"][study][0]
        seeds = len({r["seed"] for r in runs})
        lines += [f"### Tuned: {title}, {t_final:g} s, {seeds} held-out seeds", "",
                  "Per joint (joint 1 / joint 2): the median over the runs that did not diverge, "
                  "with the 95 % bootstrap interval of the median for the final-window error.",
                  "", "| law @ budget | runs | diverged | drift of the ok runs | RMS e final "
                  "[rad] | RMS e transient [rad] | peak \\|τ\\| [N·m] | τ variation [N·m/s] |",
                  "|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for row in variant_table(runs):
            if "final" not in row:
                lines.append(f"| {row['variant']} | {row['runs']} | {row['diverged']} | – | – | "
                             "– | – | – |")  # fmt: skip
                continue
            lines.append(f"| {row['variant']} | {row['runs']} | {row['diverged']} | "
                         f"{row['drift']} | {_interval_cells(row['final'])} | "
                         f"{_fmt(row['transient'])} | {_fmt(row['peak'])} | "
                         f"{_fmt(row['variation'])} |")  # fmt: skip
        comparisons = paired_comparisons(runs)
        if comparisons:
            lines += ["", "Paired, final-window RMS e (the paper's law is a; Holm over the "
                      f"{len(comparisons)} comparisons of this table; \"smaller\" needs "
                      "significance and a difference beyond 5 % of the other's median):", ""]  # fmt: skip
            lines += ["| law @ budget vs law, joint | medians [rad] | median difference [95 % CI] "
                      "| a smaller in | Holm p | verdict |", "|---|---|---|---|---|---|"]  # fmt: skip
            for c in comparisons:
                low, high = c.interval
                lines.append(f"| {c.label} | {c.median_a:.3g} vs {c.median_b:.3g} | "
                             f"{c.median_difference:+.2g} [{low:+.2g}, {high:+.2g}] | "
                             f"{c.a_smaller_in} of {c.pairs} | {c.p_adjusted:.2g} | "
                             f"{c.verdict} |")  # fmt: skip
        lines.append("")
    _replicates_table(m, lines)
    _restarts_table(m, lines)
    _replicates_long_table(m, lines)
    _tuning_figures(out, m, lines)
    fronts = {label(law, b): front_points(out / "tuning" / f"{law}-{b:g}")
              for law in TUNED_LAWS for b in h["tune_budgets"]}  # fmt: skip
    figures = out / "figures"
    front = plot_tuned_fronts(fronts, figures / "tuned_fronts.png")
    lines += [f"![the tuning trials' fronts]({front.relative_to(out)})", ""]
    if "tuned_case1" in m["studies"]:
        effort = plot_tuned_effort(effort_points(m["studies"]["tuned_case1"]),
                                   figures / "tuned_effort.png")  # fmt: skip
        lines += [f"![error against effort, held out]({effort.relative_to(out)})", ""]


def _replicates_table(m: dict[str, Any], lines: list[str]) -> None:
    """Each paired verdict of the tuned case-1 comparison with every sampler seed's tuning."""
    from robtrack.comparison import paired_comparisons

    by_seed = tuning_runs(m)
    if len(by_seed) < 2 or not by_seed[next(iter(by_seed))]:
        return
    verdicts: dict[str, dict[int, dict[str, str]]] = {}  # pair → seed → joint → verdict
    for seed, runs in by_seed.items():
        for c in paired_comparisons(runs):
            pair, joint = c.label.split(", joint ")
            verdicts.setdefault(pair, {}).setdefault(seed, {})[joint] = c.verdict
    seeds = list(by_seed)
    t_final = m["t_final"].get("tuned_case1", [float("nan")])[0]
    held_out = len({r["seed"] for r in by_seed[seeds[0]]})
    same = total = 0
    rows = []
    for pair, found in verdicts.items():
        joints = sorted({j for per_seed in found.values() for j in per_seed}, key=int)
        cells = [" / ".join(found.get(seed, {}).get(j, "–") for j in joints) for seed in seeds]
        agree = [len({found.get(seed, {}).get(j, "–") for seed in seeds}) == 1 for j in joints]
        same, total = same + sum(agree), total + len(agree)
        rows.append(f"| {pair} | {' | '.join(cells)} | {'yes' if all(agree) else 'no'} |")
    lines += ["### Does a tuned verdict survive another tuning run?", "",
              "Every law tuned again by the same procedure and budget with sampler seed"
              f"{'s' if len(seeds) > 2 else ''} "
              f"{', '.join(str(seed) for seed in seeds[1:])} (`robtrack tune --sampler-seed`), "
              f"then run on the same {held_out} held-out seeds of case 1 over {t_final:g} s and "
              "compared as above (Holm within each seed's table). Per pair, the verdict on joint "
              f"1 / joint 2 with each sampler seed: {same} of {total} verdicts are the same with "
              "every seed.", "",
              "| law @ budget vs law | " + " | ".join(f"sampler seed {seed}" for seed in seeds)
              + " | the same with every seed |",
              "|---|" + "---|" * len(seeds) + "---|", *rows, ""]  # fmt: skip


def _restarts_table(m: dict[str, Any], lines: list[str]) -> None:
    """The tuned case-1 comparison with the tuning run as a unit of inference: every restart
    (sampler seed) × held-out seed, its probability of improvement with a stratified bootstrap
    interval, and whether the sign depends on the tuning run."""
    from robtrack.comparison import restart_comparisons

    by_restart = tuning_runs(m)
    if len(by_restart) < 2 or not by_restart[next(iter(by_restart))]:
        return
    found = restart_comparisons(by_restart)
    if not found:
        return
    depends = sum(c.verdict.startswith("undecided: depends") for c in found)
    decided = sum(c.verdict in ("smaller", "larger") for c in found)
    restarts = len(by_restart)
    lines += ["### The tuned comparison over tuning runs × seeds", "",
              f"The same runs as above, every one of the {restarts} tuning runs (sampler seeds) "
              "of each law taken together with the held-out seeds they share: P(a < b) is the "
              "probability that a random tuning run of the paper's law a has a smaller "
              "final-window RMS e than one of law b on a random held-out seed (ties ½, a "
              "diverged run a loss), with its 95 % stratified bootstrap interval (tuning runs "
              "of each law and seeds resampled; Agarwal et al. 2021). \"smaller\" / "
              "\"larger\": the interval lies above / below ½; \"undecided: depends on the "
              "tuning run\": some pair of tuning runs has a's median paired difference below "
              "−5 % of b's median and another above +5 %, so the sign is the tuning's, not the "
              "law's; fewer than 12 shared seeds decide nothing. Each interval is at 95 % on "
              f"its own, not adjusted over the {len(found)} comparisons. {decided} of "
              f"{len(found)} comparisons are decided; {depends} depend on the tuning run.", "",
              "| law @ budget vs law, joint | tuning runs × seeds | P(a < b) [95 % CI] | "
              "pairs of tuning runs a smaller / larger | verdict |",
              "|---|---|---|---|---|"]  # fmt: skip
    for c in found:
        interval = "(too few seeds)" if math.isnan(c.low) else f"[{c.low:.2f}, {c.high:.2f}]"
        lines.append(f"| {c.label} | {c.restarts[0]} and {c.restarts[1]} × {c.seeds} | "
                     f"{c.probability:.2f} {interval} | {c.pairs_smaller} / "
                     f"{c.pairs_larger} of {c.pairs} | {c.verdict} |")  # fmt: skip
    lines.append("")


def _tuning_figures(out: Path, m: dict[str, Any], lines: list[str]) -> None:
    """Each tuning's convergence curve (best feasible training error against trials, one line
    per tuning run) and each tuned law's performance profile on the held-out case-1 runs."""
    from robtrack.plots import plot_convergence_curves, plot_performance_profiles

    curves: dict[str, list[list[float | None]]] = {}
    for tunings in [m["tuning"], *m.get("tuning_replicates", {}).values()]:
        for name, study in tunings.items():
            if study.get("convergence_curve") is not None:
                curves.setdefault(name, []).append(study["convergence_curve"])
    figures = out / "figures"
    if curves:
        path = plot_convergence_curves(curves, figures / "tuning_convergence.png")
        converged = sum(s.get("convergence", {}).get("converged", False)
                        for tunings in [m["tuning"], *m.get("tuning_replicates", {}).values()]
                        for s in tunings.values())  # fmt: skip
        total = sum(len(v) for v in curves.values())
        lines += [f"Convergence: {converged} of {total} tunings meet the rule (best feasible "
                  "error improved by less than 1 % over the last 10 trials per parameter "
                  "searched); the rest did not converge within their budget.", "",
                  f"![convergence of every tuning]({path.relative_to(out)})", ""]  # fmt: skip
    by_law: dict[str, list[float | None]] = {}
    for runs in tuning_runs(m).values():
        for run in runs:
            summary = run["summary"]
            by_law.setdefault(run["variant"], []).append(
                None if summary["diverged"] else max(summary["rms_error_final"])
            )
    if by_law:
        path = plot_performance_profiles(by_law, figures / "tuned_profiles.png")
        lines += ["Performance profiles (case 1, held out, every tuning run and seed): the "
                  "fraction of runs whose largest joint's final-window RMS e is at most τ; a "
                  "diverged run never is.", "",
                  f"![performance profiles]({path.relative_to(out)})", ""]  # fmt: skip


def _replicates_long_table(m: dict[str, Any], lines: list[str]) -> None:
    """Each tuned variant over the long horizon with every sampler seed's gains: its diverged
    runs (median time) and the drift verdicts of the others."""
    from collections import Counter

    by_seed = tuning_runs(m, "tuned_long")
    if len(by_seed) < 2 or not by_seed[next(iter(by_seed))]:
        return
    seeds = list(by_seed)
    cells: dict[str, dict[int, str]] = {}
    for seed, runs in by_seed.items():
        by_variant: dict[str, list[dict[str, Any]]] = {}
        for run in runs:
            by_variant.setdefault(run["variant"], []).append(run["summary"])
        for variant, summaries in by_variant.items():
            diverged = [s for s in summaries if s["diverged"]]
            drift = Counter(str(s.get("drift_verdict") or "–") for s in summaries
                            if not s["diverged"])  # fmt: skip
            text = f"{len(diverged)} of {len(summaries)} diverged"
            if diverged:
                median = statistics.median(s["divergence_time"] for s in diverged)
                text += f" ({median:.4g})"
            if drift:
                text += "; " + ", ".join(f"{v} {n}" for v, n in sorted(drift.items()))
            cells.setdefault(variant, {})[seed] = text
    t_final = m["t_final"].get("tuned_long", [float("nan")])[0]
    held_out = len({r["seed"] for r in by_seed[seeds[0]]})
    lines += [f"The same over {t_final:g} s ({held_out} held-out seeds of case 1): per tuned law, "
              "the runs that diverged of those run (median time to divergence [s]) and the drift "
              "verdicts of the others, with each sampler seed's gains.", "",
              "| law @ budget | " + " | ".join(f"sampler seed {seed}" for seed in seeds) + " |",
              "|---|" + "---|" * len(seeds)]  # fmt: skip
    for variant, per_seed in cells.items():
        lines.append(f"| {variant} | "
                     + " | ".join(per_seed.get(seed, "no feasible gains") for seed in seeds)
                     + " |")  # fmt: skip
    lines.append("")


def _sensing_section(out: Path, m: dict[str, Any], lines: list[str]) -> None:
    from robtrack.plots import plot_sensing

    cells = sensing_cells(m)
    t_final = m["t_final"]["sensing"][0]
    lines += [f"## 9. Without velocity measurement under realistic sensing ({t_final:g} s)", "",
              "Case 1 (Theorem 1, the high-gain observer) for the observer's ε × the encoder's "
              "resolution × the control's sample period (`configs/sweeps/eps_sensing.yaml`; "
              "docs/control-law.md, \"Sensing, sampling, actuation\"). The velocity-estimate "
              "error is the RMS of ê2 − ė after the transient, largest joint. Medians over the "
              f"runs that finished ok; a cell tracks when none diverged and max \\|e\\| over "
              f"the last window stays below {SENSING_TRACKING_RAD} rad in every run.", "",
              "| ε | encoder | control | runs ok | diverged (median at [s]) | max \\|e\\| over "
              "the last window [rad] | velocity-estimate error [rad/s] | peak \\|τ\\| [N·m] | "
              "tracks |", "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for c in cells:
        times = [s["divergence_time"] for s in c["diverged"]]
        when = f" ({statistics.median(times):.4g})" if times else ""
        encoder = "exact" if c["counts"] is None else f"{c['counts']} counts"
        control = "continuous" if c["period"] is None else f"{c['period'] * 1e3:g} ms"
        cells_text = [_fmt(c[k]) if c[k] is not None else "–"
                      for k in ("error", "velocity_error", "peak_torque")]  # fmt: skip
        lines.append(f"| {c['eps']:g} | {encoder} | {control} | {len(c['ok'])} | "
                     f"{len(c['diverged'])}{when} | {' | '.join(cells_text)} | "
                     f"{'yes' if c['tracks'] else 'no'} |")  # fmt: skip
    figure = plot_sensing(cells, out / "figures" / "sensing_velocity_error.png")
    lines += ["", f"![velocity-estimate error](figures/{figure.name})", ""]


def build_report(
    out: str | Path = "results/report",
    quick: bool = False,
    overrides: Sequence[str] = (),
    workers: int | None = None,
    progress: bool = False,
) -> Path:
    """Run (or reuse) what the report needs and write ``REPORT.md``; returns its path.

    ``overrides`` are applied to every run (``--set`` syntax), e.g. to see how a verdict moves;
    the report's header lists them with the horizons the runs really had.
    """
    from robtrack.io import owned_folder

    with owned_folder(out, "report") as folder:
        return _build_report(folder, quick, overrides, workers, progress)


def _build_report(out: Path, quick: bool, overrides: Sequence[str], workers: int | None,
                  progress: bool) -> Path:  # fmt: skip
    from robtrack.io import write_text

    (out / "studies").mkdir(parents=True, exist_ok=True)
    h = QUICK if quick else FULL
    if quick and workers is None:
        workers = 1  # a few short runs: in-process beats starting worker processes
    m = run_studies(out, h, overrides, workers, progress)
    lines = _header(m, quick)
    _in_short(m, quick, lines)
    _table1(lines)
    _p_section(lines)
    _figures(out, m, lines)
    _long_horizon(m, lines)
    _checked_section(m, lines)
    _divergence_section(out, m, lines)
    _map_section(m, lines)
    _p_scale_section(m, lines)
    _remedies_section(m, lines)
    lines += ["## 6. The paper's claims", "",
              "Each verdict names the horizon and the seeds it rests on.", "",
              "| claim | verdict | evidence |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {c} | **{v}** | {e} |" for c, v, e in verdicts(m)]
    lines += ["", "### robtrack's own questions (the paper does not ask them)", "",
              "| question | verdict | evidence |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {c} | **{v}** | {e} |" for c, v, e in questions(m)]
    lines.append("")
    _sensitivity(m, lines)
    _baselines_section(m, lines)
    _sensing_section(out, m, lines)
    _tuned_section(out, m, lines)
    lines += ["## 11. Errata and the realizable law", ""]
    for name in ("errata.md", "control-law.md"):
        path = DOCS / name
        if path.is_file():  # a source checkout: include the text, one heading level down
            text = _links_from(out, path.read_text(encoding="utf-8"))
            lines += [re.sub(r"^(#+)", r"\1##", line) for line in text.splitlines()] + [""]
        else:
            lines += [f"See `docs/{name}` in robtrack's source.", ""]
    report = out / "REPORT.md"
    write_text(report, "\n".join(lines))
    # per-joint metrics are arrays in memory (robtrack.metrics), lists in the file
    as_json = lambda value: value.tolist() if hasattr(value, "tolist") else float(value)  # noqa: E731
    write_text(out / "measurements.json", json.dumps(m, indent=2, default=as_json) + "\n")
    return report
