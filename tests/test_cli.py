"""The command line end to end: outputs, reference values, exit statuses, bad input."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from unittest import mock

import h5py
import numpy as np
import pytest
import yaml
from tests.conftest import CONFIGS, ROOT

REFERENCE = ROOT / "results" / "reference"


def robtrack(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """``robtrack ARGS`` in this process, as the console script runs it (robtrack.cli.main on
    sys.argv, stdout and stderr captured, the exit status from its SystemExit): an interpreter
    start-up per call cost about 0.8 s, and the tests that need a process of their own (the
    entry point, signals, a closed pipe) start one with :func:`robtrack_process`."""
    from robtrack.cli import main

    argv = ["robtrack", *map(str, args)]
    out, err = io.StringIO(), io.StringIO()
    status: int | str | None = 0
    with contextlib.ExitStack() as stack:
        stack.enter_context(mock.patch.object(sys, "argv", argv))
        stack.enter_context(contextlib.redirect_stdout(out))
        stack.enter_context(contextlib.redirect_stderr(err))
        if cwd is not None:
            stack.enter_context(contextlib.chdir(cwd))
        try:
            main()
        except SystemExit as exc:
            status = exc.code
    code = status if isinstance(status, int) else (0 if status is None else 1)
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())


def robtrack_process(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """``python -m robtrack ARGS`` in a process of its own."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.run(
        [sys.executable, "-m", "robtrack", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=600,
    )


def run_config(
    out: Path, *overrides: str, config: str = "case1.yaml"
) -> subprocess.CompletedProcess[str]:
    """``robtrack run CONFIG --out OUT --no-plots --set …`` for each override."""
    sets = [arg for override in overrides for arg in ("--set", override)]
    return robtrack("run", CONFIGS / config, "--out", out, "--no-plots", *sets)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["case1", "case2"])
def test_paper_case_runs_20s_and_matches_reference(name, tmp_path):
    out = tmp_path / name
    proc = robtrack("run", CONFIGS / f"{name}.yaml", "--out", out)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    ref = json.loads((REFERENCE / f"{name}.json").read_text())
    assert not summary["diverged"]
    assert summary["t_end"] == pytest.approx(20.0)
    assert summary["steps"] == 100_000
    assert summary["switches"] == ref["switches"]
    # 1 %: loose enough for another CPU's rounding, tight enough for a sign or a default change
    np.testing.assert_allclose(
        summary["max_abs_error_final"], ref["max_abs_error_final"], rtol=1e-2
    )
    np.testing.assert_allclose(summary["peak_torque"], ref["peak_torque"], rtol=1e-2)
    np.testing.assert_allclose(summary["final_estimate"], ref["final_estimate"], rtol=1e-2)
    for key in ("final_window_s", "rms_error", "rms_error_final", "rms_torque", "wall_time_s"):
        assert key in summary
    with h5py.File(out / "trace.h5") as f:
        for ds in (
            "time",
            "q",
            "dq",
            "q_d",
            "e",
            "e_hat",
            "de_hat",
            "tau",
            "omega",
            "sigma",
            "estimate",
            "switch_times",
        ):
            assert "units" in f[ds].attrs
        assert f["time"].shape == (20001,)
        assert f["q"].shape == (20001, 2)
        assert f.attrs["robtrack_version"]
        resolved = yaml.safe_load(f.attrs["scenario"])
        assert resolved["controller"]["type"] == ("theorem1" if name == "case1" else "theorem2")
        np.testing.assert_allclose(np.asarray(f["e"]), np.asarray(f["q"]) - np.asarray(f["q_d"]))
    for fig in ("tracking", "estimate", "observer"):
        assert (out / "figures" / f"{fig}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert yaml.safe_load((out / "scenario.yaml").read_text())["name"] == name


def test_resolved_scenario_reproduces_the_run(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert (
        robtrack(
            "run",
            CONFIGS / "case1.yaml",
            "--out",
            a,
            "--no-plots",
            "--set",
            "simulation.t_final=1",
            "--set",
            "switching.seed=5",
        ).returncode
        == 0
    )
    assert robtrack("run", a / "scenario.yaml", "--out", b, "--no-plots").returncode == 0
    with h5py.File(a / "trace.h5") as fa, h5py.File(b / "trace.h5") as fb:
        np.testing.assert_array_equal(np.asarray(fa["e"]), np.asarray(fb["e"]))
        np.testing.assert_array_equal(
            np.asarray(fa["switch_times"]), np.asarray(fb["switch_times"])
        )


def test_true_velocity_is_labelled_non_realizable(tmp_path):
    proc = run_config(tmp_path, "simulation.t_final=0.5", "observer.type=none")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["realizable"] is False and "true velocity" in summary["non_realizable"][0]
    with h5py.File(tmp_path / "trace.h5") as f:
        assert "true velocity" in f.attrs["non_realizable"]
    assert "non-realizable" in proc.stdout


def test_divergence_exits_3_and_keeps_partial_outputs(tmp_path):
    proc = run_config(
        tmp_path, "controller.type=pd", "controller.kv=[-30, -30]", "simulation.error_bound=0.8"
    )
    assert proc.returncode == 3, proc.stderr
    assert "diverged: |e_" in proc.stderr and "> error_bound = 0.8 at t = " in proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["diverged"] and summary["t_end"] < 20.0
    assert summary["divergence_reason"] == "error" and summary["status"] == "diverged"
    assert summary["divergence_time"] == summary["t_end"]
    with h5py.File(tmp_path / "trace.h5") as f:
        assert f["time"][-1] == summary["t_end"] and f.attrs["divergence_reason"] == "error"
        assert "error_bound" in f.attrs["divergence_detail"]


BAD_INPUTS = [
    ("misspelled key", {"controller": {"gama": 0.7}}, [], "controller.gama"),
    ("wrong type", {"controller": {"gamma": "fast"}}, [], "controller.gamma"),
    (
        "loads of the wrong length",
        {"robot": {"loads": [{"m1": 1, "r1": 1, "l1": 2, "m2": 1, "r2": 1, "alpha": [1, 2, 3]}]}},
        [],
        "alpha",
    ),
    ("unknown --set path", {}, ["--set", "controller.gamm=3"], "controller.gamm"),
    ("unknown --set section", {}, ["--set", "simulatoin.dt=1"], "simulatoin"),
    ("q0 of the wrong length", {"initial": {"q": [0.1, 0.2, 0.3]}}, [], "initial.q"),
    ("bad record_dt", {"simulation": {"dt": 2e-4, "record_dt": 3e-4}}, [], "record_dt"),
    ("unstable gains", {"controller": {"kv": [-1, 12]}}, [], "Hurwitz"),
    (
        "indefinite P",
        {"controller": {"P": [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}},
        [],
        "positive definite",
    ),
]


@pytest.mark.parametrize(
    ("label", "change", "extra", "needle"), BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS]
)
def test_bad_input_exits_2_with_one_line_and_touches_nothing(
    label, change, extra, needle, tmp_path, case1_tree
):
    tree = case1_tree
    for section, values in change.items():
        tree[section] = {**tree.get(section, {}), **values}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(tree))
    out = tmp_path / "existing"
    out.mkdir()
    (out / "summary.json").write_text("keep me")
    from robtrack.ownership import write_marker

    write_marker(out, "run")  # a run robtrack wrote: it could replace it, but must not
    proc = robtrack("run", path, "--out", out, *extra)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert needle in lines[0]
    if not extra:
        assert str(path) in lines[0]
    assert (out / "summary.json").read_text() == "keep me"
    assert sorted(p.name for p in out.iterdir()) == [".robtrack", "summary.json"]


def test_missing_file_exits_2(tmp_path):
    proc = robtrack("run", tmp_path / "nope.yaml")
    assert proc.returncode == 2
    assert "nope.yaml: file not found" in proc.stderr


def test_validate_reports_each_file(tmp_path, case1_tree):
    bad = tmp_path / "bad.yaml"
    case1_tree["observer"]["epsilon"] = 0.1
    bad.write_text(yaml.safe_dump(case1_tree))
    proc = robtrack("validate", CONFIGS / "case1.yaml", CONFIGS / "case2.yaml", bad)
    assert proc.returncode == 2
    assert proc.stdout.count(": ok") == 2
    assert "observer.epsilon" in proc.stderr


def test_plot_from_saved_trace(tmp_path):
    assert run_config(tmp_path, "simulation.t_final=1", config="case2.yaml").returncode == 0
    proc = robtrack("plot", tmp_path / "trace.h5", "--out", tmp_path / "figs")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "figs" / "tracking.png").stat().st_size > 10_000


def test_help_and_version():
    helped = robtrack_process("--help")  # the entry point, in a process
    assert helped.returncode == 0
    # issue 43: the exit statuses and shell completion on the first help a newcomer reads
    assert "Exit statuses: 0 done" in helped.stdout and "130 interrupted" in helped.stdout
    assert "--install-completion" in helped.stdout
    proc = robtrack("--version")
    assert proc.returncode == 0 and proc.stdout.startswith("robtrack ")


def test_every_run_records_what_produced_it(tmp_path):
    proc = run_config(tmp_path, "simulation.t_final=0.5", "switching.seed=3")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    prov = summary["provenance"]
    assert prov["overrides"] == ["simulation.t_final=0.5", "switching.seed=3"]
    assert prov["command"][:2] == ["robtrack", "run"] and "--no-plots" in prov["command"]
    assert len(prov["code_hash"]) == 16 and prov["robtrack_version"]
    assert {"python", "numpy", "numba"} <= set(prov["host"])
    if (ROOT / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{40}", prov["git_commit"]) and prov["git_dirty"] in (
            True,
            False,
        )
    with h5py.File(tmp_path / "trace.h5") as f:
        assert json.loads(f.attrs["provenance"]) == prov


def test_a_sweep_run_records_the_overrides_that_made_it(tmp_path):
    from robtrack.batch import run_sweep
    from robtrack.sweep import load_sweep

    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({
        "name": "p", "base": str(CONFIGS / "case1.yaml"), "seeds": [4],
        "overrides": {"simulation.t_final": 0.2}, "variants": {"fast": {"observer.eps": 0.002}},
    }))  # fmt: skip
    sweep, runs = load_sweep(path)
    run_sweep(sweep, runs, tmp_path / "out", workers=1, progress=False, figures=False)
    summary = json.loads((tmp_path / "out" / "runs" / runs[0].run_id / "summary.json").read_text())
    assert summary["provenance"]["overrides"] == [
        "simulation.t_final=0.2", "observer.eps=0.002", "switching.seed=4",
    ]  # fmt: skip


def test_only_the_figures_that_apply_are_drawn(tmp_path):
    from robtrack.plots import MAX_POINTS, _decimated

    sets = ["--set", "simulation.t_final=1", "--set", "output.figure_format=svg"]
    proc = robtrack("run", CONFIGS / "chen1994.yaml", "--out", tmp_path / "chen", *sets)
    assert proc.returncode == 0, proc.stderr
    # hinf with true velocity: no estimate, no observer, no P
    assert sorted(p.name for p in (tmp_path / "chen" / "figures").iterdir()) == [
        ".robtrack", "tracking.svg"]  # fmt: skip
    assert (tmp_path / "chen" / "figures" / "tracking.svg").read_text().lstrip().startswith("<?xml")
    time = np.linspace(0, 300, 300_001)
    values = np.sin(time) + (time == 150.0) * 5.0
    t, v = _decimated(time, values)
    assert len(t) <= MAX_POINTS and v.max() == values.max() and v.min() == values.min()


def test_unknown_keys_get_the_closest_known_name(tmp_path, case1_tree):
    proc = robtrack("validate", CONFIGS / "case1.yaml", "--set", "observer.epsilon=0.01")
    assert proc.returncode == 2 and "(did you mean 'eps'?)" in proc.stderr
    case1_tree["controler"] = {}
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(case1_tree))
    proc = robtrack("validate", path)
    assert (
        proc.returncode == 2
        and "controler: unknown field (did you mean 'controller'?)" in proc.stderr
    )


def test_scalar_gains_mean_the_same_gain_on_every_joint(tmp_path):
    from robtrack.controllers import build_controller
    from robtrack.lmi import PAPER_P
    from robtrack.scenario import load_scenario

    scalar = load_scenario(CONFIGS / "case1.yaml", ["controller.kp=20", "controller.kv=8"])
    listed = load_scenario(
        CONFIGS / "case1.yaml", ["controller.kp=[20, 20]", "controller.kv=[8, 8]"]
    )
    a, b = build_controller(scalar, PAPER_P), build_controller(listed, PAPER_P)
    np.testing.assert_array_equal(a.kp, b.kp)
    np.testing.assert_array_equal(a.kv, np.diag([8.0, 8.0]))


def test_compare_applies_set_to_every_run_and_blames_a_bad_one(tmp_path):
    from robtrack.sweep import load_sweep

    sweep_file = CONFIGS / "sweeps" / "eps_gamma.yaml"
    _, runs = load_sweep(sweep_file, ["simulation.t_final=0.2", "controller.delta=0.3"])
    assert {r.scenario.simulation.t_final for r in runs} == {0.2}
    assert {r.scenario.controller.delta for r in runs} == {0.3}
    assert {r.scenario.observer.eps for r in runs} == {0.0025, 0.005, 0.01}  # the grid still varies
    proc = robtrack("compare", sweep_file, "--set", "simulaton.t_final=1")
    assert proc.returncode == 2 and "did you mean 'simulation'" in proc.stderr


def test_summarize_from_python_uses_the_scenarios_windows_as_run_does(tmp_path):
    import robtrack as rt

    proc = run_config(tmp_path, "simulation.t_final=2", "output.final_window=0.5")
    assert proc.returncode == 0, proc.stderr
    written = json.loads((tmp_path / "summary.json").read_text())
    scenario = rt.load_scenario(CONFIGS / "case1.yaml", ["simulation.t_final=2",
                                                          "output.final_window=0.5"])  # fmt: skip
    mine = rt.summarize(rt.simulate(scenario))
    assert mine["final_window_s"] == 0.5
    # a window longer than the run is reported as the run's length, also on the console
    short = run_config(tmp_path / "short", "simulation.t_final=2")
    assert "max|e| over the last 2 s" in short.stdout, short.stdout
    # per-joint metrics are arrays in Python and lists in the file, with the same numbers
    assert isinstance(mine["max_abs_error_final"], np.ndarray)
    assert mine["max_abs_error_final"].tolist() == written["max_abs_error_final"]


def test_validate_shows_progress_over_a_sweeps_runs_unless_quiet(tmp_path):
    import yaml

    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({"name": "v", "base": str(CONFIGS / "case1.yaml"),
                                     "seeds": 3}))  # fmt: skip
    loud = robtrack("validate", sweep)
    assert loud.returncode == 0, loud.stderr
    # a sweep's cells are checked, not its runs: its three seeds share one scenario
    assert "ok (sweep of 3 runs, 1 distinct scenario checked)" in loud.stdout
    assert "done" not in loud.stderr
    quiet = robtrack("validate", "-q", sweep)
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_usage_errors_and_the_wrong_kind_of_file_are_one_line(tmp_path):
    for args, expected in [
        (("run",), "Missing argument"),
        (("run", CONFIGS / "case1.yaml", "--bogus"), "No such option: --bogus"),
        (("run", CONFIGS / "sweeps" / "case1_seeds.yaml"), "a sweep file, not a scenario"),
        (("compare", CONFIGS / "case1.yaml"), "a scenario file, not a sweep"),
        (("run", CONFIGS / "case1.yaml", "--set", "controller.kp=abc"),
         "--set controller.kp=abc: Input should be a valid number"),
    ]:  # fmt: skip
        proc = robtrack(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert proc.stderr.count("\n") == 1 and expected in proc.stderr, proc.stderr
    assert "<bool>" not in robtrack("run", "--help").stdout


def test_a_reader_that_leaves_early_ends_the_run_quietly(tmp_path):
    import shlex

    command = (f"{shlex.quote(sys.executable)} -m robtrack run {CONFIGS / 'case1.yaml'} --out "
               f"{tmp_path / 'out'} --no-plots --set simulation.t_final=0.1 | head -c 0; "
               "echo ${PIPESTATUS[0]}")  # fmt: skip
    proc = subprocess.run(["bash", "-c", command], capture_output=True, text=True)
    assert proc.stdout.strip() == "0" and proc.stderr == "", proc.stderr
    assert (tmp_path / "out" / "summary.json").is_file()


@pytest.mark.parametrize(("command", "needle"), [
    ("run", "nothing was written"),
    ("tune", "the same command resumes the study"),
])  # fmt: skip
def test_ctrl_c_says_what_it_leaves_per_command(tmp_path, monkeypatch, command, needle):
    """run and tune have no --resume: Ctrl-C must not advise it."""
    from robtrack import experiment
    from robtrack import tuning as tuning_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "run_scenario", interrupted)
    monkeypatch.setattr(tuning_module, "tune", interrupted)
    extra = ("--law", "adrc") if command == "tune" else ()
    proc = robtrack(command, CONFIGS / "case1.yaml", "--out", tmp_path / "x", *extra)
    assert proc.returncode == 130 and needle in proc.stderr and "--resume" not in proc.stderr


def test_a_sweeps_own_keys_can_be_set_and_a_law_name_gets_a_suggestion(tmp_path):
    proc = robtrack("validate", CONFIGS / "sweeps" / "case1_seeds.yaml", "--set", "seeds=3")
    assert proc.returncode == 0 and "sweep of 3 runs" in proc.stdout, proc.stderr
    proc = robtrack("tune", CONFIGS / "case1.yaml", "--law", "slotine-li")
    assert proc.returncode == 2 and "did you mean slotine_li?" in proc.stderr


def test_rerunning_a_sweep_without_resume_says_its_runs_run_again(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"name: s\nbase: {CONFIGS / 'case1.yaml'}\nseeds: 1\n"
                     "overrides: {simulation.t_final: 0.1, output.plots: false}\n")  # fmt: skip
    out = tmp_path / "out"
    first = robtrack("compare", sweep, "--out", out, "--workers", "1")
    assert first.returncode == 0 and "run again" not in first.stderr
    again = robtrack("compare", sweep, "--out", out, "--workers", "1")
    assert again.returncode == 0 and "its runs are run again (--resume" in again.stderr


def test_the_shipped_configs_are_listed_and_copied_without_overwriting_anything(tmp_path):
    """Issue 43: after pip install the configs live in the package; `robtrack examples` names
    them and `--copy DIR` copies them with their layout (a sweep's base still resolves), and a
    second copy over them writes nothing and exits 2 with one line."""
    listed = robtrack("examples")
    assert listed.returncode == 0, listed.stderr
    assert re.search(r"case1\.yaml +scenario Paper, Case 1", listed.stdout)
    assert re.search(r"sweeps/case1_seeds\.yaml +sweep", listed.stdout)
    target = tmp_path / "mine"
    copied = robtrack("examples", "--copy", target)
    assert copied.returncode == 0, copied.stderr
    shipped = sorted(p.relative_to(CONFIGS) for p in CONFIGS.rglob("*.yaml"))
    assert sorted(p.relative_to(target) for p in target.rglob("*.yaml")) == shipped
    (target / "case1.yaml").write_text("# my edit\n")
    before = {p: p.read_bytes() for p in target.rglob("*") if p.is_file()}
    again = robtrack("examples", "--copy", target)
    assert again.returncode == 2 and len(again.stderr.strip().splitlines()) == 1, again.stderr
    assert "nothing was copied" in again.stderr
    assert {p: p.read_bytes() for p in target.rglob("*") if p.is_file()} == before
    checked = robtrack("validate", target / "sweeps" / "case1_seeds.yaml", "-q")
    assert checked.returncode == 2 and "case1.yaml" in checked.stderr  # the user's edit, judged
