"""The report's verdicts: each claim of the paper and each of robtrack's questions judged from
the studies' runs by explicit thresholds, over the horizon and seeds it names."""

from __future__ import annotations

import itertools
import math
import statistics
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from robtrack.report.declarations import (
    BOUNDED_SLOPE,
    CHATTER_SHARE,
    CONVERGED_RAD,
    OBSERVER_FACTOR,
    PAPER_LAWS,
    REALISTIC_COUNTS,
    REALISTIC_PERIOD,
    SENSING_TRACKING_RAD,
    TORQUE_RANGE_FRACTION,
    replicate_name,
    sensing_grid,
)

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
    return [_sensing_verdict(m), *_projection_verdict(m), *_baseline_verdicts(m),
            *_protocol_verdict(m), *_tuned_verdicts(m)]  # fmt: skip


def prospective_outcomes(m: dict[str, Any]) -> list[dict[str, Any]]:
    """The projection rule's predictions against what the runs did: per setting and side
    (``below``: predicted to settle, ``above``: to diverge) its bound and, per run, the outcome
    and whether it is a hit (below: finished and settled; above: diverged)."""
    runs = m["studies"].get("prospective", [])
    found = []
    for name, entry in (m.get("prospective") or {}).items():
        for side, bound in (entry["bounds"] or {}).items():
            mine = [r["summary"] for r in runs if r["variant"] == f"{name}@{side}"]
            outcomes = []
            for summary in mine:
                if summary["diverged"]:
                    outcome, hit = (
                        f"diverged at {summary['divergence_time']:.4g} s",
                        side == "above",
                    )
                else:
                    verdict = summary.get("drift_verdict") or "–"
                    outcome, hit = verdict, side == "below" and verdict == "settled"
                outcomes.append({"outcome": outcome, "hit": hit})
            found.append({"setting": name, "side": side, "bound": bound,
                          "bracket": entry["bracket"], "runs": outcomes})  # fmt: skip
    return found


def _projection_verdict(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The design rule, tested prospectively: does a projection below φ* settle and one above
    it diverge, on settings the report runs nowhere else?"""
    from robtrack.report.declarations import PROJECTION_MARGIN

    rows = [r for r in prospective_outcomes(m) if r["runs"]]
    if not rows:
        return []
    horizon = m["t_final"]["prospective"][0]
    runs = [run for r in rows for run in r["runs"]]
    hits = sum(run["hit"] for run in runs)
    claim = (f"a projection {PROJECTION_MARGIN:.0%} below the frozen-estimate threshold φ* "
             f"settles and one {PROJECTION_MARGIN:.0%} above it diverges (robtrack's design rule, "
             "predicted before the runs on settings run nowhere else)")  # fmt: skip
    misses = sorted({f"{r['setting']}@{r['side']}" for r in rows for run in r["runs"]
                     if not run["hit"]})  # fmt: skip
    evidence = (f"case 1, {horizon:g} s, {len({r['setting'] for r in rows})} settings × 2 bounds × "
                f"{_seeds(len(rows[0]['runs']))}: {hits} of {len(runs)} runs as predicted"
                + (f"; missed: {', '.join(misses)}" if misses else "")
                + "; section 5, \"The projection rule, tested prospectively\"")  # fmt: skip
    return [(claim, "shown" if hits == len(runs) else "not shown", evidence)]


def yardstick_results(m: dict[str, Any]) -> list[Any] | None:
    """The ideal condition's tuned laws against each yardstick's on the same held-out seeds
    (robtrack.comparison.yardstick_comparisons), or None when the report ran no yardstick."""
    from robtrack.comparison import YARDSTICKS, yardstick_comparisons

    tuned = m["studies"].get("tuned_case1", [])
    found = {name: m["studies"][f"tuned_case1_{name}"] for name in YARDSTICKS
             if f"tuned_case1_{name}" in m["studies"]}  # fmt: skip
    return yardstick_comparisons(tuned, found) if tuned and found else None


def _protocol_verdict(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Is the tuning protocol's budget enough: is every law's tuning at least as good as its
    one-parameter hand family and as the same protocol with 4× the trials, on held-out seeds?"""
    comparisons = yardstick_results(m)
    if comparisons is None:
        return []
    tuned = m["studies"]["tuned_case1"]
    claim = ("the tuning protocol's gains are at least as good as each law's one-parameter hand "
             "family and as the same protocol with 4× the trials (held-out seeds)")  # fmt: skip
    larger = [c.label for c in comparisons if c.verdict == "larger"]
    undecided = sum(c.verdict == "undecided" for c in comparisons)
    seeds = len({r["seed"] for r in tuned})
    evidence = (f"case 1, ideal sensing, {m['t_final']['tuned_case1'][0]:g} s, {seeds} held-out "
                f"seeds, Holm over {len(comparisons)} comparisons: the yardstick better beyond "
                f"5 % in {len(larger)}" + (f" ({', '.join(larger)})" if larger else "")
                + f", undecided in {undecided}; section 10, \"Is the protocol's budget "
                "enough?\"")  # fmt: skip
    if larger:
        status = "not shown"
    elif undecided or not comparisons:
        status = "undecided"
    else:
        status = "shown"
    return [(claim, status, evidence)]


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


#: the tuned held-out studies a verdict is drawn from, each tested under the condition its
#: gains were tuned under (robtrack.report.declarations.TUNED_UNDER), and how the claim says it
TUNED_VERDICT_STUDIES = {"tuned_case1": "", "tuned_sensing": "; tuned and tested under a 12-bit "
                         "encoder with control sampled at 1 kHz",
                         "tuned_long": "; tuned and tested over the long horizon"}  # fmt: skip


def _tuned_verdicts(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Per condition the report tuned under (ideal sensing over the short horizon, realistic
    sensing, the long horizon) and per paper law: at equal tuning effort, is its final-window
    error no larger than any other law's at the same torque budget (held-out seeds, case 1),
    with the tuning's first sampler seed and again with each other one? A verdict that changes
    with the sampler seed is undecided: it depends on the tuning run; a paper law whose tuned
    gains break a budget on the held-out runs is not shown there."""
    rows = []
    for study, title in TUNED_VERDICT_STUDIES.items():
        if study == "tuned_case1" or study in m["studies"]:
            rows += _tuned_verdicts_of(m, study, title)
    return rows


def _tuned_labels(m: dict[str, Any], study: str) -> set[str]:
    """The variants that the condition of ``study`` found feasible gains for (first seed)."""
    from robtrack.report.declarations import TUNED_UNDER

    first = str(m["horizons"]["tune_sampler_seeds"][0])
    tunings = m.get("tuning_conditions", {}).get(TUNED_UNDER[study], {}).get(first)
    if tunings is None:
        return set(m.get("tuned_variants", {}))
    return {name for name, found in tunings.items() if found.get("best") is not None}


def _tuned_verdicts_of(m: dict[str, Any], study: str, title: str) -> list[tuple[str, str, str]]:
    from robtrack.comparison import PAPER_LAWS as PAPER
    from robtrack.comparison import infeasible_variants, label, paired_comparisons

    by_seed = {seed: paired_comparisons(runs) for seed, runs in tuning_runs(m, study).items()}
    from robtrack.comparison import restart_comparisons

    restarts = tuning_runs(m, study)
    over_restarts = restart_comparisons(restarts) if len(restarts) > 1 else []
    first = m["horizons"]["tune_sampler_seeds"][0]
    runs = m["studies"].get(study, [])
    infeasible = infeasible_variants(runs)
    comparisons = by_seed[first]
    seeds = len({r["seed"] for r in runs})
    t_final = m["t_final"].get(study, [float("nan")])[0]
    tuned = _tuned_labels(m, study)
    rows = []
    for law in PAPER:
        claim = (f"{law} at equal tuning effort tracks at least as well as every other law "
                 f"(final-window RMS e, every joint{title})")  # fmt: skip
        missing = [label(law, b) for b in m["horizons"]["tune_budgets"]
                   if label(law, b) not in tuned]  # fmt: skip
        broken = {name: why for name, why in infeasible.items()
                  if name.partition("@")[0] == law}  # fmt: skip
        if broken:
            rows.append((claim, "not shown", "infeasible at this budget on the held-out runs ("
                         f"case 1, {t_final:g} s, {seeds} seeds, sampler seed {first}): "
                         + "; ".join(f"{name}: {', '.join(why)}" for name, why in broken.items())))  # fmt: skip
            continue
        status, larger, smaller = _tuned_status(comparisons, law)
        if not any(c.label.startswith(f"{law}@") for c in comparisons):
            rows.append((claim, "undecided", f"no tuned comparison ran (no feasible gains: "
                         f"{', '.join(missing) or 'none'})"))  # fmt: skip
            continue
        evidence = (f"case 1, {t_final:g} s, {seeds} held-out seeds, Holm over "
                    f"{len(comparisons)} comparisons, sampler seed {first}: larger than "
                    f"{', '.join(larger) or 'none'}; smaller than {', '.join(smaller) or 'none'}; "
                    "the rest undecided or equal, or not ranked (a law infeasible at this budget "
                    "on the held-out runs); section 10 holds the tables"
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
            if status == "not shown" and not counts["larger"]:
                # each tuning run found it larger than some law, but over the tuning runs no
                # law is decidedly better: the "not shown" is the tuning's, not the law's
                status = "undecided"
                evidence += "; no law is larger than it over the tuning runs, so undecided"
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


def checked_verdicts(m: dict[str, Any], case: int, variant: str) -> dict[float, Counter]:
    """Horizon [s] → the drift verdicts (counted) of ``variant`` of case 1 or 2 at that
    horizon, each run judged on its prefix (robtrack.drift.verdicts_at)."""
    horizons = m["horizons"]["checked"]
    runs = _runs(m, f"horizons_case{case}", variant)
    return {h: Counter(r["summary"]["drift_verdict_at"].get(f"{h:g}", "not reached")
                       for r in runs) for h in horizons}  # fmt: skip


def _counts_text(counts: Counter) -> str:
    return ", ".join(f"{verdict} {n}" for verdict, n in sorted(counts.items())) or "–"


def _verdict_counts(summaries: list[dict[str, Any]]) -> str:
    """'settled 3, drifting 2': the drift verdicts of runs (robtrack.drift)."""
    counts = Counter(str(s.get("drift_verdict") or "–") for s in summaries)
    return ", ".join(f"{verdict} {n}" for verdict, n in sorted(counts.items())) or "–"
