"""The reproduction report: the paper's claims checked by robtrack's own runs (`robtrack report`).

Runs (or reuses, by content hash) the scenarios it needs under ``OUT/runs/``, and writes
``OUT/REPORT.md`` with its figures beside it. Every verdict is computed from the runs by the
explicit thresholds below; nothing in the report is typed in by hand. ``quick=True`` uses short
horizons and few seeds (for CI); its verdicts are about those short runs.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robtrack import __version__
from robtrack.scenario import Scenario, load_scenario

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

# --- verdict thresholds ------------------------------------------------------------------------
#: "converges to zero" is granted when max |e_j| over the final window of the long run is below
CONVERGED_RAD = 0.01
#: "the estimate is bounded" is granted when its slope over the final window is below [1/s]
BOUNDED_SLOPE = 0.01
#: "no velocity measurement needed": the observer run's final error within this factor of the
#: true-velocity reference's
OBSERVER_FACTOR = 1.2
#: "torque range significantly reduced": Theorem 2's range below this fraction of the baseline's
TORQUE_RANGE_FRACTION = 0.9


@dataclass
class Horizons:
    short: float
    long: float
    seeds: int
    eps_seeds: int


FULL = Horizons(short=20.0, long=60.0, seeds=20, eps_seeds=5)
QUICK = Horizons(short=2.0, long=4.0, seeds=3, eps_seeds=2)


def _run(
    name: str, config: str, overrides: Sequence[str], out: Path, plots: bool = True
) -> dict[str, Any]:
    """Run (or reuse) one scenario into out/runs/<name>/; returns its summary."""
    from robtrack.experiment import run_scenario
    from robtrack.sweep import scenario_hash

    scenario = load_scenario(CONFIGS / config, list(overrides))
    scenario = scenario.model_copy(update={"name": name})
    run_dir = out / "runs" / name
    digest = scenario_hash(scenario)
    summary_path = run_dir / "summary.json"
    if summary_path.is_file():
        summary = json.loads(summary_path.read_text())
        figures_ok = not plots or (run_dir / "figures" / "tracking.png").is_file()
        if summary.get("scenario_hash") == digest and figures_ok:
            return summary
    return run_scenario(scenario, run_dir, plots=plots, extra={"scenario_hash": digest}).summary


def _slope(run_dir: Path, window: float) -> float:
    from robtrack.io import read_trace

    trace = read_trace(run_dir / "trace.h5")
    late = trace.time >= trace.time[-1] - window
    return float(np.polyfit(trace.time[late], trace.estimate[late], 1)[0])


def _fmt(values: Sequence[float], digits: int = 3) -> str:
    return " / ".join(f"{v:.{digits}g}" for v in values)


def verdicts(m: dict[str, Any]) -> list[tuple[str, str, str]]:
    """(claim, verdict, evidence) rows from the measurements, by the module's thresholds."""
    rows = []
    for case in ("case1", "case2"):
        err = m[f"{case}_long"]["max_abs_error_final"]
        ok = max(err) < CONVERGED_RAD and not m[f"{case}_long"]["diverged"]
        rows.append((f"{case}: tracking error converges to zero",
                     "shown" if ok else "not shown",
                     f"max \\|e\\| over the last {m['window']:g} s: {_fmt(m[case]['max_abs_error_final'])} rad "
                     f"at {m['short']:g} s, {_fmt(err)} rad at {m['long']:g} s "
                     f"(threshold {CONVERGED_RAD} rad)"))  # fmt: skip
        slope = m[f"{case}_slope"]
        rows.append((f"{case}: adaptive estimate bounded",
                     "shown" if abs(slope) < BOUNDED_SLOPE else "not shown",
                     f"slope over the final window {slope:.3g} /s (threshold {BOUNDED_SLOPE} /s), "
                     f"final value {m[f'{case}_long']['final_estimate']:.3g}"))  # fmt: skip
    observer, reference = m["case1"], m["case1_true_velocity"]
    ratio = max(observer["max_abs_error_final"]) / max(reference["max_abs_error_final"])
    ok = not observer["diverged"] and ratio <= OBSERVER_FACTOR
    rows.append(("no velocity measurement needed (observer vs true velocity)",
                 "shown" if ok else "not shown",
                 f"final error with observer {_fmt(observer['max_abs_error_final'])} vs true velocity "
                 f"{_fmt(reference['max_abs_error_final'])} rad (ratio {ratio:.3g}, threshold "
                 f"{OBSERVER_FACTOR}){'; the observer run diverged' if observer['diverged'] else ''}"))  # fmt: skip
    thm2, hinf = m["compare_theorem2"], m["compare_hinf"]
    fractions = [a / b for a, b in zip(thm2["torque_range"], hinf["torque_range"], strict=True)]
    ok = all(f < TORQUE_RANGE_FRACTION for f in fractions)
    rows.append(("torque range reduced versus the H∞ baseline (stand-in for ref 25)",
                 "shown" if ok else "not shown",
                 f"range {_fmt(thm2['torque_range'])} vs {_fmt(hinf['torque_range'])} N·m "
                 f"(fractions {_fmt(fractions)}, threshold {TORQUE_RANGE_FRACTION})"))  # fmt: skip
    smaller = [a < b for a, b in zip(thm2["rms_error"], hinf["rms_error"], strict=True)]
    rows.append(("Theorem 2's error smaller than the baseline's (RMS, per joint)",
                 "shown" if all(smaller) else ("partly" if any(smaller) else "not shown"),
                 f"RMS e {_fmt(thm2['rms_error'])} vs {_fmt(hinf['rms_error'])} rad"))  # fmt: skip
    return rows


def build_report(
    out: str | Path = "results/report", quick: bool = False, overrides: Sequence[str] = ()
) -> Path:
    """Run what the report needs and write ``REPORT.md``; returns its path.

    ``overrides`` are applied to every run (``--set`` syntax), e.g. to see how a verdict moves.
    """
    from robtrack import lmi
    from robtrack.models import parameter_table

    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    h = QUICK if quick else FULL
    common = list(overrides)
    short, long_ = [f"simulation.t_final={h.short}"], [f"simulation.t_final={h.long}"]
    window = min(5.0, h.short / 2)
    win = [f"output.final_window={window}"]
    m: dict[str, Any] = {"window": window, "short": h.short, "long": h.long}
    m["case1"] = _run("case1", "case1.yaml", short + win + common, out)
    m["case2"] = _run("case2", "case2.yaml", short + win + common, out)
    m["case1_long"] = _run("case1_long", "case1.yaml", long_ + win + common, out, plots=False)
    m["case2_long"] = _run("case2_long", "case2.yaml", long_ + win + common, out, plots=False)
    m["case1_true_velocity"] = _run("case1_true_velocity", "case1.yaml",
                                    short + win + common + ["observer.type=none"], out, plots=False)  # fmt: skip
    m["case1_kv12-2"] = _run(
        "case1_kv12-2", "case1_kv12-2.yaml", short + win + common, out, plots=False
    )
    for case in ("case1", "case2"):
        m[f"{case}_slope"] = _slope(out / "runs" / f"{case}_long", window)
    hinf = ["controller.type=hinf", "controller.beta=0.01", "controller.nominal_load=1"]
    m["compare_theorem2"] = _run(
        "compare_theorem2", "case2.yaml", short + win + common, out, plots=False
    )
    m["compare_hinf"] = _run(
        "compare_hinf", "case2.yaml", short + win + common + hinf, out, plots=False
    )
    seeds = {s: _run(f"seed{s:03d}", "case1.yaml", short + win + common + [f"switching.seed={s}"], out,
                     plots=False) for s in range(h.seeds)}  # fmt: skip
    eps = {(e, s): _run(f"eps{e:g}_seed{s:03d}", "case1.yaml",
                        short + win + common + [f"observer.eps={e}", f"switching.seed={s}"], out, plots=False)
           for e in (0.0025, 0.005, 0.01, 0.02) for s in range(h.eps_seeds)}  # fmt: skip

    from robtrack.io import read_trace
    from robtrack.plots import plot_comparison

    figures = out / "figures"
    traces = {"theorem2": read_trace(out / "runs" / "compare_theorem2" / "trace.h5"),
              "hinf": read_trace(out / "runs" / "compare_hinf" / "trace.h5")}  # fmt: skip
    comparison = plot_comparison(traces, figures)

    case1_scenario: Scenario = load_scenario(CONFIGS / "case1.yaml")
    theta, alpha = parameter_table("planar2", [{**(ld.model_extra or {}), "alpha": ld.alpha}
                                               for ld in case1_scenario.robot.loads])  # fmt: skip
    mats = lmi.scenario_matrices(case1_scenario)
    paper_13 = lmi.evaluate_13(lmi.PAPER_P, mats["A"], mats["B"], np.zeros((4, 4)), mats["c"])
    kv_scenario = load_scenario(CONFIGS / "case1_kv12-2.yaml")
    mats_kv = lmi.scenario_matrices(kv_scenario)
    paper_kv = lmi.evaluate_13(
        lmi.PAPER_P, mats_kv["A"], mats_kv["B"], np.zeros((4, 4)), mats_kv["c"]
    )
    solved = lmi.solve_for_scenario(case1_scenario)
    rho_star, _ = lmi.minimum_rho(mats["A"], mats["B"], mats["Q"], case1_scenario.controller.r)

    lines = [
        "# robtrack reproduction report",
        "",
        f"Generated by `robtrack report{' --quick' if quick else ''}` (robtrack {__version__}). "
        f"Horizons: {h.short:g} s (figures), {h.long:g} s (long runs); final window {window:g} s."
        + (
            " **Quick mode: short horizons, verdicts about these short runs only.**"
            if quick
            else ""
        ),
        "",
        "## 1. Table 1 as used (OCR-corrected)",
        "",
        "| σ | m1 | r1 | l1 | m2 | r2 | α | J1 | J2 | m2 r2 l1 | ‖φ_σ‖ |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k, load in enumerate(case1_scenario.robot.loads):
        x = load.model_extra or {}
        lines.append(f"| {k + 1} | {x['m1']} | {x['r1']} | {x['l1']} | {x['m2']} | {x['r2']} | "
                     f"{load.alpha} | {theta[k, 0]:.4g} | {theta[k, 1]:.4g} | {theta[k, 2]:.4g} | "
                     f"{np.linalg.norm(np.concatenate([theta[k], alpha[k]])):.4g} |")  # fmt: skip
    lines += [
        "",
        "## 2. P",
        "",
        f"The paper's P against (13) with Q = 0: λ_max(AᵀP + PA + cPBBᵀP) = "
        f"{paper_13.lambda_max_unweighted:.4g} for kv = diag(12, 12) and "
        f"{paper_kv.lambda_max_unweighted:.4g} for kv = diag(12, 2) (c = {mats['c']:.4g}).",
        f"robtrack's solved P (minimum trace, Q = {case1_scenario.controller.lmi.Q}): eigenvalues "
        f"{_fmt(np.linalg.eigvalsh(solved.P), 4)}, margin {solved.margin:.3g}. Smallest attainable "
        f"ρ for these gains, r and Q: ρ* = {rho_star:.4g} (the paper uses ρ = 0.7).",
        "",
        "## 3. Figures 3 and 4 (Cases 1 and 2)",
        "",
    ]
    for case, title in (("case1", "Case 1, Theorem 1"), ("case2", "Case 2, Theorem 2")):
        rel = f"runs/{case}/figures"
        lines += [f"### {title}", "",
                  f"max |e| final {_fmt(m[case]['max_abs_error_final'])} rad, peak |τ| "
                  f"{_fmt(m[case]['peak_torque'])} N·m, final estimate {m[case]['final_estimate']:.3g}.",
                  "", f"![{title}]({rel}/tracking.png)", "", f"![estimate]({rel}/estimate.png)", "",
                  f"![observer]({rel}/observer.png)", "", f"![EᵀPE]({rel}/lyapunov.png)", ""]  # fmt: skip
    lines += [
        "## 4. Figures 5 and 6: Theorem 2 against the H∞ baseline",
        "",
        "The paper's ref 25 law is not printed: `hinf` (Chen, Lee & Feng 1994, β = 0.01, nominal "
        "model = load 1) stands in for it.",
        "",
        "| controller | max \\|e\\| final [rad] | RMS e [rad] | peak \\|τ\\| [N·m] | torque range [N·m] |",
        "|---|---|---|---|---|",
    ]
    for name in ("theorem2", "hinf"):
        s = m[f"compare_{name}"]
        lines.append(f"| {name} | {_fmt(s['max_abs_error_final'])} | {_fmt(s['rms_error'])} | "
                     f"{_fmt(s['peak_torque'])} | {_fmt(s['torque_range'])} |")  # fmt: skip
    lines += [""] + [f"![{p.stem}](figures/{p.name})" for p in comparison] + [""]
    lines += ["## 5. The paper's claims", "", "| claim | verdict | evidence |", "|---|---|---|"]
    lines += [f"| {c} | **{v}** | {e} |" for c, v, e in verdicts(m)]
    kv = m["case1_kv12-2"]
    lines += ["", f"Both kv readings run: kv = diag(12, 2) ends at {_fmt(kv['max_abs_error_final'])} rad "
              f"(diverged: {kv['diverged']}).", ""]  # fmt: skip
    errs = np.array([s["max_abs_error_final"] for s in seeds.values()])
    lines += [
        "## 6. Sensitivity",
        "",
        f"Over {len(seeds)} switching seeds (case 1): max |e| final median {_fmt(np.median(errs, 0))}, "
        f"min {_fmt(errs.min(0))}, max {_fmt(errs.max(0))} rad.",
        "",
        "| ε | median max \\|e\\| final [rad] | diverged |",
        "|---|---|---|",
    ]
    for e in (0.0025, 0.005, 0.01, 0.02):
        group = [v for (ee, _), v in eps.items() if ee == e]
        med = np.median([v["max_abs_error_final"] for v in group], axis=0)
        lines.append(f"| {e:g} | {_fmt(med)} | {sum(v['diverged'] for v in group)}/{len(group)} |")
    lines += [
        "",
        "## 7. Errata and the realizable law",
        "",
    ]
    docs = CONFIGS.parent / "docs"
    for name in ("errata.md", "control-law.md"):
        path = docs / name
        if path.is_file():  # a source checkout: include the text, one heading level down
            text = path.read_text(encoding="utf-8")
            lines += [re.sub(r"^(#+)", r"\1##", line) for line in text.splitlines()] + [""]
        else:
            lines += [f"See `docs/{name}` in robtrack's source.", ""]
    report = out / "REPORT.md"
    from robtrack.io import write_text

    write_text(report, "\n".join(lines))
    write_text(out / "measurements.json", json.dumps(m, indent=2, default=float) + "\n")
    return report
