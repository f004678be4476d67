"""Benchmark steps of issue 17: the kernel against hand-written C, the 1,000-seed Monte Carlo
and its per-run overhead, a 100,000-run sharded sweep killed and resumed, Dask against the local
pool. Each is a function returning a JSON-able dict; benchmarks/run.py calls them in order."""

from __future__ import annotations

import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

import robtrack
from robtrack.rows import read_csv

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "configs" / "case1.yaml"
ROUNDS = 7


def _numba_kernel(run):
    """``run()`` with the numba kernel (``ROBTRACK_KERNEL=numba``)."""
    from robtrack.compiled import c_kernel

    before = os.environ.get(c_kernel.ENVIRONMENT)
    os.environ[c_kernel.ENVIRONMENT] = "numba"
    try:
        return run()
    finally:
        if before is None:
            del os.environ[c_kernel.ENVIRONMENT]
        else:
            os.environ[c_kernel.ENVIRONMENT] = before


def kernel_vs_c() -> dict:
    """robtrack's generated C kernel, its numba kernel and the hand-written C loop
    (reference_loop.c, compiled with robtrack's flags) on case 1, 20 s, alternating in one
    process, best and median of seven each (the kernel's own time, ``wall_time_s``)."""
    from c_reference import build, run

    with tempfile.TemporaryDirectory() as folder:
        lib, how = build(Path(folder))
        if lib is None:
            print(f"bench: {how}", file=sys.stderr, flush=True)
            return {"skipped": how}
        sc = robtrack.load_scenario(CASE1)
        system = robtrack.build_system(sc)
        result = robtrack.simulate(sc, system)
        numba_result = _numba_kernel(lambda: robtrack.simulate(sc, system))
        first = run(lib, sc, system)
        deviation = float(np.abs(first["e"] - result.trace.e).max())
        kernel, numba, c = [], [], []
        for _ in range(ROUNDS):
            kernel.append(robtrack.simulate(sc, system).wall_time_s)
            numba.append(_numba_kernel(lambda: robtrack.simulate(sc, system)).wall_time_s)
            c.append(run(lib, sc, system)["wall_s"])
    steps = result.steps
    median = statistics.median
    return {
        "compiler": how, "kernel": result.trace.provenance.get("kernel"), "steps": steps,
        "max_abs_e_difference_rad": deviation,
        "numba_trace_bit_equal": bool(np.array_equal(numba_result.trace.q, result.trace.q)),
        "kernel_steps_per_s_best": steps / min(kernel),
        "kernel_steps_per_s_median": steps / median(kernel),
        "numba_steps_per_s_best": steps / min(numba),
        "numba_steps_per_s_median": steps / median(numba),
        "c_steps_per_s_best": steps / min(c), "c_steps_per_s_median": steps / median(c),
        "ratio_best": min(c) / min(kernel), "ratio_median": median(c) / median(kernel),
        "numba_ratio_best": min(c) / min(numba), "numba_ratio_median": median(c) / median(numba),
    }  # fmt: skip


#: the lean hand-written loop of case 1 the kernel is to beat (issue 41), outside this repository:
#: the workplace's shared bench folder, or ROBTRACK_LEAN_LOOP
LEAN_LOOP = Path(os.environ.get("ROBTRACK_LEAN_LOOP", ROOT.parent / "shared" / "bench"
                                / "lean_case1.c"))  # fmt: skip


def kernel_vs_lean(horizon: float = 100.0) -> dict:
    """robtrack's case-1 kernel (generated C) against the lean hand loop (which folds the
    regressor's zeros), both compiled with robtrack's flags, alternating five rounds over
    ``horizon`` seconds: steps per second, best and median. The lean loop draws its own
    switching, so rates are compared, not traces. Skipped when the loop's file is absent."""
    import shutil

    from robtrack.compiled.c_build import CFLAGS

    gcc = shutil.which("gcc")
    if not LEAN_LOOP.is_file() or gcc is None:
        return {"skipped": f"{LEAN_LOOP} or gcc not found"}
    with tempfile.TemporaryDirectory() as folder:
        binary = Path(folder) / "lean_case1"
        flags = [f for f in CFLAGS if f not in ("-shared", "-fPIC")]
        subprocess.run([gcc, *flags, str(LEAN_LOOP), "-lm", "-o", str(binary)], check=True,
                       capture_output=True, timeout=120)  # fmt: skip
        sc = robtrack.load_scenario(CASE1, [f"simulation.t_final={horizon}"])
        system = robtrack.build_system(sc)
        robtrack.simulate(sc, system)  # compiled and loaded
        kernel, lean = [], []
        for _ in range(5):
            result = robtrack.simulate(sc, system)
            kernel.append(result.steps / result.wall_time_s)
            out = subprocess.run([str(binary), f"{horizon:g}"], capture_output=True, text=True,
                                 timeout=600, check=True).stdout  # fmt: skip
            # "steps N wall W s -> R M steps/s; …"
            found = re.search(r"-> ([0-9.]+) M steps/s", out)
            lean.append(float(found.group(1)) * 1e6 if found else float("nan"))
    median = statistics.median
    return {"horizon_s": horizon, "kernel": result.trace.provenance.get("kernel"),
            "kernel_steps_per_s_best": max(kernel), "kernel_steps_per_s_median": median(kernel),
            "lean_steps_per_s_best": max(lean), "lean_steps_per_s_median": median(lean),
            "ratio_best": max(kernel) / max(lean),
            "ratio_median": median(kernel) / median(lean)}  # fmt: skip


def backends_agree(horizon: float = 2.0) -> dict:
    """Every shipped scenario (configs/*.yaml) over its first ``horizon`` seconds in both
    kernels: whether the generated C's trace equals the numba kernel's to the bit, and the
    largest difference of any recorded array (0 when equal)."""
    out: dict = {}
    for path in sorted((ROOT / "configs").glob("*.yaml")):
        try:
            sc = robtrack.load_scenario(path, [f"simulation.t_final={horizon}"])
        except robtrack.InputError:
            continue  # a sweep file
        system = robtrack.build_system(sc)
        generated = robtrack.simulate(sc, system).trace
        numba = _numba_kernel(lambda sc=sc, system=system: robtrack.simulate(sc, system)).trace
        fields = ("time", "q", "dq", "e_hat", "de_hat", "tau", "omega", "estimate")
        difference = max(float(np.max(np.abs(getattr(generated, f) - getattr(numba, f)), initial=0))
                         for f in fields)  # fmt: skip
        equal = all(np.array_equal(getattr(generated, f), getattr(numba, f)) for f in fields)
        out[path.name] = {"kernel": generated.provenance.get("kernel"), "bit_equal": equal,
                          "max_difference": difference}  # fmt: skip
    return out


#: the variants whose first compile compile_times measures: case 1 in each sensing mode, and
#: case 1 under the other laws (the overrides of configs/case1.yaml)
COMPILE_VARIANTS = {
    "case 1 (Theorem 1, observer)": [],
    "case 1, sensed": ["sensing.counts_per_revolution=4096", "actuator.torque_limit=60"],
    "case 1, sampled 1 kHz": ["sensing.counts_per_revolution=4096", "control.period=0.001"],
    "case 1, Theorem 2": ["controller.type=theorem2"],
    "case 1, Slotine-Li": ["controller.type=slotine_li"],
}


def compile_times() -> dict:
    """The first compile of a kernel variant with an empty cache, in a fresh process: the
    generated C of each of :data:`COMPILE_VARIANTS`, and numba's of case 1 (timed around the
    first ``simulate`` of a 1 ms run, which compiles; its 200 steps take well under 1 ms)."""
    code = """
import sys, time
import robtrack
sc = robtrack.load_scenario(sys.argv[1], ["simulation.t_final=0.001", *sys.argv[3:]])
system = robtrack.build_system(sc)
start = time.perf_counter()
result = robtrack.simulate(sc, system)
expected = "generated C" if sys.argv[2] == "c" else "numba"
assert result.trace.provenance["kernel"].startswith(expected)
print(time.perf_counter() - start)
"""
    out: dict = {"c": {}}

    def first_compile(backend: str, overrides: list[str]) -> float:
        with tempfile.TemporaryDirectory() as cache:
            done = subprocess.run([sys.executable, "-c", code, str(CASE1), backend, *overrides],
                                  check=True, capture_output=True, text=True, cwd=ROOT,
                                  env={**os.environ, "ROBTRACK_CACHE_DIR": cache,
                                       "ROBTRACK_KERNEL": backend})  # fmt: skip
        return float(done.stdout.strip().splitlines()[-1])

    for name, overrides in COMPILE_VARIANTS.items():
        out["c"][name] = first_compile("c", overrides)
    out["numba_case1_s"] = first_compile("numba", [])
    return out


def _sweep_file(folder: Path, seeds: int, **overrides) -> Path:
    path = folder / "sweep.yaml"
    body = {"name": "bench", "base": str(CASE1), "seeds": seeds}
    if overrides:
        body["overrides"] = overrides
    path.write_text(yaml.safe_dump(body))
    return path


def _compare(sweep: Path, out: Path, *flags: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "robtrack", "compare", str(sweep), "--out", str(out),
                    "-q", *flags], check=True, capture_output=True, cwd=ROOT)  # fmt: skip
    return time.perf_counter() - start


#: `robtrack compare` in a process that times its three phases: up to the first batch (the
#: sweep's expansion and the workers' start overlap its end), the batches, and after the last
#: (table, statistics, figures); and its own CPU apart from its workers'
_PHASED_COMPARE = """
import json, resource, sys, time
start = time.perf_counter()
import robtrack.batch as batch
from robtrack.cli import app
marks = {}
run_batches = batch._run_batches
def timed(*args, **kwargs):
    marks["first"] = time.perf_counter()
    run_batches(*args, **kwargs)
    marks["last"] = time.perf_counter()
batch._run_batches = timed
sys.argv = ["robtrack", "compare", *sys.argv[1:]]
try:
    app()
except SystemExit:
    pass
end = time.perf_counter()
own = resource.getrusage(resource.RUSAGE_SELF)
workers = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"before_batches_s": marks["first"] - start,
                  "batches_s": marks["last"] - marks["first"],
                  "after_batches_s": end - marks["last"],
                  "sweep_process_cpu_s": own.ru_utime + own.ru_stime,
                  "workers_cpu_s": workers.ru_utime + workers.ru_stime}))
"""


def monte_carlo(runs: int = 1000, workers: int = 2) -> dict:
    """`robtrack compare` of 1,000 case-1 seeds (20 s each) on 2 workers, without and with
    traces; the run without traces split into its phases and CPU (the sweep process's, the
    workers' beside their kernels'), and where a run's time goes (in-process, 30 runs)."""
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        sweep = _sweep_file(Path(tmp), runs)
        out["no_traces_s"] = _compare(sweep, Path(tmp) / "a", "--workers", str(workers),
                                      "--no-traces")  # fmt: skip
        out["shards_s"] = _compare(sweep, Path(tmp) / "s", "--workers", str(workers),
                                   "--no-traces", "--layout", "shards")  # fmt: skip
        shard_kernel = sum(float(r["wall_time_s"])
                           for r in read_csv(Path(tmp) / "s" / "summary.csv"))  # fmt: skip
        out["shards_fraction_of_kernel_bound"] = shard_kernel / workers / out["shards_s"]
        out["traces_s"] = _compare(sweep, Path(tmp) / "b", "--workers", str(workers))
        rows = read_csv(Path(tmp) / "a" / "summary.csv")
        kernel = sum(float(r["wall_time_s"]) for r in rows)
        out["kernel_time_total_s"] = kernel
        out["trace_bytes_per_run"] = statistics.median(
            p.stat().st_size for p in (Path(tmp) / "b" / "runs").glob("*/trace.h5"))  # fmt: skip
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", _PHASED_COMPARE, str(sweep), "--out",
                               str(Path(tmp) / "c"), "-q", "--workers", str(workers),
                               "--no-traces"], check=True, capture_output=True, text=True,
                              cwd=ROOT)  # fmt: skip
        wall = time.perf_counter() - start
        phases = json.loads(done.stdout.strip().splitlines()[-1])
        kernel_c = sum(float(r["wall_time_s"]) for r in read_csv(Path(tmp) / "c" / "summary.csv"))
        phases.update(wall_s=wall, kernel_time_total_s=kernel_c,
                      kernel_bound_s=kernel_c / workers,
                      fraction_of_kernel_bound=kernel_c / workers / wall,
                      workers_cpu_beside_kernels_per_run_ms=(phases["workers_cpu_s"] - kernel_c)
                      / runs * 1e3)  # fmt: skip
        out["phased"] = phases
    out["kernel_bound_s"] = kernel / workers
    out["fraction_of_kernel_bound"] = kernel / workers / out["no_traces_s"]
    out["per_run"] = per_run_overhead()
    out["batch_vs_per_run"] = batch_overhead()
    out["worker_start_s"] = _worker_start()
    return out


def tuning_kernel_share(workers: int = 2) -> dict:
    """A tuning study as the report runs one (Theorem 1 on case 1 at 150 N·m, 3 training seeds,
    ideal horizons 10 → 20 s, 24 trials) on ``workers`` workers: its wall time against its
    kernel-bound time (the trials' kernel time, robtrack's own measure, over the workers)."""
    from robtrack.batch import worker_pool
    from robtrack.tuning import TuneSettings, tune

    settings = TuneSettings(law="theorem1", trials=24, seeds=3, torque_budget=150.0,
                            variation_budget=500.0, workers=workers,
                            horizons=(10.0, 20.0))  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        # on a pool opened and warmed first, as the report's studies run: the time is the
        # study's own, not the workers' start-up (about a second each, spawned)
        with worker_pool("local", None, workers) as pool:
            tune(CASE1, settings, Path(tmp) / "warm", progress=False, stop_after=1, pool=pool)
            start = time.perf_counter()
            study = tune(CASE1, settings, Path(tmp) / "study", progress=False, pool=pool)
            wall = time.perf_counter() - start
        shared = _studies_at_once(settings, Path(tmp), workers)
    bound = study["kernel_seconds"] / workers
    return {
        "trials": study["trials_complete"],
        "wall_s": wall,
        "kernel_seconds": study["kernel_seconds"],
        "kernel_bound_s": bound,
        "fraction_of_kernel_bound": bound / wall,
        "simulated_seconds": study["fidelity"]["simulated_seconds"],
        "shared_pool": shared,
    }


def _studies_at_once(settings, folder: Path, workers: int, studies: int = 4) -> dict:
    """The same study with ``studies`` sampler seeds, tuned as the report tunes them: on one
    pool of ``workers``, :data:`robtrack.comparison.STUDIES_AT_ONCE` at a time."""
    from concurrent.futures import ThreadPoolExecutor
    from dataclasses import replace

    from robtrack.batch import worker_pool
    from robtrack.comparison import STUDIES_AT_ONCE
    from robtrack.tuning import tune

    variants = [replace(settings, sampler_seed=seed) for seed in range(studies)]
    with worker_pool("local", None, workers) as pool:
        tune(CASE1, variants[0], folder / "warm-pool", progress=False, stop_after=1, pool=pool)
        start = time.perf_counter()

        def one(variant):
            return tune(CASE1, variant, folder / f"s{variant.sampler_seed}", progress=False,
                        pool=pool)  # fmt: skip

        with ThreadPoolExecutor(STUDIES_AT_ONCE) as threads:
            found = list(threads.map(one, variants))
        wall = time.perf_counter() - start
    kernel = sum(s["kernel_seconds"] for s in found)
    return {"studies": studies, "at_once": STUDIES_AT_ONCE, "wall_s": wall,
            "kernel_seconds": kernel,
            "fraction_of_kernel_bound": kernel / workers / wall}  # fmt: skip


def per_run_overhead(runs: int = 30) -> dict:
    """Median seconds per case-1 run (20 s) of each part of a sweep run, in-process."""
    from robtrack.experiment import run_summary
    from robtrack.io import json_text, write_json, write_text
    from robtrack.sweep import load_sweep

    parts: dict[str, list[float]] = {k: [] for k in ("validate", "build_system", "kernel",
                                                     "simulate_rest", "scenario_yaml", "metrics",
                                                     "folder_writes")}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        _, specs = load_sweep(_sweep_file(Path(tmp), runs + 1))
        robtrack.simulate(specs[0].scenario)
        for spec in specs[1:]:
            t0 = time.perf_counter()
            sc = spec.scenario
            t1 = time.perf_counter()
            system = robtrack.build_system(sc)
            t2 = time.perf_counter()
            result = robtrack.simulate(sc, system, scenario_yaml=False)
            t3 = time.perf_counter()
            text = sc.to_yaml()
            t4 = time.perf_counter()
            summary = run_summary(result, sc)
            t5 = time.perf_counter()
            folder = Path(tmp) / spec.run_id
            write_text(folder / "scenario.yaml", text)
            write_json(folder / "summary.json", summary)
            json_text(summary)
            t6 = time.perf_counter()
            for key, value in zip(parts, (t1 - t0, t2 - t1, result.wall_time_s,
                                          t3 - t2 - result.wall_time_s, t4 - t3, t5 - t4,
                                          t6 - t5), strict=True):  # fmt: skip
                parts[key].append(value)
    return {key: statistics.median(values) for key, values in parts.items()}


def batch_overhead(runs: int = 40) -> dict:
    """A worker's batch of case-1 runs (20 s, no trace) in-process, by batch evaluation
    (``execute_batch``: one compiled call, summaries in C) and one by one with traces
    (``execute_run``: the kernel, then the metrics in Python): each one's time per run beside
    the kernels' own [s]."""
    from robtrack.batch import RunTask, execute_batch, execute_run

    tree = yaml.safe_load(CASE1.read_text())

    def task(seed: int) -> RunTask:
        return RunTask(f"r{seed}", tree, (("switching.seed", seed),), f"bench/r{seed}",
                       "bench", "", None, False)  # fmt: skip

    execute_batch([task(0)])
    tasks = [task(seed) for seed in range(1, runs + 1)]
    out = {}
    for name, run_all in (("batch", execute_batch),
                          ("one_by_one", lambda ts: [execute_run(t) for t in ts])):  # fmt: skip
        start = time.perf_counter()
        rows = run_all(tasks)
        wall = time.perf_counter() - start
        kernel = sum(row["summary"]["wall_time_s"] for row in rows)
        out[name] = (wall - kernel) / runs
    return out


def _worker_start() -> float:
    """Seconds for a fresh process to import robtrack and load case 1's compiled kernel."""
    code = (f"import robtrack; sc = robtrack.load_scenario({str(CASE1)!r}, "
            "['simulation.t_final=0.001']); robtrack.simulate(sc)")  # fmt: skip
    times = []
    for _ in range(3):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def files_under(folder: Path) -> int:
    return sum(len(names) for _, _, names in os.walk(folder))


def shards_100k(runs: int = 100_000, t_final: float = 1.0) -> dict:
    """A sharded sweep of 100,000 case-1 runs of 1 s on 2 workers: SIGKILLed after about a
    third, resumed, and the files it leaves counted."""
    from robtrack.shards import ShardStore

    with tempfile.TemporaryDirectory() as tmp:
        sweep = _sweep_file(Path(tmp), runs, **{"simulation.t_final": t_final})
        out = Path(tmp) / "out"
        command = [sys.executable, "-m", "robtrack", "compare", str(sweep), "--out", str(out),
                   "--workers", "2", "-q"]  # fmt: skip
        start = time.perf_counter()
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True, cwd=ROOT)  # fmt: skip
        store = ShardStore(out)
        while proc.poll() is None and len(store.finished()) < runs // 3:
            time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        killed_at = time.perf_counter() - start
        finished = len(store.finished())
        start = time.perf_counter()
        resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True,
                                 cwd=ROOT)  # fmt: skip
        resume_s = time.perf_counter() - start
        rows = read_csv(out / "summary.csv") if resumed.returncode == 0 else []
        return {
            "runs": runs, "t_final_s": t_final, "killed_after_s": killed_at,
            "finished_at_kill": finished, "resume_s": resume_s,
            "resume_exit": resumed.returncode, "rows": len(rows),
            "ok": sum(r["status"] == "ok" for r in rows),
            "distinct_run_ids": len({r["run_id"] for r in rows}),
            "files": files_under(out), "shards": len(list((out / "shards").glob("*.h5"))),
            "bytes": sum(p.stat().st_size for p in out.rglob("*") if p.is_file()),
            "last_line": (resumed.stdout + resumed.stderr).strip().splitlines()[-1:],
        }  # fmt: skip


def dask_vs_local(runs: int = 10_000, t_final: float = 1.0) -> dict:
    """The same 10,000-run sweep (case 1, 1 s runs, shard layout) on the local pool and on a
    Dask LocalCluster of 2 single-threaded worker processes."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return {"skipped": "dask.distributed not installed (pip install 'robtrack[dask]')"}
    out: dict = {"runs": runs, "t_final_s": t_final}
    with tempfile.TemporaryDirectory() as tmp:
        sweep = _sweep_file(Path(tmp), runs, **{"simulation.t_final": t_final})
        for name, flags in (("local", ()), ("dask", ("--executor", "dask"))):
            out[f"{name}_s"] = _compare(sweep, Path(tmp) / name, "--workers", "2",
                                        "--no-traces", *flags)  # fmt: skip
        rows = read_csv(Path(tmp) / "local" / "summary.csv")
        out["kernel_time_total_s"] = sum(float(r["wall_time_s"]) for r in rows)
        out["running_cluster"] = _on_running_cluster(sweep, Path(tmp) / "running")
    out["dask_overhead"] = out["dask_s"] / out["local_s"] - 1.0
    return out


def _on_running_cluster(sweep: Path, folder: Path) -> dict:
    """The sweep on a LocalCluster started beforehand (as a cluster's is), with Dask's task
    stream: how much of the sweep's time the workers spent computing, and what the scheduler
    left idle between the tasks (batches)."""
    from dask.distributed import Client, LocalCluster, get_task_stream

    from robtrack.batch import run_sweep
    from robtrack.sweep import load_sweep

    start = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)  # fmt: skip
    client = Client(cluster)
    cluster_start = time.perf_counter() - start
    try:
        spec, runs = load_sweep(sweep)
        begin = time.time()
        with get_task_stream(client) as stream:
            run_sweep(spec, runs, folder, workers=2, keep_traces=False, executor="dask",
                      scheduler=cluster.scheduler_address, progress=False,
                      figures=False)  # fmt: skip
        wall = time.time() - begin
        busy: dict[str, float] = {}
        for task in stream.data:
            for part in task["startstops"]:
                busy[task["worker"]] = busy.get(task["worker"], 0.0) + part["stop"] - part["start"]
        # from the first task's start to the last one's end: the time the scheduler hands out
        span = max(p["stop"] for t in stream.data for p in t["startstops"]) - min(
            p["start"] for t in stream.data for p in t["startstops"])  # fmt: skip
    finally:
        client.close()
        cluster.close()
    computing = statistics.fmean(busy.values())
    return {"cluster_start_s": cluster_start, "wall_s": wall, "tasks": len(stream.data),
            "tasks_span_s": span, "worker_busy_s": computing,
            "idle_share": 1.0 - computing / span}  # fmt: skip
