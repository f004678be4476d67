"""`robtrack report --quick`: images, numbers and verdicts that follow the runs."""

from __future__ import annotations

import copy
import json
import math
import re
import struct

import pytest
from tests.test_cli import robtrack

from robtrack import report
from robtrack.report import questions, verdicts


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    proc = robtrack("report", "--quick", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", data[16:24])


def study_summaries(out, study):
    return [
        json.loads(p.read_text())
        for p in sorted((out / "studies" / study).glob("runs/*/summary.json"))
    ]


def test_every_image_exists_and_is_a_sensible_png(quick_report):
    text = (quick_report / "REPORT.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(images) >= 10
    for rel in images:
        width, height = png_size(quick_report / rel)
        assert 400 <= width <= 3000 and 200 <= height <= 3000


def test_numbers_and_horizons_match_the_runs(quick_report):
    text = (quick_report / "REPORT.md").read_text()
    for study in ("figures_case1", "figures_case2"):
        (summary,) = study_summaries(quick_report, study)
        errors = " / ".join(f"{v:.3g}" for v in summary["max_abs_error_final"])
        assert f"max |e| final {errors} rad" in text
    thm2 = next(s for s in study_summaries(quick_report, "figures_compare")
                if s["controller"] == "theorem2")  # fmt: skip
    assert " / ".join(f"{v:.3g}" for v in thm2["torque_range"]) in text
    assert "long_case1 6 s" in text and "Overrides: none" in text
    # every long run is in the long-horizon table with its end time
    for s in study_summaries(quick_report, "long_case1"):
        assert f"| {s['status']} | {s['t_end']:.4g} |" in text
    # the baselines' long runs are counted by their drift verdicts, not only by divergence
    from collections import Counter

    for name in ("adrc", "slotine_li"):
        ok = [s for s in study_summaries(quick_report, "long_baselines")
              if s["controller"] == name and s["status"] == "ok"]  # fmt: skip
        counts = Counter(s["drift_verdict"] for s in ok)
        expected = ", ".join(f"{v} {n}" for v, n in sorted(counts.items())) or "–"
        assert re.search(rf"\| {name} \| \d+ \| [^|]* \| {expected} \|", text), name


def test_rerun_reuses_the_runs(quick_report):
    """The studies' second pass (every sweep and tuning reopened; the figures and the text,
    which a rerun redraws, left out) rewrites no run."""

    paths = [next((quick_report / "studies" / study).glob("runs/*/summary.json"))
             for study in ("figures_case1", "long_case1", "tuned_case1")]  # fmt: skip
    before = [path.stat().st_mtime_ns for path in paths]
    report.run_studies(quick_report, report.QUICK, [], 1, False)
    assert [path.stat().st_mtime_ns for path in paths] == before


def test_overrides_are_recorded_with_the_horizons_they_made(tmp_path, monkeypatch):
    """Overrides reach every run of every study, and the header records them with the horizons
    the runs really had (two studies and no tuning: the whole quick report runs elsewhere)."""
    from robtrack import comparison, report

    everything = report.studies(report.QUICK)
    monkeypatch.setattr(report.declarations, "studies", lambda h: {k: everything[k] for k in
                                                      ("figures_case1", "long_case1")})  # fmt: skip
    monkeypatch.setattr(comparison, "TUNED_LAWS", ())
    overrides = ["simulation.t_final=1.5", "observer.eps=0.05"]
    m = report.run_studies(tmp_path, report.QUICK, overrides, 1, False)
    for study in ("figures_case1", "long_case1"):
        for run in m["studies"][study]:
            assert run["summary"]["t_end"] == pytest.approx(1.5) and run["eps"] == 0.05
    text = "\n".join(report.sections._header(m, quick=True))
    assert "Overrides: `simulation.t_final=1.5`, `observer.eps=0.05`" in text
    assert "long_case1 1.5 s" in text and "figures_case1 1.5 s" in text
    assert "--set simulation.t_final=1.5 --set observer.eps=0.05" in text


def test_verdicts_follow_the_runs_and_none_comes_from_a_diverged_run(quick_report):
    m = json.loads((quick_report / "measurements.json").read_text())
    observer_row = "no velocity measurement needed (observer vs true velocity)"
    convergence_row = "case1: tracking error converges to zero"
    torque_row = "torque range reduced versus the H∞ baseline (stand-in for ref 25)"
    assert dict((c, v) for c, v, _ in verdicts(m))[observer_row] == "shown"

    def diverge(study, variant=None, at=3.0):
        changed = copy.deepcopy(m)
        for run in changed["studies"][study]:
            if variant is None or run["variant"] == variant:
                run["summary"].update(diverged=True, status="diverged", divergence_time=at,
                                      divergence_reason="torque")  # fmt: skip
        return dict((c, v) for c, v, _ in verdicts(changed))

    # the observer runs diverge where true velocity does not: not shown
    assert diverge("long_case1", "observer")[observer_row] == "not shown"
    # both diverge: no verdict either way
    assert diverge("long_case1")[observer_row] == "undecided"
    # a diverged long run never yields "converges", even with a tiny final error
    tiny = copy.deepcopy(m)
    for run in tiny["studies"]["long_case1"]:
        run["summary"].update(max_abs_error_final=[1e-6, 1e-6], drift_verdict="settled")
    checked = [f"{h:g}" for h in m["horizons"]["checked"]]
    for run in tiny["studies"]["horizons_case1"]:
        run["summary"]["drift_verdict_at"] = dict.fromkeys(checked, "settled")
    assert dict((c, v) for c, v, _ in verdicts(tiny))[convergence_row] == "shown"
    # settled over the long study but drifting at a later checked horizon: not shown
    longer = copy.deepcopy(tiny)
    for run in longer["studies"]["horizons_case1"]:
        run["summary"]["drift_verdict_at"][checked[-1]] = "drifting"
    later = {c: (v, why) for c, v, why in verdicts(longer)}[convergence_row]
    assert later[0] == "not shown" and f"{checked[-1]} s: drifting" in later[1]
    # nor one the drift diagnostic does not call settled, however small its final error
    tiny["studies"]["long_case1"][0]["summary"].update(drift_verdict="drifting",
                                                       drift_growing=["estimate"],
                                                       drift_rate_estimate=1e-3)  # fmt: skip
    drifting = {c: (v, why) for c, v, why in verdicts(tiny)}[convergence_row]
    assert drifting[0] == "not shown" and "not settled by the drift diagnostic" in drifting[1]
    tiny["studies"]["long_case1"][0]["summary"].update(drift_verdict="settled")
    for run in tiny["studies"]["long_case1"]:
        run["summary"].update(diverged=True, divergence_time=5.0, divergence_reason="error")
    assert dict((c, v) for c, v, _ in verdicts(tiny))[convergence_row] == "not shown"
    assert diverge("compare", "hinf")[torque_row] == "undecided"


def test_the_torque_verdict_says_which_window_carries_it(quick_report):
    m = json.loads((quick_report / "measurements.json").read_text())
    torque_row = "torque range reduced versus the H∞ baseline (stand-in for ref 25)"
    for run in m["studies"]["compare"]:
        s = run["summary"]
        s["torque_range"] = [1.0, 1.0] if run["variant"] == "theorem2" else [2.0, 2.0]
        s["torque_range_after_transient"] = [1.0, 1.0]
    verdict, evidence = next((v, e) for c, v, e in verdicts(m) if c == torque_row)
    assert verdict == "partly" and "over the whole run only" in evidence


def test_the_long_horizon_has_its_figure_and_its_error_by_horizon(quick_report):
    import numpy as np

    text = (quick_report / "REPORT.md").read_text()
    m = json.loads((quick_report / "measurements.json").read_text())
    assert "figures/long_horizon.png" in text
    png_size(quick_report / "figures" / "long_horizon.png")
    horizon = m["t_final"]["divergence_eps"][0]
    assert f"| by {horizon:g} s |" in text  # the quick form reads at its own horizon
    # each cell is the median over the runs that reached the horizon of max ‖e‖ before it
    run = m["studies"]["divergence_eps"][0]
    curve = np.load(quick_report / run["dir"] / "curve.npy")
    assert curve.shape[1] == 2 and curve[-1, 0] <= horizon + 1e-9


def test_every_case_is_judged_at_every_checked_horizon(quick_report):
    m = json.loads((quick_report / "measurements.json").read_text())
    checked = [f"{h:g}" for h in m["horizons"]["checked"]]
    text = (quick_report / "REPORT.md").read_text()
    for case in (1, 2):
        runs = m["studies"][f"horizons_case{case}"]
        assert {r["variant"] for r in runs} == {"observer", "eps_0.001", "eps_0.0005",
                                                "true_velocity"}  # fmt: skip
        for run in runs:
            reached = run["summary"]["t_end"] == pytest.approx(max(m["horizons"]["checked"]))
            assert reached or run["summary"]["diverged"]
            assert list(run["summary"]["drift_verdict_at"]) == checked
        assert f"| case {case} | true velocity |" in text
    assert "### The drift verdict at " + ", ".join(checked) + " s" in text


def test_the_p_scale_map_solves_a_p_per_cap_and_honours_it(quick_report):
    import numpy as np

    from robtrack.report import MAP_P_CAPS

    m = json.loads((quick_report / "measurements.json").read_text())
    runs = m["studies"]["divergence_p_scale"]
    caps = sorted({r["grid"]["controller.lmi.max_eigenvalue"] for r in runs})
    assert caps == sorted(MAP_P_CAPS)
    largest = {
        r["grid"]["controller.lmi.max_eigenvalue"]: float(
            np.linalg.eigvalsh(np.array(r["summary"]["P"])).max()
        )
        for r in runs
    }
    for cap, value in largest.items():
        assert value <= cap * (1 + 1e-6), (cap, value)
    assert len(set(np.round(list(largest.values()), 6))) == len(caps)  # each cap its own P
    text = (quick_report / "REPORT.md").read_text()
    assert "### Time to divergence against the scale of P" in text


def test_the_divergence_map_covers_its_grid(quick_report):
    from robtrack.report import MAP_GRID

    text = (quick_report / "REPORT.md").read_text()
    m = json.loads((quick_report / "measurements.json").read_text())
    cells = {(r["grid"]["controller.gamma"], r["grid"]["control.period"])
             for r in m["studies"]["divergence_map"]}  # fmt: skip
    assert len(cells) == len(MAP_GRID["controller.gamma"]) * len(MAP_GRID["control.period"])
    assert "### Time to divergence against γ and the sample period" in text
    for gamma in MAP_GRID["controller.gamma"]:
        assert re.search(rf"^\| {gamma:g} \| .+ \| .+ \| .+ \|$", text, flags=re.M), gamma


def test_every_remedy_runs_to_the_divergence_horizon_ideal_and_sensed(quick_report):
    from collections import Counter

    from robtrack.report import REMEDIES, REMEDY_SWEEP, SENSED_REMEDIES
    from robtrack.report.declarations import _swept_remedies
    from robtrack.scenario import read_yaml

    text = (quick_report / "REPORT.md").read_text()
    m = json.loads((quick_report / "measurements.json").read_text())
    checked = [f"{h:g}" for h in m["horizons"]["checked"]]
    assert "### Remedies at ε = 0.005" in text
    swept = _swept_remedies()
    assert {**REMEDIES, **REMEDY_SWEEP} == swept  # every modification at three values
    for study, names in (("remedies", swept), ("remedies_sensed",
                                               {**REMEDIES, **SENSED_REMEDIES})):  # fmt: skip
        assert m["t_final"][study][0] == m["horizons"]["divergence"]
        for name in names:
            runs = [r["summary"] for r in m["studies"][study] if r["variant"] == name]
            diverged = sum(s["diverged"] for s in runs)
            counts = [Counter(s["drift_verdict_at"].get(h, "–") for s in runs) for h in checked]
            at = [", ".join(f"{v} {n}" for v, n in sorted(c.items())) for c in counts]
            assert re.search(rf"\| {re.escape(name)} \| {len(runs)} \| {diverged}[^|]* \| "
                             + re.escape(" | ".join(at)) + r" \|", text), (study, name)  # fmt: skip
        # each remedy really set its key, over the study's own sensor
        first = {r["variant"]: r for r in m["studies"][study]}
        for name, overrides in names.items():
            resolved = read_yaml(quick_report / first[name]["dir"] / "scenario.yaml")
            for key, value in overrides.items():
                section, field = key.split(".")
                assert resolved[section][field] == value, (name, key)
            if study == "remedies_sensed":
                assert resolved["sensing"]["counts_per_revolution"] == 4096
    # one line per study: which remedies settled at every horizon, at the longest only, never
    assert text.count("runs at every checked horizon: ") == 2
    assert text.count("diverged or not settled at ") == 2


def test_the_tuned_comparison_follows_its_studies(quick_report):
    """Section 10: every law tuned with the same budget, its tuned gains run on held-out seeds,
    the paired comparisons in a table, the fronts and the effort scatter drawn."""
    from robtrack.comparison import TUNED_LAWS, label, study_folder
    from robtrack.tuning import TRAINING_SEED_BASE

    text = (quick_report / "REPORT.md").read_text()
    m = json.loads((quick_report / "measurements.json").read_text())
    budgets = set()
    for law in TUNED_LAWS:
        for budget in m["horizons"]["tune_budgets"]:
            study = json.loads((study_folder(quick_report / "tuning", "ideal", law, budget, 0)
                                / "study.json").read_text())  # fmt: skip
            budgets.add(json.dumps(study["budget"], sort_keys=True))
            assert min(study["training_seeds"]) >= TRAINING_SEED_BASE
            name = label(law, budget)
            assert f"| {name} | {study['trials_feasible']} of {study['trials_complete']} |" in text
            assert (name in m["tuned_variants"]) == (study["best"] is not None)
    assert len(budgets) == 1  # the same budget for every law
    held_out = {r["seed"] for r in m["studies"]["tuned_case1"]}
    assert held_out and max(held_out) < TRAINING_SEED_BASE
    assert {r["variant"] for r in m["studies"]["tuned_case1"]} == set(m["tuned_variants"])
    assert "## 10. Every law tuned by the same procedure" in text
    assert "| law @ budget vs law, joint | medians [rad] |" in text
    for figure in ("tuned_fronts.png", "tuned_effort.png"):
        assert f"figures/{figure}" in text and (quick_report / "figures" / figure).is_file()
    # every law tuned again with the other sampler seeds, its gains on the same held-out seeds
    for seed in m["horizons"]["tune_sampler_seeds"][1:]:
        for law in TUNED_LAWS:
            for budget in m["horizons"]["tune_budgets"]:
                for condition in m["tuning_conditions"]:
                    folder = study_folder(quick_report / "tuning", condition, law, budget, seed)
                    study = json.loads((folder / "study.json").read_text())
                    assert study["sampler"]["seed"] == seed
                    assert study["budget"] == json.loads(next(iter(budgets)))
        replicate = m["studies"][f"tuned_case1_sampler_seed{seed}"]
        assert {r["seed"] for r in replicate} == held_out
        long_ = m["studies"][f"tuned_long_sampler_seed{seed}"]
        assert {r["seed"] for r in long_} == {r["seed"] for r in m["studies"]["tuned_long"]}
    # each condition tuned under its own horizons, its gains tested under it
    assert set(m["tuning_conditions"]) == {"ideal", "long"}  # sensing: the full report only
    for condition, horizons in (("ideal", m["horizons"]["tune_horizons"]),
                                ("long", m["horizons"]["tune_long_horizons"])):  # fmt: skip
        for study in m["tuning_conditions"][condition]["0"].values():
            assert study["fidelity"]["horizons"] == list(horizons)
            assert study["settings"]["no_drifting"] is False  # measured, not a constraint
        assert m["tuning_cost"][condition]["trials"] > 0
    assert max(m["horizons"]["tune_long_horizons"]) == m["t_final"]["tuned_long"][0]
    assert max(m["horizons"]["tune_horizons"]) == m["t_final"]["tuned_case1"][0]
    long_labels = {n for n, s in m["tuning_conditions"]["long"]["0"].items() if s["best"]}
    assert {r["variant"] for r in m["studies"]["tuned_long"]} == long_labels
    assert "budgets held out |" in text
    # the yardsticks: the hand family and 4× the trials, run on the same held-out seeds
    for name in ("family", "4x"):
        assert {r["seed"] for r in m["studies"][f"tuned_case1_{name}"]} == held_out
    for study in m["yardsticks"]["family"].values():
        assert study["hand_family"]["factors"][0] < 1.0 < study["hand_family"]["factors"][-1]
    for name, study in m["yardsticks"]["4x"].items():
        assert study["settings"]["trials"] == 4 * m["tuning"][name]["settings"]["trials"]
        assert study["settings"]["polish"] == 4 * m["tuning"][name]["settings"]["polish"]
    # each study ends with compass search, and its table says how far that went
    per_parameter = m["horizons"]["tune_polish_per_parameter"]
    for study in m["tuning"].values():
        assert study["settings"]["polish"] == per_parameter * len(study["search_space"])
        if study["polish"] and study["polish"]["started"]:
            assert f"compass search: {study['polish']['rounds']} round" in text
    assert "### Is the protocol's budget enough?" in text
    assert "### Does a tuned verdict survive another tuning run?" in text
    assert f"The same over {m['t_final']['tuned_long'][0]:g} s" in text
    # the paper's claims apart from robtrack's own questions
    claims = {c for c, _, _ in verdicts(m)}
    asked = {c for c, _, _ in questions(m)}
    assert not claims & asked and any("equal tuning effort" in c for c in asked)
    assert not any("baselines" in c for c in claims)


@pytest.mark.slow
def test_the_report_finds_its_scenarios_in_an_installed_wheel(tmp_path):
    import shutil
    import subprocess
    import sys
    import zipfile

    from tests.conftest import ROOT

    # build from a copy: setuptools writes build/ and egg-info beside the sources
    source = tmp_path / "source"
    skip = shutil.ignore_patterns("*.egg-info", "__pycache__")
    shutil.copytree(ROOT / "src", source / "src", ignore=skip)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(source), "-w", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    (wheel,) = tmp_path.glob("robtrack-*.whl")
    zipfile.ZipFile(wheel).extractall(tmp_path / "site")
    site = str(tmp_path / "site")
    code = (
        "from robtrack.report import CONFIGS, studies, QUICK; "
        "from robtrack.scenario import load_scenario; "
        f"assert str(CONFIGS).startswith({site!r}), CONFIGS; "
        "[load_scenario(CONFIGS / s['base']) for s in studies(QUICK).values()]; "
        "print('ok')"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, env={"PYTHONPATH": str(tmp_path / "site")})  # fmt: skip
    assert proc.stdout.strip() == "ok", proc.stderr


def _tuned_runs(errors: dict[str, float]) -> list[dict]:
    """Held-out runs of 12 seeds: each variant's final-window RMS e per joint near ``errors``."""
    return [{"variant": variant, "seed": seed,
             "summary": {"diverged": False, "peak_torque": [100.0, 50.0],
                         "torque_variation_rate": [100.0, 50.0],
                         "rms_error_final": [error * (1 + 0.01 * seed), error * (1 + 0.02 * seed)]}}
            for variant, error in errors.items() for seed in range(12)]  # fmt: skip


@pytest.mark.parametrize(("second", "expected"), [(0.5, "shown"), (0.01, "undecided")])
def test_a_tuned_verdict_that_changes_with_the_sampler_seed_is_undecided(second, expected):
    """Theorem 1 is clearly smaller than ADRC with the tuning of sampler seed 0; with seed 1's
    tuning it is again (shown) or clearly larger: then the verdict depends on the tuning run."""
    from robtrack.report.verdicts import _tuned_verdicts

    m = {"horizons": {"tune_sampler_seeds": [0, 1], "tune_budgets": [300.0]},
         "t_final": {"tuned_case1": [20.0]}, "tuning_replicates": {"1": {}},
         "tuned_variants": {"theorem1@300": {}, "adrc@300": {}},
         "studies": {"tuned_case1": _tuned_runs({"theorem1@300": 0.01, "adrc@300": 0.1}),
                     "tuned_case1_sampler_seed1": _tuned_runs({"theorem1@300": 0.05,
                                                               "adrc@300": second})}}  # fmt: skip
    (claim, status, evidence), _ = _tuned_verdicts(m)
    assert claim.startswith("theorem1 at equal tuning effort") and status == expected
    assert (
        "tuned again with sampler seed 1: " + ("shown" if second > 0.05 else "not shown")
        in evidence
    )
    assert ("depends on the tuning run" in evidence) == (expected == "undecided")


def test_not_shown_needs_a_law_better_over_the_tuning_runs():
    """Theorem 1 is larger than ADRC with one tuning run and than H∞ with the other: every
    tuning run finds some law better, but over the tuning runs none is decidedly so, and the
    verdict is undecided, not "not shown"."""
    from robtrack.report.verdicts import _tuned_verdicts

    m = {"horizons": {"tune_sampler_seeds": [0, 1], "tune_budgets": [300.0]},
         "t_final": {"tuned_case1": [20.0]}, "tuning_replicates": {"1": {}},
         "tuned_variants": {"theorem1@300": {}, "adrc@300": {}, "hinf@300": {}},
         "studies": {"tuned_case1": _tuned_runs({"theorem1@300": 0.05, "adrc@300": 0.01,
                                                 "hinf@300": 0.5}),
                     "tuned_case1_sampler_seed1": _tuned_runs({"theorem1@300": 0.05,
                                                               "adrc@300": 0.5,
                                                               "hinf@300": 0.01})}}  # fmt: skip
    (_, status, evidence), _ = _tuned_verdicts(m)
    assert "tuned again with sampler seed 1: not shown (larger than hinf@300" in evidence
    assert status == "undecided" and "no law is larger than it over the tuning runs" in evidence
    # both tuning runs of ADRC better: larger over the tuning runs too, so not shown
    m["studies"]["tuned_case1_sampler_seed1"] = _tuned_runs({"theorem1@300": 0.05,
                                                             "adrc@300": 0.005,
                                                             "hinf@300": 0.5})  # fmt: skip
    (_, status, evidence), _ = _tuned_verdicts(m)
    assert status == "not shown" and "larger in 2" in evidence


def test_the_quick_reports_prose_has_no_nan_none_or_bad_plurals(quick_report):
    import re

    text = (quick_report / "REPORT.md").read_text()
    # issue 43: no bare verdict a full report may refute; every one is marked quick
    assert not re.search(r"\| \*\*(shown|not shown|undecided)\*\* \|", text)
    assert "| quick, not a verdict: " in text
    assert not re.search(r"\bnan\b", text), "a NaN leaked into the report's prose"
    assert "ε = none" not in text and not re.search(r"\b1 seeds\b", text)
    assert "sampler seeds 1 " not in text


def test_the_answer_is_on_the_first_screen_and_phi_star_stands_beside_the_divergences(
    quick_report,
):
    """Issue 43: every verdict of §6 in a short table before §1, with the quick banner on it;
    issue 42: φ* per ε of the time-to-divergence study, from the bisection the measurements
    record, beside the estimate at divergence."""
    text = (quick_report / "REPORT.md").read_text()
    m = json.loads((quick_report / "measurements.json").read_text())
    head = text.split("## 1. ", 1)[0]
    assert "## In short" in head and "Quick mode: every verdict below" in head
    # and the figure that says it: the drift verdict of every long-horizon setting per horizon
    assert "![the drift verdict at each horizon](figures/verdict_strip.png)" in head
    assert (quick_report / "figures" / "verdict_strip.png").is_file()
    for claim, verdict, _ in [*verdicts(m), *questions(m)]:
        assert f"| {claim} | quick, not a verdict: {verdict} |" in head
    assert set(m["thresholds"]) == {f"{eps:g}" for eps in report.DIVERGENCE_EPS}
    for eps, bracket in m["thresholds"].items():
        assert bracket["low"] < bracket["high"] <= bracket["low"] * (1 + bracket["tolerance"])
        assert f"| {eps} | {bracket['low']:.4g}–{bracket['high']:.4g} | {bracket['runs']} |" in text
    # the threshold falls as ε grows (the φ* ≈ 0.08–0.09 / ε at longer horizons)
    middles = [math.sqrt(b["low"] * b["high"]) for b in m["thresholds"].values()]
    assert middles == sorted(middles, reverse=True)
    # φ* against the scale of P: the quick report brackets one cap, beside its row
    ((cap, bracket),) = m["thresholds_p_scale"].items()
    assert float(cap) in report.MAP_P_CAPS and bracket["low"] < bracket["high"]
    row = next(line for line in text.splitlines() if line.startswith(f"| {cap} | "))
    assert row.endswith(f"| {bracket['low']:.4g}–{bracket['high']:.4g} |")


def test_a_tuned_law_that_breaks_a_budget_on_held_out_runs_is_not_ranked():
    """Issue 39: every budget is checked again on the held-out runs, by the statistics the
    tuning held it to; a law that breaks one is "infeasible at this budget", left out of the
    Holm family, and a paper law that does is "not shown"."""
    from robtrack.comparison import broken_budgets, paired_comparisons, unranked_pairs
    from robtrack.report.verdicts import _tuned_verdicts

    runs = _tuned_runs({"theorem1@300": 0.01, "adrc@300": 0.1, "hinf@300": 0.2})
    for run in runs:
        if run["variant"] == "adrc@300":
            run["summary"]["peak_torque"] = [406.0, 50.0]  # over the 300 N·m budget
    pairs = {c.label.split(", joint ")[0] for c in paired_comparisons(runs)}
    assert pairs == {"theorem1@300 vs hinf"}
    ((pair, why),) = unranked_pairs(runs)
    assert pair == "theorem1@300 vs adrc" and "peak 406 > 300 N·m" in why
    assert broken_budgets([{"diverged": True}, runs[0]["summary"]], 300.0) == ["1 of 2 diverged"]
    variation = [{**runs[0]["summary"], "torque_variation_rate": [900.0, 1.0]}] * 3
    assert broken_budgets(variation, 300.0) == ["variation 900 > 500 N·m/s"]
    # the paper law breaking its budget: not shown, with the number
    for run in runs:
        if run["variant"] == "theorem1@300":
            run["summary"]["torque_variation_rate"] = [575.0, 1.0]
    m = {"horizons": {"tune_sampler_seeds": [0], "tune_budgets": [300.0]},
         "t_final": {"tuned_case1": [20.0]}, "studies": {"tuned_case1": runs},
         "tuned_variants": {"theorem1@300": {}, "adrc@300": {}, "hinf@300": {}}}  # fmt: skip
    (_, status, evidence), _ = _tuned_verdicts(m)
    assert status == "not shown" and "variation 575 > 500 N·m/s" in evidence


def test_the_projection_rule_is_predicted_from_phi_star_before_its_runs(quick_report):
    """Issue 42: per setting the report runs nowhere else, the bounds come from φ*'s bracket
    and the margin (below: predicted to settle, above: to diverge), the runs use seeds no other
    study does, and the table counts a hit only where the run did what was predicted."""
    from robtrack.report.declarations import PROJECTION_MARGIN, PROSPECTIVE, PROSPECTIVE_SEEDS
    from robtrack.report.verdicts import prospective_outcomes

    m = json.loads((quick_report / "measurements.json").read_text())
    assert set(m["prospective"]) == set(PROSPECTIVE)
    for entry in m["prospective"].values():
        bracket, bounds = entry["bracket"], entry["bounds"]
        assert bounds["below"] == pytest.approx(bracket["low"] * (1 - PROJECTION_MARGIN))
        assert bounds["above"] == pytest.approx(bracket["high"] * (1 + PROJECTION_MARGIN))
    runs = m["studies"]["prospective"]
    assert {r["seed"] for r in runs} <= set(PROSPECTIVE_SEEDS)
    others = {r["seed"] for name, study in m["studies"].items() if name != "prospective"
              for r in study}  # fmt: skip
    assert not others & set(PROSPECTIVE_SEEDS)
    for row in prospective_outcomes(m):
        for run, summary in zip(row["runs"], [r["summary"] for r in runs
                                              if r["variant"] == f"{row['setting']}@{row['side']}"],
                                strict=True):  # fmt: skip
            settled = not summary["diverged"] and summary["drift_verdict"] == "settled"
            assert run["hit"] == (settled if row["side"] == "below" else summary["diverged"])
    text = (quick_report / "REPORT.md").read_text()
    assert "#### The projection rule, tested prospectively" in text
