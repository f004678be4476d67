"""Batch evaluation (robtrack.evaluation): many runs in one compiled call, their summaries
computed in C, against the per-run path (the trace, then robtrack.metrics.summarize)."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
import yaml

from conftest import CONFIGS

#: the shipped run configs (the sweeps and compare files are not runs)
RUN_CONFIGS = sorted(p.name for p in CONFIGS.glob("*.yaml")
                     if "base" not in yaml.safe_load(p.read_text()))  # fmt: skip


def scenarios(config: str, *overrides: tuple[str, object], seeds=(0, 1)) -> list:
    from robtrack.sweep import build_run_scenario

    tree = yaml.safe_load((CONFIGS / config).read_text())
    return [build_run_scenario(tree, (*overrides, ("switching.seed", seed)), "run", config)
            for seed in seeds]  # fmt: skip


def comparable(summary: dict) -> str:
    """summary.json's text without what differs between two runs of the same scenario: when
    and where it ran, and how long its kernel took."""
    from robtrack.io import json_text

    found = json.loads(json_text(summary))
    found.pop("wall_time_s")
    for key in ("created", "host", "git_commit", "git_dirty"):
        found["provenance"].pop(key, None)
    return json.dumps(found, sort_keys=False)


def per_run(runs: list) -> list[dict]:
    from robtrack.experiment import simulate_summarized

    return [simulate_summarized(s, scenario_yaml=False)[1] for s in runs]


def assert_same(batch: list[dict], expected: list[dict]) -> None:
    assert len(batch) == len(expected)
    for got, want in zip(batch, expected, strict=True):
        assert comparable(got) == comparable(want)


@pytest.mark.parametrize("config", RUN_CONFIGS)
def test_batch_summaries_equal_the_per_run_ones_bit_for_bit_on_every_shipped_config(config):
    from robtrack.evaluation import summarize_runs

    runs = scenarios(config, ("simulation.t_final", 1.5))
    batch = summarize_runs(runs)
    assert_same(batch, per_run(runs))
    assert all(s["provenance"]["kernel_backend"] == "c" for s in batch)


# fmt: off
CASES = {
    # 30 s: drift verdicts with their horizon checks, and at three shorter horizons
    "drift": (("simulation.t_final", 30.0), ("output.drift_horizons", [10.0, 20.0, 29.0])),
    # a divergence: its reason, time and detail, and the verdicts past it
    "diverged": (("simulation.t_final", 8.0), ("simulation.estimate_bound", 1.2),
                 ("output.drift_horizons", [0.5, 7.0])),
    "sensed": (("simulation.t_final", 4.0), ("sensing.counts_per_revolution", 4096),
               ("sensing.noise_std", 1e-4)),
    "sampled": (("simulation.t_final", 4.0), ("sensing.counts_per_revolution", 4096),
                ("control.period", 0.001)),
    "vector_estimate": (("simulation.t_final", 4.0), ("controller.type", "slotine_li")),
    "no_estimate": (("simulation.t_final", 4.0), ("controller.type", "pd")),
}
# fmt: on


@pytest.mark.parametrize("case", sorted(CASES))
def test_batch_summaries_equal_the_per_run_ones_for_drift_divergence_sensing_and_laws(case):
    from robtrack.evaluation import summarize_runs

    runs = scenarios("case1.yaml", *CASES[case], seeds=(3, 4))
    batch = summarize_runs(runs)
    assert_same(batch, per_run(runs))
    if case == "diverged":
        assert all(s["diverged"] and s["divergence_reason"] == "estimate" for s in batch)
        assert all(s["drift_verdict_at"]["7"] == "diverged" for s in batch)
    if case == "drift":
        assert {s["drift_verdict"] for s in batch} <= {"settled", "drifting", "borderline"}
        assert all(len(s["drift_verdict_at"]) == 3 for s in batch)


def test_one_call_keeps_the_order_of_mixed_variants():
    """Runs of two variants interleaved come back in their order, each equal to its own run."""
    from robtrack.evaluation import summarize_runs

    mixed = [*scenarios("case1.yaml", ("simulation.t_final", 2.0), seeds=(5,)),
             *scenarios("case2.yaml", ("simulation.t_final", 2.0), seeds=(5,)),
             *scenarios("case1.yaml", ("simulation.t_final", 2.5),
                        ("output.drift_horizons", [0.1 * (k + 1) for k in range(16)]),
                        seeds=(6,)),
             *scenarios("case1.yaml", ("simulation.t_final", 2.0), seeds=(7,))]  # fmt: skip
    batch = summarize_runs(mixed)
    assert_same(batch, per_run(mixed))
    assert [s["controller"] for s in batch] == ["theorem1", "theorem2", "theorem1", "theorem1"]
    assert len(batch[2]["drift_verdict_at"]) == 16


def test_the_curve_is_the_traces_error_norm_and_the_kernel_is_not_changed_by_recording_it():
    from robtrack.evaluation import curve_stride, error_curve, evaluate_runs
    from robtrack.simulation import simulate

    runs = scenarios("case1.yaml", ("simulation.t_final", 3.0), seeds=(8,))
    (found,) = evaluate_runs(runs, curve_dt=0.01)
    trace = simulate(runs[0], scenario_yaml=False).trace
    expected = error_curve(trace.time, trace.e, curve_stride(runs[0], 0.01))
    np.testing.assert_array_equal(found.curve, expected)
    assert found.curve.shape == (301, 2)


def test_the_rows_columns_tile_the_row():
    from robtrack.compiled.summary_layout import columns, defines, width

    for n in (1, 2, 7):
        spans = sorted((s.start, s.stop) for s in columns(n).values())
        assert spans[0][0] == 0 and spans[-1][1] == width(n)
        assert all(a[1] == b[0] for a, b in itertools.pairwise(spans))
        assert defines(n)["R_WIDTH"] == width(n)


def test_execute_batch_gives_a_bad_run_its_error_and_the_others_their_summaries(tmp_path):
    from robtrack.batch import RunTask, execute_batch

    tree = yaml.safe_load((CONFIGS / "case1.yaml").read_text())
    tree["simulation"]["t_final"] = 1.0

    def task(run_id, applied, run_dir=None):
        return RunTask(run_id, tree, applied, f"s/{run_id}", "sweep.yaml", "h" + run_id,
                       run_dir, False)  # fmt: skip

    rows = execute_batch([
        task("a", (("switching.seed", 1),)),
        task("b", (("observer.eps", -1.0),)),
        task("c", (("switching.seed", 2),), str(tmp_path / "c")),
    ])  # fmt: skip
    assert [r["status"] for r in rows] == ["ok", "error", "ok"]
    assert rows[1]["error"].startswith("sweep.yaml") and "observer.eps" in rows[1]["error"]
    assert rows[0]["summary"]["run_id"] == "a" and rows[0]["summary"]["scenario_sha256"] is None
    folder = tmp_path / "c"
    written = json.loads((folder / "summary.json").read_text())
    import hashlib

    assert written["scenario_sha256"] == hashlib.sha256(
        (folder / "scenario.yaml").read_bytes()).hexdigest()  # fmt: skip
    assert np.load(folder / "curve.npy").shape == (101, 2)
    assert written == rows[2]["summary"]


def test_a_batchs_runs_of_one_cell_share_its_validation_and_give_their_own_runs(tmp_path):
    """Tasks that differ only in their seed reuse the first one's scenario and system with
    their own switching and noise: each summary equals that run's own, built from scratch."""
    from robtrack.batch import RunTask, execute_batch
    from robtrack.sweep import build_run_scenario

    tree = yaml.safe_load((CONFIGS / "case1.yaml").read_text())
    applied = (("simulation.t_final", 2.0), ("sensing.counts_per_revolution", 4096),
               ("sensing.noise_std", 1e-4))  # fmt: skip
    tasks = [RunTask(f"r{seed}", tree, (*applied, ("switching.seed", seed)), f"s/r{seed}",
                     "sweep.yaml", "h", None, False) for seed in (3, 11, 12)]  # fmt: skip
    rows = execute_batch(tasks)
    alone = per_run([build_run_scenario(tree, task.applied, task.name, task.where)
                     for task in tasks])  # fmt: skip
    for row, want in zip(rows, alone, strict=True):
        assert row["status"] == "ok"
        got = {k: v for k, v in row["summary"].items() if k not in ("run_id", "scenario_hash")}
        assert comparable(got) == comparable(want)
    assert len({row["summary"]["switches"] for row in rows}) > 1  # the seeds differ


def test_tune_and_a_sweep_without_traces_run_by_batch_evaluation(tmp_path, monkeypatch):
    """The default paths: every trial of a study and every run of a --no-traces sweep are
    summarised by one compiled call per batch, never through a run's trace."""
    from robtrack import evaluation, experiment
    from robtrack.batch import run_sweep
    from robtrack.sweep import load_sweep
    from robtrack.tuning import TuneSettings, tune

    calls = []
    real = evaluation.evaluate_runs

    def counted(scenarios, *args, **kwargs):
        calls.append(len(scenarios))
        return real(scenarios, *args, **kwargs)

    def refused(*args, **kwargs):
        raise AssertionError("a run was summarised from its trace")

    monkeypatch.setattr(evaluation, "evaluate_runs", counted)
    monkeypatch.setattr(experiment, "summarize", refused)  # the per-run path's summary
    settings = TuneSettings(law="pd", trials=2, seeds=2, sampler_seed=1)
    tune(CONFIGS / "case1.yaml", settings, tmp_path / "t", ["simulation.t_final=0.5"],
         progress=False)  # fmt: skip
    assert sum(calls) >= 4
    calls.clear()
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(yaml.safe_dump({"name": "s", "base": str(CONFIGS / "case1.yaml"),
                                          "seeds": 3,
                                          "overrides": {"simulation.t_final": 0.5}}))  # fmt: skip
    sweep, runs = load_sweep(sweep_file)
    outcome = run_sweep(sweep, runs, tmp_path / "out", workers=1, progress=False,
                        figures=False, keep_traces=False)  # fmt: skip
    assert [row["status"] for row in outcome.rows] == ["ok"] * 3 and sum(calls) == 3
