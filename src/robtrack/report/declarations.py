"""The report's studies: the horizons and seeds of the full and the quick report, every study
as a sweep declaration, and the runner that runs (or reuses) them and the φ* bisections."""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

#: the shipped scenarios, package data (the repository's configs/ links here), so the report runs
#: from an installed wheel too
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
#: the repository's docs, embedded in the report when robtrack runs from a source checkout
DOCS = Path(__file__).resolve().parents[3] / "docs"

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
    tune_horizons: tuple[float, ...]  # [s] … reaching the short horizon (ideal, sensing) …
    tune_long_horizons: tuple[float, ...]  # [s] … and the long one (robtrack.comparison) …
    tune_budgets: tuple[float, ...]  # … at each of these peak-torque budgets [N·m] …
    tune_sampler_seeds: tuple[int, ...]  # … once per sampler seed (the first: the tuned laws)
    tune_trials_per_parameter: int  # at least this many trials per parameter a law searches …
    # … then at most this many of compass search per parameter: 0, as the full report of
    # session 19 measured two rounds in place of half the sampler's trials worse (results.md)
    tune_polish_per_parameter: int
    tuned_seeds: int  # held-out seeds per tuned law, short horizon, case 1 and case 2
    tuned_long_seeds: int  # held-out seeds per tuned law, long horizon
    tuned_full: bool  # the tuned laws also on case 2 and tuned and run under realistic sensing
    chain_seeds: int  # per law of CHAIN_LAWS on each arm of CHAIN_ROBOTS …
    chain_robots: tuple[str, ...]  # … these shipped configs (the n-joint arms)
    checked: tuple[float, ...]  # [s] the horizons the drift verdicts are read at (horizons_*)
    threshold_horizon: float  # [s] each frozen-estimate run of the φ* bisection per ε …
    threshold_tolerance: float  # … until the bracket's ratio is within 1 + this
    prospective_seeds: int  # seeds per projection bound of the prospective test (PROSPECTIVE)


FULL = Horizons(short=20.0, long=300.0, seeds=20, long_seeds=10, eps_seeds=5, compare_seeds=20,
                baseline_seeds=50, sensing_seeds=3, divergence=3000.0,
                divergence_seeds=5, tune_trials=30, tune_seeds=3, tune_horizons=(10.0, 20.0),
                tune_long_horizons=(10.0, 30.0, 100.0, 300.0),
                tune_budgets=(150.0, 300.0), tune_sampler_seeds=(0, 1, 2, 3, 4),
                tune_trials_per_parameter=6, tune_polish_per_parameter=0,
                tuned_seeds=20, tuned_long_seeds=12, tuned_full=True,
                chain_seeds=5, chain_robots=("puma560", "panda"),
                checked=(300.0, 1000.0, 3000.0), threshold_horizon=20.0,
                threshold_tolerance=0.05, prospective_seeds=3)  # fmt: skip
QUICK = Horizons(short=2.0, long=6.0, seeds=3, long_seeds=2, eps_seeds=2, compare_seeds=2,
                 baseline_seeds=2, sensing_seeds=1, divergence=6.0,
                 divergence_seeds=1, tune_trials=2, tune_seeds=1, tune_horizons=(1.0, 2.0),
                 tune_long_horizons=(2.0, 6.0),
                 tune_budgets=(300.0,), tune_sampler_seeds=(0, 1),
                 tune_trials_per_parameter=0, tune_polish_per_parameter=0,
                 tuned_seeds=2, tuned_long_seeds=1, tuned_full=False,
                 chain_seeds=1, chain_robots=("puma560",),
                 checked=(2.0, 4.0, 6.0), threshold_horizon=2.0,
                 threshold_tolerance=0.5, prospective_seeds=1)  # fmt: skip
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
REPLICATED = ("tuned_case1", "tuned_long", "tuned_sensing")
#: the condition (robtrack.comparison.conditions) each held-out study's gains were tuned under
TUNED_UNDER = {"tuned_case1": "ideal", "tuned_case2": "ideal", "tuned_long": "long",
               "tuned_sensing": "sensing"}  # fmt: skip


def replicate_name(study: str, seed: int | str) -> str:
    """A held-out study run with the gains of sampler seed ``seed``'s tuning (seed > 0)."""
    return f"{study}_sampler_seed{seed}"


def tuned_studies(h: Horizons, variants: Mapping[str, dict[str, dict[str, Any]]]
                  ) -> dict[str, dict[str, Any]]:  # fmt: skip
    """The tuned laws' held-out studies (seeds 0 … N−1; the tuning trained on 10¹² + k), each
    with the variants tuned under its own condition (``variants``: condition → label →
    overrides; :data:`TUNED_UNDER`); a study whose condition has no feasible variant is left
    out."""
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
                                      seeds=h.tuned_seeds)  # fmt: skip
    return {name: {**study, "variants": variants[TUNED_UNDER[name]]}
            for name, study in found.items() if variants.get(TUNED_UNDER[name])}  # fmt: skip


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
    # every law tuned by one procedure and budget under each condition, then run on held-out
    # seeds under that condition
    from robtrack.comparison import TuningPlan, conditions, tune_every_law, tuned_variants

    plan = TuningPlan(h.tune_trials, h.tune_seeds,
                      conditions(h.tune_horizons, h.tune_long_horizons, h.tuned_full),
                      h.tune_budgets, h.tune_sampler_seeds,
                      h.tune_trials_per_parameter, family_first=True,
                      polish_per_parameter=h.tune_polish_per_parameter)  # fmt: skip
    tunings = tune_every_law(CONFIGS, out / "tuning", plan, list(overrides), workers, progress)
    first, *others = h.tune_sampler_seeds
    # the ideal condition's tunings (the tables of each law's tuning), and every condition's
    m["tuning"] = tunings["ideal"][first]
    m["tuning_replicates"] = {str(seed): tunings["ideal"][seed] for seed in others}
    m["tuning_conditions"] = {name: {str(seed): found for seed, found in by_seed.items()}
                              for name, by_seed in tunings.items()}  # fmt: skip
    m["tuning_cost"] = tuning_cost(tunings)
    variants = {name: tuned_variants(by_seed[first]) for name, by_seed in tunings.items()}
    m["tuned_variants"] = variants["ideal"]
    from robtrack.tuning import check_held_out

    check_held_out(range(max(h.tuned_seeds, h.tuned_long_seeds)), plan.seeds)
    for name, content in tuned_studies(h, variants).items():
        run(name, content)
    # is the protocol's budget enough? its ideal tuning against the law's hand family and
    # against the same protocol with 4× the trials, on the same held-out seeds of case 1
    from robtrack.comparison import yardstick_plans

    m["yardsticks"] = {}
    for name, yardstick in yardstick_plans(plan).items():
        found = tune_every_law(CONFIGS, out / f"tuning-{name}", yardstick, list(overrides),
                               workers, progress, hand_family=name == "family")  # fmt: skip
        m["yardsticks"][name] = found["ideal"][first]
        held_out = tuned_studies(h, {"ideal": tuned_variants(found["ideal"][first])})
        if "tuned_case1" in held_out:
            run(f"tuned_case1_{name}", held_out["tuned_case1"])
    # the tuning again with the other sampler seeds, on the same held-out seeds
    for seed in others:
        replicated = {name: tuned_variants(by_seed[seed]) for name, by_seed in tunings.items()}
        found = tuned_studies(h, replicated)
        for study in REPLICATED:
            if study in found:
                run(replicate_name(study, seed), found[study])
    m["thresholds"] = thresholds(h, overrides)
    m["thresholds_p_scale"] = p_scale_thresholds(h, overrides)
    # the projection rule, tested prospectively: predicted from φ* before the runs
    m["prospective"] = prospective_bounds(h, overrides)
    content = prospective_study(h, m["prospective"])
    if content is not None:
        run("prospective", content)
    return m


def tuning_cost(tunings: Mapping[str, Mapping[int, Mapping[str, dict[str, Any]]]]
                ) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Per condition: the studies, trials and simulated seconds the tuning spent, and the
    share of what every trial at the longest horizon would have cost."""
    found = {}
    for name, by_seed in tunings.items():
        studies = [study for found in by_seed.values() for study in found.values()]
        simulated = sum(s["fidelity"]["simulated_seconds"] for s in studies)
        full = sum(s["fidelity"]["simulated_seconds"] / s["fidelity"]["share_of_single_fidelity"]
                   for s in studies if s["fidelity"]["share_of_single_fidelity"])  # fmt: skip
        found[name] = {"studies": len(studies),
                       "trials": sum(s["trials_complete"] for s in studies),
                       "simulated_seconds": simulated,
                       "share_of_single_fidelity": simulated / full if full else None}  # fmt: skip
    return found


#: the bracket the φ* bisection starts from (the shipped gains' φ* lies within it for every ε
#: of DIVERGENCE_EPS)
THRESHOLD_BRACKET = (1.0, 1000.0)


def _bracket(given: Sequence[str], h: Horizons) -> dict[str, Any] | None:
    """φ*'s bracket for case 1 with ``given`` overrides (None: a law without the estimate)."""
    from robtrack.scenario import load_scenario
    from robtrack.threshold import FROZEN_LAWS, frozen_threshold

    if load_scenario(CONFIGS / "case1.yaml", list(given)).controller.type not in FROZEN_LAWS:
        return None
    result = frozen_threshold(CONFIGS / "case1.yaml", list(given), *THRESHOLD_BRACKET,
                              tolerance=h.threshold_tolerance,
                              horizon=h.threshold_horizon)  # fmt: skip
    return {"low": result.low, "high": result.high, "runs": len(result.runs),
            "horizon": result.horizon, "tolerance": result.tolerance,
            "seeds": list(result.seeds)}  # fmt: skip


#: the projection rule's prospective test (issue 42): case-1 settings the report runs nowhere
#: else (name → overrides), each with φ* bracketed first and then a projection bound
#: PROJECTION_MARGIN below the bracket's low end, predicted to settle, and as far above its
#: high end, predicted to diverge, run to the divergence study's horizon on PROSPECTIVE_SEEDS
PROSPECTIVE = {
    "eps_0.004": {"observer.eps": 0.004},
    "eps_0.007": {"observer.eps": 0.007},
    "encoder_12bit_1khz": {"sensing.counts_per_revolution": 4096, "control.period": 0.001},
    "p_cap_4": {"controller.P": "solve", "controller.lmi.max_eigenvalue": 4.0},
    "gains_20": {"controller.kp": [20.0, 20.0], "controller.kv": [20.0, 20.0],
                 "controller.P": "solve"},
}  # fmt: skip
PROJECTION_MARGIN = 0.25
#: switching seeds no other study of the report runs (theirs are 0 … N−1 and 10¹² + k)
PROSPECTIVE_SEEDS = (7001, 7002, 7003)


def prospective_bounds(h: Horizons, overrides: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per setting of :data:`PROSPECTIVE`: φ*'s bracket and the two projection bounds it
    predicts from (``below``: settles, ``above``: diverges); {} for a law without the
    estimate, and a setting whose bisection found no bracket has no bounds."""
    found: dict[str, dict[str, Any]] = {}
    for name, setting in PROSPECTIVE.items():
        given = [*overrides, *(f"{k}={json.dumps(v)}" for k, v in setting.items())]
        bracket = _bracket(given, h)
        if bracket is None:
            return {}
        bounds = None
        if bracket["low"] is not None and bracket["high"] is not None:
            bounds = {"below": bracket["low"] * (1 - PROJECTION_MARGIN),
                      "above": bracket["high"] * (1 + PROJECTION_MARGIN)}  # fmt: skip
        found[name] = {"bracket": bracket, "bounds": bounds, "overrides": setting}
    return found


def prospective_study(h: Horizons, predicted: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
    """The sweep that tests the predictions: ``<setting>@below`` and ``<setting>@above``, each
    the setting with its projection bound, over the divergence study's horizon."""
    variants = {f"{name}@{side}": {**entry["overrides"], "controller.projection": bound}
                for name, entry in predicted.items() if entry["bounds"]
                for side, bound in entry["bounds"].items()}  # fmt: skip
    if not variants:
        return None
    seeds = list(PROSPECTIVE_SEEDS[: h.prospective_seeds])
    return dict(base="case1.yaml", seeds=seeds, variants=variants,
                overrides={"simulation.t_final": h.divergence, "simulation.record_dt": 0.01,
                           "output.final_window": min(5.0, h.divergence / 2)})  # fmt: skip


def p_scale_thresholds(h: Horizons, overrides: Sequence[str]) -> dict[str, dict[str, Any]]:
    """φ* at the shipped ε for each cap of the P-scale study (its P solved once per cap, then
    given to every frozen run): cap (as text) → bracket; {} for a law without the estimate.
    The quick report brackets the middle cap only."""
    import json as json_module

    from robtrack.lmi import solve_for_scenario
    from robtrack.scenario import load_scenario

    caps = MAP_P_CAPS if h is FULL else MAP_P_CAPS[len(MAP_P_CAPS) // 2 :][:1]
    found: dict[str, dict[str, Any]] = {}
    for cap in caps:
        solving = [*overrides, "controller.P=solve", f"controller.lmi.max_eigenvalue={cap!r}"]
        solved = solve_for_scenario(load_scenario(CONFIGS / "case1.yaml", solving))
        given = [*overrides, f"controller.P={json_module.dumps(solved.P.tolist())}"]
        bracket = _bracket(given, h)
        if bracket is None:
            return {}
        found[f"{cap:g}"] = bracket
    return found


def thresholds(h: Horizons, overrides: Sequence[str]) -> dict[str, dict[str, Any]]:
    """The frozen-estimate stability threshold φ* of case 1 for each ε of the time-to-divergence
    study (robtrack.threshold): ε (as text) → its bracket, the runs that decided it and the
    settings; {} when the overrides change the law to one without the paper's estimate."""
    found: dict[str, dict[str, Any]] = {}
    for eps in DIVERGENCE_EPS:
        bracket = _bracket([*overrides, f"observer.eps={eps!r}"], h)
        if bracket is None:
            return {}
        found[f"{eps:g}"] = bracket
    return found
