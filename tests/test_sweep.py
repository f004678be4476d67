"""`robtrack compare`: sweep expansion, parallel execution, resume, failures, Dask."""

from __future__ import annotations

import re

import pytest
import yaml
from tests.conftest import CONFIGS, in_a_process_of_its_own
from tests.test_cli import robtrack

from robtrack.batch import run_sweep
from robtrack.experiment import run_summary
from robtrack.rows import read_csv
from robtrack.simulation import simulate
from robtrack.sweep import load_sweep

SHORT = {"simulation.t_final": 0.5, "output.plots": False}


def write_sweep(tmp_path, **content) -> str:
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "t", "base": str(CONFIGS / "case1.yaml"), **content}))
    return path


def without_wall_time(rows):
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows]


def test_grid_times_seeds_expands_and_matches_single_runs(tmp_path):
    path = write_sweep(
        tmp_path,
        overrides=SHORT,
        seeds=3,
        grid={"observer.eps": [0.005, 0.01], "controller.gamma": [0.7, 1.5]},
    )
    sweep, runs = load_sweep(path)
    assert len(runs) == 12 and len({r.run_id for r in runs}) == 12
    outcome = run_sweep(sweep, runs, tmp_path / "out", workers=1, progress=False, figures=False)
    assert outcome.executed == 12
    rows = read_csv(tmp_path / "out" / "summary.csv")
    assert len(rows) == 12
    for run, row in zip(runs, rows, strict=True):
        assert row["run_id"] == run.run_id and row["seed"] == str(run.seed)
        resolved = yaml.safe_load(
            (tmp_path / "out" / "runs" / run.run_id / "scenario.yaml").read_text()
        )
        assert resolved["observer"]["eps"] == run.grid_values["observer.eps"]
        assert resolved["controller"]["gamma"] == run.grid_values["controller.gamma"]
        assert resolved["switching"]["seed"] == run.seed
        assert resolved["simulation"]["t_final"] == 0.5
    # a single run of the same scenario gives the same numbers, to the last digit
    for index in (0, 7, 11):
        single = run_summary(simulate(runs[index].scenario), runs[index].scenario)
        row = rows[index]
        assert row["max_abs_error_final_1"] == repr(float(single["max_abs_error_final"][0]))
        assert row["peak_torque_2"] == repr(float(single["peak_torque"][1]))
        assert row["final_estimate"] == repr(single["final_estimate"])
    stats = read_csv(tmp_path / "out" / "summary_stats.csv")
    assert {r["runs"] for r in stats} == {"3"}
    assert len({(r["observer.eps"], r["controller.gamma"]) for r in stats}) == 4


def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    path = write_sweep(
        tmp_path,
        overrides=SHORT,
        seeds=4,
        variants={"thm1": {}, "thm2": {"controller.type": "theorem2"}},
    )
    sweep, runs = load_sweep(path)
    first = run_sweep(
        sweep, runs, tmp_path / "a", workers=1, stop_after=3, progress=False, figures=False
    )
    assert first.interrupted and first.executed == 3
    assert not (tmp_path / "a" / "summary.csv").exists()
    second = run_sweep(
        sweep, runs, tmp_path / "a", workers=1, resume=True, progress=False, figures=False
    )
    assert (second.executed, second.reused) == (5, 3)
    again = run_sweep(
        sweep, runs, tmp_path / "a", workers=1, resume=True, progress=False, figures=False
    )
    assert (again.executed, again.reused) == (0, 8)
    whole = run_sweep(sweep, runs, tmp_path / "b", workers=2, progress=False, figures=False)
    assert whole.executed == 8
    assert without_wall_time(read_csv(tmp_path / "a" / "summary.csv")) == without_wall_time(
        read_csv(tmp_path / "b" / "summary.csv")
    )


def test_a_diverging_variant_is_recorded_and_the_others_go_on(tmp_path):
    path = write_sweep(
        tmp_path,
        overrides={**SHORT, "simulation.t_final": 3.0},
        seeds=2,
        variants={
            "ok": {},
            "unstable": {
                "controller.type": "pd",
                "controller.kv": [-30, -30],
                "simulation.position_bound": 5,  # the error bound (π rad) comes first
            },
        },
    )
    proc = robtrack("compare", path, "--out", tmp_path / "out", "--workers", "1")
    assert proc.returncode == 3, proc.stderr
    assert proc.stdout.strip().splitlines()[-1].endswith("ok 2, diverged 2, failed 0")
    # not a terminal: plain progress lines, no carriage-return frames
    assert "\r" not in proc.stderr and "robtrack: done 4/4" in proc.stderr
    rows = read_csv(tmp_path / "out" / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok", "diverged", "diverged"]
    assert [r["divergence_reason"] for r in rows] == ["", "", "error", "error"]
    assert float(rows[2]["t_end"]) < 3.0 and rows[2]["divergence_time"] == rows[2]["t_end"]
    assert (tmp_path / "out" / "figures" / "boxplots.png").is_file()
    assert (tmp_path / "out" / "figures" / "envelope_ok.png").is_file()
    assert not (tmp_path / "out" / "figures" / "envelope_unstable.png").exists()
    table = (tmp_path / "out" / "table.md").read_text()
    # counts per row; the diverged runs are listed, not averaged: their row has no medians
    assert "| ok | 2 | 0 | 0 |" in table
    assert re.search(r"\| unstable \| 0 \| 2 \(at [0-9.]+ s, median\) \| 0 \| – \|", table)
    assert f"{rows[2]['run_id']}: diverged at t = " in table
    stats = read_csv(tmp_path / "out" / "summary_stats.csv")
    assert {r["variant"] for r in stats} == {"ok"}
    # declared expected: exit 0 (resumed, nothing re-runs)
    again = robtrack("compare", path, "--out", tmp_path / "out", "--workers", "1", "--resume",
                     "--expect-divergence")  # fmt: skip
    assert again.returncode == 0 and "executed 0, reused 4" in again.stdout


def test_tables_stats_and_figures_are_per_grid_cell(tmp_path):
    path = write_sweep(
        tmp_path, overrides=SHORT, seeds=2, grid={"observer.eps": [0.005, 0.01]},
        variants={"thm1": {}, "thm2": {"controller.type": "theorem2"}},
    )  # fmt: skip
    proc = robtrack("compare", path, "--out", tmp_path / "out", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    table = (tmp_path / "out" / "table.md").read_text()
    assert "| variant | observer.eps | ok | diverged | failed | drift of the ok runs |" in table
    for variant in ("thm1", "thm2"):
        for eps in ("0.005", "0.01"):
            assert f"| {variant} | {eps} | 2 | 0 | 0 |" in table
    figures = {p.name for p in (tmp_path / "out" / "figures").iterdir()}
    assert {"envelope_thm1__0.005.png", "envelope_thm2__0.01.png", "boxplots.png"} <= figures


def test_resume_reexecutes_after_a_code_change(tmp_path, monkeypatch):
    from robtrack import provenance

    path = write_sweep(tmp_path, overrides=SHORT, seeds=2)
    sweep, runs = load_sweep(path)
    run_sweep(sweep, runs, tmp_path / "out", workers=1, progress=False, figures=False)
    monkeypatch.setattr(provenance, "code_hash", lambda: "0123456789abcdef")
    sweep, runs = load_sweep(path)
    again = run_sweep(
        sweep, runs, tmp_path / "out", workers=1, resume=True, progress=False, figures=False
    )
    assert (again.executed, again.reused) == (2, 0)


@in_a_process_of_its_own
def test_dask_gives_the_same_summary(tmp_path):
    path = write_sweep(tmp_path, overrides=SHORT, seeds=2, grid={"observer.eps": [0.005, 0.01]})
    sweep, runs = load_sweep(path)
    local = run_sweep(sweep, runs, tmp_path / "local", workers=1, progress=False, figures=False)
    dask = run_sweep(
        sweep, runs, tmp_path / "dask", workers=1, executor="dask", progress=False, figures=False
    )
    assert local.executed == dask.executed == 4
    assert without_wall_time(read_csv(tmp_path / "local" / "summary.csv")) == without_wall_time(
        read_csv(tmp_path / "dask" / "summary.csv")
    )


def test_bad_sweep_files_exit_2(tmp_path):
    path = write_sweep(tmp_path, seeds=2, grid={"controller.gamm": [1, 2]})
    proc = robtrack("compare", path, "--out", tmp_path / "out")
    assert proc.returncode == 2 and "controller.gamm" in proc.stderr
    path.write_text(yaml.safe_dump({"base": "nope.yaml", "seeds": 2}))
    proc = robtrack("compare", path)
    assert proc.returncode == 2 and "not found" in proc.stderr
    path.write_text(yaml.safe_dump({"base": str(CONFIGS / "case1.yaml"), "sedes": 2}))
    proc = robtrack("compare", path)
    assert proc.returncode == 2 and "sedes" in proc.stderr


def test_a_killed_sweep_resumes_where_it_stopped(tmp_path):
    import re
    import subprocess
    import sys
    import time

    path = write_sweep(
        tmp_path, overrides={"simulation.t_final": 10.0, "output.plots": False}, seeds=24
    )
    out = tmp_path / "killed"
    command = [
        sys.executable,
        "-m",
        "robtrack",
        "compare",
        str(path),
        "--out",
        str(out),
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while time.time() < deadline and len(list(out.glob("runs/*/summary.json"))) < 3:
        time.sleep(0.01)
    proc.kill()
    proc.wait()
    finished = len(list(out.glob("runs/*/summary.json")))
    assert 3 <= finished < 24, finished
    assert not (out / "summary.csv").exists()
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    executed, reused = map(int, re.search(r"executed (\d+), reused (\d+)", resumed.stdout).groups())
    assert (executed, reused) == (24 - finished, finished)
    sweep, runs = load_sweep(path)
    run_sweep(sweep, runs, tmp_path / "whole", workers=1, progress=False, figures=False)
    assert without_wall_time(read_csv(out / "summary.csv")) == without_wall_time(
        read_csv(tmp_path / "whole" / "summary.csv")
    )


def test_progress_estimates_time_left_from_the_rate_after_the_first_batch(monkeypatch):
    import math
    import types

    from robtrack import batch

    now = [100.0]
    monkeypatch.setattr(batch, "time", types.SimpleNamespace(perf_counter=lambda: now[0]))
    bar = batch.Progress(10, enabled=False)
    bar.update([{"status": "ok"}] * 2)  # the first batch, at t = 100 s, carries the start-up
    assert math.isnan(bar.time_left())  # no rate before a second batch
    now[0] = 101.0
    bar.update([{"status": "ok"}] * 2)  # two more runs 1 s later: 2 runs/s
    assert bar.time_left() == 3.0  # 6 runs left at 2 runs/s


def test_a_divergence_at_t_zero_keeps_its_time_in_summary_csv(tmp_path):
    from robtrack.rows import summary_row

    path = write_sweep(tmp_path, overrides=SHORT, seeds=1)
    _, runs = load_sweep(path)
    summary = {"status": "diverged", "divergence_reason": "torque", "divergence_time": 0.0}
    row = summary_row(runs[0], {"status": "diverged", "error": "", "summary": summary})
    assert row["divergence_time"] == 0.0 and row["divergence_reason"] == "torque"


def test_sweep_figures_take_the_runs_figure_format(tmp_path):
    path = write_sweep(tmp_path, overrides=SHORT, seeds=2)
    out = tmp_path / "out"
    proc = robtrack("compare", path, "--out", out, "--workers", "1", "--set",
                    "output.figure_format=svg")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    figures = {p.suffix for p in (out / "figures").iterdir()}
    assert figures == {".svg"}, figures


def test_dir_shows_the_public_api():
    import robtrack

    listed = dir(robtrack)
    assert set(robtrack.__all__) <= set(listed)
    assert "importlib" not in listed and "Any" not in listed
    for name in robtrack.__all__:
        assert getattr(robtrack, name) is not None


@pytest.mark.parametrize(("runs", "workers"), [(0, 2), (1, 1), (7, 2), (100, 3), (1001, 2)])
def test_batches_partition_the_runs_in_order_and_end_small(runs, workers):
    from robtrack.batch import _batches

    batches = _batches(list(range(runs)), workers)
    assert [task for batch in batches for task in batch] == list(range(runs))
    if runs >= 100:  # the last batches are a quarter of the others
        assert len(batches[-1]) * 4 <= len(batches[0])


@pytest.mark.parametrize("config", sorted(p.name for p in CONFIGS.glob("*.yaml")
                                          if p.name != "compare_case2.yaml"))  # fmt: skip
def test_a_resolved_scenario_renders_entry_by_entry_as_one_whole_dump(config):
    """Scenario.to_yaml keeps each top-level entry's text (a sweep's runs share most): the
    text must be the one dump of the whole mapping, for every shipped config and a run of it."""
    from robtrack import load_scenario
    from robtrack.yaml_files import dump_yaml

    for overrides in ([], ["switching.seed=7", 'name="a: b #c é"', "simulation.t_final=1.5"]):
        scenario = load_scenario(CONFIGS / config, overrides)
        whole = dump_yaml(scenario.model_dump(mode="json"), sort_keys=False, allow_unicode=True)
        assert scenario.to_yaml() == whole


def test_on_a_terminal_progress_is_richs_bar_shown_from_the_start(monkeypatch):
    """Issue 43: a sweep's bar is rich's, up before the first batch returns (its compiles and
    worker start-up show as "starting"), and stopped at the end or on an error."""
    import io
    import sys

    from robtrack import batch

    screen = io.StringIO()
    screen.isatty = lambda: True  # type: ignore[method-assign]
    monkeypatch.setattr(sys, "stderr", screen)
    bar = batch.Progress(3)
    assert bar.bar is not None and bar.bar.live.is_started
    bar.update([{"status": "ok"}, {"status": "error"}])
    bar.update([{"status": "ok"}])
    assert bar.bar is None  # done: stopped
    assert "3/3" in screen.getvalue() and "failed 1" in screen.getvalue()
    again = batch.Progress(5)
    again.close()
    again.close()  # closing twice (an error after the end) is harmless
    quiet = batch.Progress(5, enabled=False)
    assert quiet.bar is None
