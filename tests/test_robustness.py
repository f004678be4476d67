"""Nothing lost, nothing let in: refusal of absurd input, whole-run atomicity, contained paths,
clean shutdown (issue 11). Bad input must give exit 2 and one line naming the file and field,
fast and before any simulation work."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tests.conftest import CONFIGS, in_a_process_of_its_own
from typer.testing import CliRunner

from robtrack.cli import app
from robtrack.errors import InputError
from robtrack.scenario import load_scenario, read_yaml
from robtrack.simulation import build_system

CASE1 = read_yaml(CONFIGS / "case1.yaml")


def numeric_leaves(tree, prefix=()):
    """(path, value) of every number in a scenario tree."""
    if isinstance(tree, dict):
        items = tree.items()
    elif isinstance(tree, list):
        items = enumerate(tree)
    else:
        if isinstance(tree, int | float) and not isinstance(tree, bool):
            yield prefix, tree
        return
    for key, value in items:
        yield from numeric_leaves(value, (*prefix, key))


def full_tree():
    """case1 with every section spelled out, so every numeric field is a leaf to corrupt."""
    tree = yaml.safe_load(load_scenario(CONFIGS / "case1.yaml").to_yaml())
    tree["controller"]["P"] = "paper"
    return tree


LEAVES = [
    path for path, _ in numeric_leaves(full_tree())
    if path[0] not in ("switching",) or path[1] in ("mean_dwell",)
]  # fmt: skip
#: fields where a zero or negative value is meaningless (masses, lengths, gains, periods, ε…)
POSITIVE = {"m1", "r1", "l1", "m2", "r2", "mean_dwell", "kappa1", "kappa2", "eps", "gamma", "rho",
            "r", "t_final", "dt", "record_dt", "final_window", "beta", "hinf_rate",
            "position_bound", "error_bound", "torque_bound", "estimate_bound", "max_steps",
            "max_memory_mb", "max_eigenvalue"}  # fmt: skip


def set_leaf(tree, path, value):
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def field_name(path):
    return next(str(p) for p in reversed(path) if not isinstance(p, int))


def refused(tmp: Path, tree) -> str:
    """The one-line error of validating ``tree`` as a file (fails the test if it validates)."""
    path = tmp / "fuzz.yaml"
    path.write_text(yaml.safe_dump(tree))
    with pytest.raises(InputError) as info:
        build_system(load_scenario(path))
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path)), message
    return message


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    path=st.sampled_from(LEAVES),
    bad=st.sampled_from([float("nan"), float("-inf"), True, "abc", None, [1.0], {"a": 1}]),
)
def test_no_number_field_accepts_nan_infinity_or_a_non_number(scratch, path, bad):
    tree = full_tree()
    set_leaf(tree, path, bad)
    message = refused(scratch, tree)
    assert field_name(path) in message, (path, message)


def test_a_per_parameter_list_of_the_wrong_length_is_refused_for_any_law(scratch):
    """Found by the fuzz above: ``dcal_gamma: [1.0]`` passed while another law ran (the length
    check looked at the running law's keys only), an invalid value accepted in silence."""
    tree = full_tree()
    set_leaf(tree, ("controller", "dcal_gamma"), [1.0])
    assert "controller.dcal_gamma" in refused(scratch, tree)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(path=st.sampled_from([p for p in LEAVES if field_name(p) in POSITIVE]),
       bad=st.sampled_from([0.0, -1.0, -1e-9, float("inf")]))  # fmt: skip
def test_physical_fields_refuse_zero_negative_and_infinite_values(scratch, path, bad):
    if bad == float("inf") and field_name(path).endswith("_bound"):
        return  # +∞ switches a divergence bound off: documented as allowed
    tree = full_tree()
    set_leaf(tree, path, bad)
    message = refused(scratch, tree)
    assert field_name(path) in message, (path, message)


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"t_final": 1e-5}, "dt = 0.0002 s must be smaller than t_final"),
        ({"dt": 30.0, "record_dt": 30.0}, "must be smaller than t_final"),
        ({"record_dt": 30.0}, "record_dt = 30 s must not exceed"),
        ({"t_final": 1e9}, "exceeds the budget max_steps"),
        ({"t_final": 1e6, "dt": 1e-3, "record_dt": 1e-3}, "over the budget max_memory_mb"),
    ],
)
def test_time_grid_and_budgets_are_checked_up_front(scratch, change, needle):
    tree = full_tree()
    tree["simulation"].update(change)
    assert needle in refused(scratch, tree)


def test_the_budgets_can_be_raised_deliberately(scratch):
    tree = full_tree()
    tree["simulation"].update(t_final=1e6, dt=1e-3, record_dt=1e-3, max_memory_mb=2e5)
    path = scratch / "big.yaml"
    path.write_text(yaml.safe_dump(tree))
    load_scenario(path)  # validates (it would need 136 GB of trace, which is now the user's call)


def test_switching_budget_and_load_fields(scratch):
    tree = full_tree()
    tree["switching"]["mean_dwell"] = 1e-9
    assert "expected switches, over the budget" in refused(scratch, tree)
    tree = full_tree()
    tree["robot"]["loads"][1]["m2"] = -1
    assert "loads.1.m2: needs a value > 0" in refused(scratch, tree)
    tree = full_tree()
    tree["controller"]["lmi"]["Q"] = -1
    assert "controller.lmi.Q: needs a positive semidefinite weight" in refused(scratch, tree)
    tree["controller"]["lmi"]["Q"] = [1, 2]
    assert "controller.lmi.Q: needs 4 diagonal values" in refused(scratch, tree)
    tree = full_tree()
    tree["simulation"]["t_final"] = True  # YAML true is not 1.0
    assert "simulation.t_final" in refused(scratch, tree)


BOMB = """a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
"""


def invoke(*args) -> tuple[int, str]:
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result.exit_code, result.output


def test_hostile_files_exit_2_with_one_line(tmp_path):
    cases = {
        "bomb.yaml": (BOMB.encode(), "YAML aliases (*a) are not accepted"),
        "latin1.yaml": (b"name: caf\xe9\n", "not UTF-8 text"),
        "deep.yaml": (b"a: " + b"[" * 5000 + b"]" * 5000, "nested deeper than"),
        "huge.yaml": (b"# " + b"x" * 2_000_000, "over the limit"),
        "list.yaml": (b"- 1\n- 2\n", "top level must be a mapping"),
    }
    for name, (content, _) in cases.items():
        (tmp_path / name).write_bytes(content)
    os.mkfifo(tmp_path / "fifo.yaml")
    cases["fifo.yaml"] = (b"", "not a regular file")
    cases["/dev/zero"] = (b"", "not a regular file")
    for name, (_, needle) in cases.items():
        path = name if name.startswith("/") else tmp_path / name
        # how fast: tests/test_security.py proves this path imports nothing heavy
        for command in ("validate", "run", "solve-p", "compare"):
            code, output = invoke(command, path)
            assert code == 2, (command, name, output)
            lines = output.strip().splitlines()
            assert len(lines) == 1 and needle in lines[0] and str(path) in lines[0], output


def test_an_alias_bomb_is_refused_in_little_time_and_memory(tmp_path):
    (tmp_path / "bomb.yaml").write_text(BOMB)
    bomb = str(tmp_path / "bomb.yaml")
    code = (
        "import resource, subprocess, sys; "
        f"p = subprocess.run([sys.executable, '-m', 'robtrack', 'validate', {bomb!r}], "
        "capture_output=True); "
        "print(p.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    status, max_rss_kb = map(int, out.stdout.split())
    assert status == 2 and max_rss_kb < 200_000 and time.perf_counter() - start < 20


def test_an_infinite_horizon_is_refused_not_looped_on():
    code, output = invoke("validate", CONFIGS / "case1.yaml", "--set", "simulation.t_final=.inf")
    # the error is the --set's, and says so
    assert code == 2 and "--set simulation.t_final=.inf: Input should be a finite number" in output


def write_sweep(tmp_path, **content) -> Path:
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "t", "base": str(CONFIGS / "case1.yaml"), **content}))
    return path


def test_sweep_budgets_collisions_and_duplicates_exit_2(tmp_path):
    path = write_sweep(tmp_path, seeds=1_000_000_000)
    code, output = invoke("compare", path)  # refused from the count, before any expansion
    assert code == 2 and "over the budget max_runs" in output
    # 97,336 cells of one seed each: under max_runs, but validating every cell took about 15
    # CPU-minutes; the cell budget refuses it from the counts, at once
    grid = {f"controller.{key}": [0.1 * (k + 1) for k in range(46)]
            for key in ("gamma", "delta", "upsilon")}  # fmt: skip
    path = write_sweep(tmp_path, seeds=1, grid=grid)
    from unittest import mock

    import robtrack.sweep

    def no_cell(*args, **kwargs):
        raise AssertionError("a cell was validated before the budget was checked")

    with mock.patch.object(robtrack.sweep, "build_run_scenario", no_cell):
        code, output = invoke("validate", path)
    assert code == 2 and "over the budget max_cells" in output, output
    path = write_sweep(tmp_path, seeds=2, grid={"controller.gamma": [0.7, 0.7]})
    code, output = invoke("compare", path)
    assert code == 2 and "grid: controller.gamma: the value 0.7 is given twice" in output
    path = write_sweep(tmp_path, seeds=1, variants={"a b": {}, "a_b": {}})
    code, output = invoke("compare", path)
    assert code == 2 and "variants 'a b' and 'a_b' give the same run id" in output


def test_names_never_become_paths_outside_the_results(tmp_path):
    tree = dict(CASE1, name="../../escaped")
    (tmp_path / "cwd").mkdir()
    scenario = tmp_path / "evil.yaml"
    scenario.write_text(yaml.safe_dump({**tree, "simulation": {"t_final": 0.2}}))
    code, output = invoke("validate", scenario)
    assert code == 0
    old = Path.cwd()
    os.chdir(tmp_path / "cwd")
    try:
        code, output = invoke("run", scenario, "--no-plots")
        assert code == 0, output
        sweep = write_sweep(tmp_path, name="/tmp/../../abs", seeds=1,
                            overrides={"simulation.t_final": 0.2},
                            variants={"../../../x": {}})  # fmt: skip
        code, output = invoke("compare", sweep, "--workers", "1")
        assert code == 0, output
    finally:
        os.chdir(old)
    written = {p.relative_to(tmp_path).parts[0] for p in tmp_path.rglob("*")}
    assert written == {"cwd", "evil.yaml", "sweep.yaml"}
    results = tmp_path / "cwd" / "results"
    assert sorted(p.name for p in results.iterdir() if not p.name.startswith(".")) == [
        "escaped", "tmp_abs",
    ]  # fmt: skip
    assert (results / "tmp_abs" / "figures" / "envelope_x.png").is_file()


def folder_state(folder: Path) -> str | None:
    """The hash of the run in ``folder``, checking that all its files belong to that one run."""
    import hashlib

    import h5py

    if not folder.exists():
        return None
    assert sorted(p.name for p in folder.iterdir()) == [".robtrack", "scenario.yaml",
                                                         "summary.json", "trace.h5"]  # fmt: skip
    text = (folder / "scenario.yaml").read_text()
    summary = json.loads((folder / "summary.json").read_text())
    with h5py.File(folder / "trace.h5") as f:
        traced = f.attrs["scenario"]
    digest = hashlib.sha256(text.encode()).hexdigest()
    assert summary["scenario_sha256"] == digest and traced == text
    return digest


@pytest.mark.slow
def test_sigkill_during_a_run_leaves_the_old_run_or_the_new_one(tmp_path):
    import random

    out = tmp_path / "run"
    base = [sys.executable, "-m", "robtrack", "run", str(CONFIGS / "case1.yaml"), "--out",
            str(out), "--no-plots", "--set", "simulation.t_final=8"]  # fmt: skip
    assert subprocess.run([*base, "--set", "switching.seed=1"]).returncode == 0
    rng = random.Random(11)
    seen = {folder_state(out)}
    for attempt in range(6):
        command = [*base, "--set", f"switching.seed={2 + attempt}"]
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.3, 2.5))
        proc.kill()
        proc.wait()
        state = folder_state(out)  # wholly one run, never a mix
        assert state is not None
        seen.add(state)
    # the next writer recovers: stale staging folders go, an interrupted swap is undone
    assert subprocess.run([*base, "--set", "switching.seed=99"]).returncode == 0
    leftovers = sorted(p.name for p in tmp_path.iterdir() if p.name not in ("run", ".run.lock"))
    assert leftovers == []


def test_a_second_writer_into_the_same_folder_is_refused(tmp_path):
    import fcntl

    out = tmp_path / "busy"
    lock = os.open(tmp_path / ".busy.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(lock, fcntl.LOCK_EX)
    try:
        code, output = invoke("run", CONFIGS / "case1.yaml", "--out", out, "--no-plots")
    finally:
        os.close(lock)
    assert code == 2 and "another robtrack process is writing this folder" in output
    assert not out.exists()


def test_an_unwritable_out_fails_before_simulating(tmp_path, monkeypatch):
    import robtrack.experiment

    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated before the output folder was checked")

    monkeypatch.setattr(robtrack.experiment, "simulate", no_simulation)
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, output = invoke("run", CONFIGS / "case1.yaml", "--out", blocker / "sub")
    assert code == 2 and "cannot write the output folder" in output


def test_rerunning_without_plots_leaves_no_old_figures(tmp_path):
    out = tmp_path / "run"
    sets = ["--set", "simulation.t_final=0.5"]
    assert invoke("run", CONFIGS / "case1.yaml", "--out", out, *sets)[0] == 0
    assert (out / "figures" / "tracking.png").is_file()
    assert invoke("run", CONFIGS / "case1.yaml", "--out", out, "--no-plots", *sets)[0] == 0
    assert not (out / "figures").exists()


def test_outputs_honour_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        assert invoke("run", CONFIGS / "case1.yaml", "--out", tmp_path / "r",
                      "--set", "simulation.t_final=0.5")[0] == 0  # fmt: skip
    finally:
        os.umask(old)
    for path in (tmp_path / "r").rglob("*"):
        assert path.stat().st_mode & 0o777 == (0o755 if path.is_dir() else 0o644), path


def test_a_run_diverging_at_its_first_step_keeps_its_status_with_plots_on(tmp_path):
    code, output = invoke("run", CONFIGS / "case1.yaml", "--out", tmp_path / "r",
                          "--set", "simulation.torque_bound=0.01")  # fmt: skip
    assert code == 3, output
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["divergence_reason"] == "torque" and summary["t_end"] == 0.0
    assert summary["figures"] == []  # one sample: nothing to draw, and no crash


def test_compare_exits_1_when_a_run_fails(tmp_path, monkeypatch):
    from robtrack import batch

    real = batch.execute_run

    def flaky(task):
        if task.run_id.endswith("seed001"):
            return {"run_id": task.run_id, "status": "error", "error": "disk full", "summary": None}
        return real(task)

    monkeypatch.setattr(batch, "execute_run", flaky)
    path = write_sweep(tmp_path, seeds=3, overrides={"simulation.t_final": 0.2})
    code, output = invoke("compare", path, "--out", tmp_path / "out", "--workers", "1")
    assert code == 1, output
    assert output.strip().splitlines()[-1].endswith("ok 2, diverged 0, failed 1")
    assert "seed001: failed: disk full" in (tmp_path / "out" / "table.md").read_text()


@in_a_process_of_its_own
def test_dask_listens_on_loopback_only_without_a_dashboard(tmp_path, monkeypatch):
    import distributed

    seen = {}

    class Recorder(distributed.LocalCluster):
        def __init__(self, *args, **kwargs):
            import socket

            seen.update(kwargs)
            super().__init__(*args, **kwargs)
            # distributed starts an HTTP server even without a dashboard (on :8787 by default);
            # robtrack's has no routes and an ephemeral loopback port
            with socket.socket() as probe:
                seen["default_port_answers"] = probe.connect_ex(("127.0.0.1", 8787)) == 0

    import dask.distributed

    # robtrack imports it through dask.distributed, which may have copied the name already
    monkeypatch.setattr(distributed, "LocalCluster", Recorder)
    monkeypatch.setattr(dask.distributed, "LocalCluster", Recorder)
    from robtrack.batch import run_sweep
    from robtrack.sweep import load_sweep

    sweep, runs = load_sweep(write_sweep(tmp_path, seeds=1, overrides={"simulation.t_final": 0.2}))
    run_sweep(sweep, runs, tmp_path / "out", executor="dask", progress=False, figures=False)
    assert seen["host"] == "127.0.0.1" and seen["dashboard_address"] == "127.0.0.1:0"
    assert not seen["default_port_answers"]


def children_of(pid: int) -> set[int]:
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.add(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def start_sweep(tmp_path, workers: int) -> tuple[subprocess.Popen, Path]:
    # runs long enough (about 0.6 s each) that a signal sent after the first one finished
    # surely lands mid-sweep, also when a cold compile cache makes the first one late
    path = write_sweep(tmp_path, seeds=40, overrides={"simulation.t_final": 120.0,
                                                      "output.plots": False})  # fmt: skip
    out = tmp_path / "out"
    command = [sys.executable, "-m", "robtrack", "compare", str(path), "--out", str(out),
               "--workers", str(workers), "--no-traces"]  # fmt: skip

    # the console to a file, not a pipe: the workers inherit it, and the sweep's own exit is
    # what is timed (the workers' end is checked apart)
    # SIGINT at its default, as in a terminal: a suite started as a background job inherits it
    # ignored (POSIX shells ignore SIGINT in asynchronous commands), and Python then keeps it so
    def default_sigint() -> None:
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    with open(tmp_path / "stderr.txt", "wb") as stderr:
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stderr,
                                start_new_session=True, preexec_fn=default_sigint)  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline and not list(out.glob("runs/*/summary.json")):
        time.sleep(0.05)
    return proc, out


def assert_workers_end(workers: set[int]) -> None:
    deadline = time.time() + 5
    while time.time() < deadline and any(alive(pid) for pid in workers):
        time.sleep(0.1)
    assert not any(alive(pid) for pid in workers)


@pytest.mark.slow
def test_workers_die_with_a_killed_sweep(tmp_path):
    proc, out = start_sweep(tmp_path, workers=2)
    workers = {pid for pid in children_of(proc.pid) if alive(pid)}
    assert workers
    proc.kill()
    proc.wait()
    assert_workers_end(workers)
    finished = len(list(out.glob("runs/*/summary.json")))
    time.sleep(1.0)
    assert len(list(out.glob("runs/*/summary.json"))) == finished  # nobody writes any more


@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_promptly_with_exit_130_and_a_partial_summary(tmp_path):
    proc, out = start_sweep(tmp_path, workers=2)
    workers = {pid for pid in children_of(proc.pid) if alive(pid)}
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    start = time.time()
    proc.wait(timeout=30)
    assert time.time() - start < 10
    stderr = (tmp_path / "stderr.txt").read_text()
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr
    assert_workers_end(workers)
    rows = (out / "summary.partial.csv").read_text().splitlines()
    assert len(rows) >= 2 and re.match(r"run_id,", rows[0])
    np.testing.assert_equal(len(rows) - 1 <= 40, True)


def test_a_sweep_tidies_what_killed_workers_left_in_its_runs_folder_once(tmp_path):
    """A swap cut short (an old run beside no run) is undone, staging folders and older runs go,
    and a folder merely named like a run is left alone: one listing, when the sweep starts."""
    from robtrack.io import tidy_leftovers

    runs = tmp_path / "runs"
    names = (".a__seed1.old-1234abcd", ".a__seed1.tmp-x_9", ".b=1.5__seed2.old-00000000",
             ".b=1.5__seed2.old-11111111", ".c__seed3.tmp-abc", "b=1.5__seed2", "kept")  # fmt: skip
    for name in names:
        (runs / name).mkdir(parents=True)
    (runs / ".a__seed1.old-1234abcd" / "summary.json").write_text("{}")
    from robtrack.ownership import write_marker

    write_marker(runs / ".a__seed1.old-1234abcd", "run")  # the old run robtrack wrote
    # a user's folder that only looks like a leftover: not robtrack's, so never removed
    (runs / ".d.tmp-mine").mkdir()
    (runs / ".d.tmp-mine" / "notes.txt").write_text("keep")
    tidy_leftovers(runs)
    assert sorted(p.name for p in runs.iterdir()) == [".d.tmp-mine", "a__seed1", "b=1.5__seed2",
                                                      "kept"]  # fmt: skip
    assert (runs / ".d.tmp-mine" / "notes.txt").read_text() == "keep"
    assert (runs / "a__seed1" / "summary.json").is_file()


def test_no_lock_file_is_left_beside_an_output_and_a_removed_one_is_not_trusted(tmp_path):
    """Issue 43: a writer removes its ``.<name>.lock`` as it ends; a writer that opened the
    file before it was removed takes the lock of the file now at the path, not the stale one."""
    import fcntl

    from robtrack.io import writer_lock

    out = tmp_path / "run"
    code, output = invoke("run", CONFIGS / "case1.yaml", "--out", out, "--no-plots",
                          "--set", "simulation.t_final=0.2")  # fmt: skip
    assert code == 0, output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    # a stale handle: the lock file replaced under a writer that had opened it
    lock = tmp_path / ".other.lock"
    with writer_lock(tmp_path / "other"):
        assert lock.is_file()
        stale = os.open(lock, os.O_RDWR)
    assert not lock.exists()
    from robtrack.io import _same_file

    assert not _same_file(stale, lock)  # a writer holding this would open the path again
    fcntl.flock(stale, fcntl.LOCK_EX | fcntl.LOCK_NB)  # the stale inode: lockable, guards nothing
    try:
        with writer_lock(tmp_path / "other"):  # the path's file is new: this writer gets it
            assert lock.is_file()
    finally:
        os.close(stale)


def test_a_users_file_where_the_lock_file_goes_is_neither_truncated_nor_removed(tmp_path):
    """robtrack deletes only what it wrote: a file of the lock's name holding anything but a
    pid is the user's, and the writer exits 2 naming it, leaving it byte for byte."""
    notes = tmp_path / ".run.lock"
    notes.write_text("my notes, not a lock\n")
    code, output = invoke("run", CONFIGS / "case1.yaml", "--out", tmp_path / "run",
                          "--no-plots", "--set", "simulation.t_final=0.2")  # fmt: skip
    assert code == 2 and "did not write" in output and ".run.lock" in output
    assert notes.read_text() == "my notes, not a lock\n" and not (tmp_path / "run").exists()
