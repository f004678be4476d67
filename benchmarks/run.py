"""robtrack's benchmarks: `make bench`. Prints one table and writes benchmarks/results.json.

Everything is measured in this one process run (subprocesses for the command-line figures), on
whatever machine runs it; medians over repetitions. Long horizons live here, not in the tests.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import robtrack

sys.path.insert(0, str(Path(__file__).resolve().parent))
from hostile import refusal_cpu
from reference_loop import CaseOne, rk4
from scale import (
    backends_agree,
    compile_times,
    dask_vs_local,
    kernel_vs_c,
    kernel_vs_lean,
    monte_carlo,
    shards_100k,
    tuning_kernel_share,
)

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "configs" / "case1.yaml"
COMPARE_HORIZON = 1.0  # [s] horizon of the side-by-side comparisons (the Python loops are slow)
#: [s] horizon of the PUMA loop with pinocchio from Python (about 700 RK4 steps per second)
CHAIN_COMPARE_HORIZON = 0.5
SOLVER_TIME_LIMIT = 120.0  # [s] a solve_ivp configuration still running then is reported as such


def median_time(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def scenario(*overrides: str):
    return robtrack.load_scenario(CASE1, list(overrides))


def kernel_rate(*overrides: str, repeat: int = 5) -> dict:
    sc = scenario(*overrides)
    robtrack.simulate(sc)  # compile or load the cache
    walls = [robtrack.simulate(sc).wall_time_s for _ in range(repeat)]
    res = robtrack.simulate(sc)
    wall = statistics.median(walls)
    return {"steps": res.steps, "wall_s": wall, "steps_per_s": res.steps / wall}


def cli_time(*args: str, env: dict | None = None, repeat: int = 3) -> float:
    def once():
        subprocess.run(
            [sys.executable, "-m", "robtrack", *args],
            check=True,
            capture_output=True,
            env={**os.environ, **(env or {})},
            cwd=ROOT,
        )

    return median_time(once, repeat)[0]


def comparisons() -> list[dict]:
    """robtrack vs a numpy RK4 loop and solve_ivp on the same case 1 loop, same horizon."""
    horizon = COMPARE_HORIZON
    sc = scenario(f"simulation.t_final={horizon}")
    system = robtrack.build_system(sc)
    dt = sc.simulation.dt
    sw = system.switching
    switch_times, switch_loads = sw.switching_times(dt), sw.switch_loads
    grid = np.round(np.arange(0, horizon + 1e-12, 1e-3), 12)

    ref_sc = scenario(f"simulation.t_final={horizon}", "simulation.dt=2.5e-5")
    ref = robtrack.simulate(ref_sc).trace
    ref_e = ref.e

    def deviation(times, e):
        idx = np.searchsorted(ref.time, times - 1e-9)
        return float(np.abs(e - ref_e[idx]).max())

    rows = []
    robtrack.simulate(sc)
    t_rt, res = median_time(lambda: robtrack.simulate(sc), 5)
    rows.append(
        {
            "method": "robtrack RK4 (numba)",
            "wall_s": t_rt,  # all of simulate(): packing, kernel, unpacking
            "evaluations": 4 * res.steps,
            "max_dev_rad": deviation(res.trace.time, res.trace.e),
        }
    )

    loop = CaseOne(switch_times, switch_loads, eps=sc.observer.eps)
    t_np, (times, errors, steps) = median_time(lambda: rk4(loop, horizon, dt), 3)
    rows.append(
        {
            "method": "numpy RK4 loop",
            "wall_s": t_np,
            "evaluations": 4 * steps,
            "max_dev_rad": deviation(times, errors),
        }
    )

    for method, tol in (
        ("RK45", "default"),
        ("RK45", "tight"),
        ("LSODA", "default"),
        ("LSODA", "tight"),
    ):
        # default tolerances finish in seconds: median of 3; the tight ones once, time-limited
        repeats = [
            _timed_solve_ivp(loop, horizon, grid, method, tol)
            for _ in range(3 if tol == "default" else 1)
        ]
        row = sorted(repeats, key=lambda r: r["wall_s"])[len(repeats) // 2]
        if "e" in row:
            row["max_dev_rad"] = deviation(np.asarray(row.pop("t")), np.asarray(row.pop("e")))
        rows.append(row)
    base = rows[0]["wall_s"]
    for row in rows:
        row["ratio_vs_robtrack"] = row["wall_s"] / base
    return rows


def _solve_ivp_worker(loop, horizon, grid, method, tol, queue) -> None:
    kw = {} if tol == "default" else {"rtol": 1e-8, "atol": 1e-10}
    start = time.perf_counter()
    sol = solve_ivp(loop.rhs, (0, horizon), loop.x0(), method=method, t_eval=grid, **kw)
    wall = time.perf_counter() - start
    e = sol.y[0:2].T - np.array([loop.desired(t)[0] for t in sol.t])
    queue.put(
        {
            "wall_s": wall,
            "evaluations": int(sol.nfev),
            "t": sol.t.tolist(),
            "e": e.tolist(),
            "status": sol.message,
        }
    )


def _timed_solve_ivp(loop, horizon, grid, method, tol) -> dict:
    """One solve_ivp run in a child process, abandoned after SOLVER_TIME_LIMIT seconds."""
    import multiprocessing as mp

    queue = mp.Queue()
    proc = mp.Process(target=_solve_ivp_worker, args=(loop, horizon, grid, method, tol, queue))
    proc.start()
    proc.join(SOLVER_TIME_LIMIT)
    name = f"solve_ivp {method} ({tol} tol)"
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return {
            "method": name,
            "wall_s": float("inf"),
            "evaluations": -1,
            "max_dev_rad": float("nan"),
            "status": f"not finished after {SOLVER_TIME_LIMIT:g} s",
        }
    return {"method": name, **queue.get()}


def scaling() -> dict:
    out: dict = {"horizon": [], "dt": [], "joints": []}
    for horizon in (5, 20, 80):
        out["horizon"].append(
            {"t_final": horizon, **kernel_rate(f"simulation.t_final={horizon}", repeat=3)}
        )
    for dt in (1e-4, 2e-4, 5e-4):
        out["dt"].append(
            {"dt": dt, **kernel_rate(f"simulation.dt={dt}", "simulation.record_dt=1e-3", repeat=3)}
        )
    for n in (2, 4, 8):
        tree = robtrack.scenario.read_yaml(CASE1)
        tree["robot"] = {
            "model": "point_masses",
            "loads": [
                {"masses": [1.0 + 0.1 * j for j in range(n)], "alpha": [0.5, 0.1, 0.05] * n},
                {"masses": [2.0 + 0.1 * j for j in range(n)], "alpha": [1.0, 0.2, 0.1] * n},
            ],
        }
        tree["initial"] = {"q": [0.3] * n}
        tree["trajectory"] = {
            "joints": [{"terms": [{"amplitude": 0.5, "frequency": 1.0 + j}]} for j in range(n)]
        }
        tree["controller"].update({"kp": [12.0] * n, "kv": [12.0] * n, "P": "solve"})
        sc = robtrack.scenario_from_dict(tree)
        robtrack.simulate(sc)
        walls = [robtrack.simulate(sc).wall_time_s for _ in range(3)]
        wall = statistics.median(walls)
        out["joints"].append(
            {
                "n": n,
                "steps": sc.simulation.n_steps,
                "wall_s": wall,
                "steps_per_s": sc.simulation.n_steps / wall,
            }
        )
    return out


def end_to_end() -> dict:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "robtrack", "run", str(CASE1), "--no-plots", "--out", out],
            check=True,
            capture_output=True,
            env={**os.environ, "ROBTRACK_CACHE_DIR": cache},
        )
        first = time.perf_counter() - start
        warm = cli_time(
            "run", str(CASE1), "--no-plots", "--out", out, env={"ROBTRACK_CACHE_DIR": cache}
        )
        with_plots = cli_time(
            "run", str(CASE1), "--out", out, env={"ROBTRACK_CACHE_DIR": cache}, repeat=1
        )
    help_time = cli_time("--help")
    # where a warm run's time goes, measured in-process
    imports = cli_time_python("import robtrack.simulation, robtrack.compiled.kernel, robtrack.io")
    sc = scenario()
    res = robtrack.simulate(sc)
    with tempfile.TemporaryDirectory() as out:
        t_h5, _ = median_time(lambda: robtrack.write_trace(Path(out) / "trace.h5", res.trace), 3)
        from robtrack.plots import plot_run

        t_plots, _ = median_time(lambda: plot_run(res.trace, Path(out) / "figures", "case1"), 1)
    t_build, _ = median_time(lambda: robtrack.build_system(sc), 3)
    return {
        "first_run_s": first,
        "warm_run_no_plots_s": warm,
        "warm_run_with_plots_s": with_plots,
        "help_s": help_time,
        "profile": {
            "imports_s": imports,
            "build_system_s": t_build,
            "kernel_s": res.wall_time_s,
            "write_trace_s": t_h5,
            "figures_s": t_plots,
        },
    }


def long_run_figures() -> dict:
    """A 1,200 s run (case 1 at ε = 0.0005, which survives it; 1.2 M recorded samples): its
    figures against its simulation, in one process (the first figure pays matplotlib's
    import, as a CLI run does)."""
    from robtrack.plots import plot_run

    sc = scenario("simulation.t_final=1200", "observer.eps=0.0005")
    res = robtrack.simulate(sc)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        plot_run(res.trace, Path(out) / "figures", "long")
        figures = time.perf_counter() - start
    return {"t_final_s": 1200.0, "samples": int(res.trace.time.size),
            "simulation_s": res.wall_time_s, "figures_s": figures,
            "figures_over_simulation": figures / res.wall_time_s}  # fmt: skip


def serial_chains() -> dict:
    """The 6-joint PUMA and 7-joint Panda closed loops (Theorem 1, observer): robtrack's kernel,
    the same loop with pinocchio from Python (benchmarks/chain_loop.py) side by side, and the
    first compile of the n-joint kernel variants with an empty cache."""
    from chain_evaluations import per_evaluation_us
    from chain_loop import PinocchioLoop
    from robtrack.compiled import chain_code

    def both_codes(sc) -> dict:
        """The run with the chain's generated C and with the generic model, alternating."""
        walls: dict[str, list[float]] = {"c": [], "numba": []}
        for code in walls:  # compile both before timing
            with _environment(chain_code.ENVIRONMENT, code):
                robtrack.simulate(sc)
        errors = {}
        for _ in range(3):
            for code in walls:
                with _environment(chain_code.ENVIRONMENT, code):
                    result = robtrack.simulate(sc)
                walls[code].append(result.wall_time_s)
                errors[code] = result.trace.e
        wall, generic = statistics.median(walls["c"]), statistics.median(walls["numba"])
        # the best as well: this shared machine has slow spells that a median of 3 can catch
        return {"steps": sc.simulation.n_steps, "wall_s": wall,
                "steps_per_s": sc.simulation.n_steps / wall,
                "steps_per_s_best": sc.simulation.n_steps / min(walls["c"]),
                "generic_steps_per_s": sc.simulation.n_steps / generic,
                "speedup_vs_generic": generic / wall,
                "max_dev_vs_generic_rad":
                    float(np.abs(errors["c"] - errors["numba"]).max())}  # fmt: skip

    out: dict = {}
    for name in ("puma560", "panda"):
        sc = robtrack.load_scenario(ROOT / "configs" / f"{name}.yaml")
        out[name] = {**both_codes(sc), "evaluation_us": per_evaluation_us(sc.robot.chain)}
    # the baselines whose laws use C(q, q̇) or the full regressor W
    out["puma560_baselines"] = {
        law: both_codes(robtrack.load_scenario(ROOT / "configs" / "puma560.yaml",
                                               [f"controller.type={law}"]))
        for law in ("computed_torque", "slotine_li")
    }  # fmt: skip
    horizon = CHAIN_COMPARE_HORIZON
    sc = robtrack.load_scenario(ROOT / "configs" / "puma560.yaml",
                                [f"simulation.t_final={horizon}"])  # fmt: skip
    system = robtrack.build_system(sc)
    result = robtrack.simulate(sc, system)
    loop = PinocchioLoop(sc, system)
    start = time.perf_counter()
    _, errors, steps = rk4(loop, horizon, sc.simulation.dt, sc.simulation.record_dt)
    pin_wall = time.perf_counter() - start
    out["pinocchio_python_loop"] = {
        "horizon_s": horizon, "steps": steps, "wall_s": pin_wall, "steps_per_s": steps / pin_wall,
        "robtrack_speedup": out["puma560"]["steps_per_s"] / (steps / pin_wall),
        "max_dev_rad": float(np.abs(errors - result.trace.e).max()),
    }  # fmt: skip
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "robtrack", "run", str(ROOT / "configs" /
                        "puma560.yaml"), "--no-plots", "--out", tmp, "--set",
                        "simulation.t_final=0.01"], check=True, capture_output=True,
                       env={**os.environ, "ROBTRACK_CACHE_DIR": cache})  # fmt: skip
        out["first_run_compiling_s"] = time.perf_counter() - start
    return out


@contextlib.contextmanager
def _environment(name: str, value: str):
    """The environment variable ``name`` set to ``value`` for a while."""
    saved = os.environ.get(name)
    os.environ[name] = value
    try:
        yield
    finally:
        if saved is None:
            del os.environ[name]
        else:
            os.environ[name] = saved


def cli_time_python(code: str) -> float:
    def once():
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)

    return median_time(once, 3)[0]


def sweep_scaling() -> list[dict]:
    """`robtrack compare` on case 1 seeds (20 s, dt = 2e-4, traces off): runs × workers."""
    import yaml

    rows = []
    for n_runs, workers in ((100, 2), (100, 1), (25, 2)):
        with tempfile.TemporaryDirectory() as tmp:
            sweep = Path(tmp) / "sweep.yaml"
            sweep.write_text(yaml.safe_dump({"name": "bench", "base": str(CASE1), "seeds": n_runs}))
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "robtrack", "compare", str(sweep), "--out",
                            str(Path(tmp) / "out"), "--no-traces", "--workers", str(workers)],
                           check=True, capture_output=True, cwd=ROOT)  # fmt: skip
            wall = time.perf_counter() - start
        rows.append({"runs": n_runs, "workers": workers, "wall_s": wall,
                     "aggregate_steps_per_s": n_runs * 100_000 / wall})  # fmt: skip
    return rows


SENSING_VARIANTS = {
    "ideal": (),
    "encoder_4096_continuous": ("sensing.counts_per_revolution=4096",),
    "sampled_1khz_encoder_4096_noise": (
        "control.period=0.001",
        "sensing.counts_per_revolution=4096",
        "sensing.noise_std=1e-4",
    ),
}


def sensing_speed(repeat: int = 7) -> dict:
    """Case 1 with realistic sensing and 1 kHz sampled control against the ideal loop, the runs
    interleaved so that a slow moment of the machine hits every variant alike."""
    scenarios = {name: scenario(*sets) for name, sets in SENSING_VARIANTS.items()}
    for sc in scenarios.values():
        robtrack.simulate(sc)  # compile or load the cache
    walls: dict[str, list[float]] = {name: [] for name in scenarios}
    steps = {}
    for _ in range(repeat):
        for name, sc in scenarios.items():
            result = robtrack.simulate(sc)
            walls[name].append(result.wall_time_s)
            steps[name] = result.steps
    rates = {name: steps[name] / statistics.median(w) for name, w in walls.items()}
    return {name: {"steps_per_s": rate, "vs_ideal": rate / rates["ideal"],
                   "overrides": list(SENSING_VARIANTS[name])}
            for name, rate in rates.items()}  # fmt: skip


def step(label: str, measure):
    """Run one part of the benchmark, saying so first (the whole takes about ten minutes)."""
    start = time.perf_counter()
    print(f"bench: {label} ...", file=sys.stderr, flush=True)
    value = measure()
    print(f"bench: {label} done in {time.perf_counter() - start:.0f} s", file=sys.stderr,
          flush=True)  # fmt: skip
    return value


def main() -> None:
    results = {
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
        },
        "robtrack_version": robtrack.__version__,
        "kernel_case1_20s": step("kernel, case 1, 20 s", kernel_rate),
        "kernel_vs_c": step("kernel against the C loop, case 1, 20 s", kernel_vs_c),
        "kernel_vs_lean": step("kernel against the lean hand loop, case 1, 100 s", kernel_vs_lean),
        "compile_times": step("first compile of a kernel variant, C and numba", compile_times),
        "backends_agree": step(
            "every shipped config in the C and the numba kernel", backends_agree
        ),
        "comparisons_horizon_s": COMPARE_HORIZON,
        "comparisons": step("against numpy and solve_ivp", comparisons),
        "scaling": step("scaling with horizon, step and joints", scaling),
        "serial_chains": step("serial chains (PUMA 560, Panda) and pinocchio", serial_chains),
        "sensing": step("realistic sensing and sampled control", sensing_speed),
        "end_to_end": step("end to end (CLI, files, figures)", end_to_end),
        "long_run_figures": step(
            "a 1,200 s run's figures against its simulation", long_run_figures
        ),
        "sweeps": step("sweeps on 1 and 2 workers", sweep_scaling),
        "monte_carlo": step("1,000-seed Monte Carlo on 2 workers (about 3 min)", monte_carlo),
        "tuning": step(
            "a tuning study against its kernel-bound time, alone and 4 on one pool (about 1 min)",
            tuning_kernel_share,
        ),
        "dask": step("10,000 runs on Dask and on the local pool (about 3 min)", dask_vs_local),
        "shards_100k": step(
            "100,000-run sharded sweep, killed and resumed (about 10 min)", shards_100k
        ),
        "refusal": step("CPU time of refusing invalid input from the shell", refusal_cpu),
    }
    k = results["kernel_case1_20s"]
    print(
        f"robtrack kernel, case 1, 20 s: {k['steps']} steps in {k['wall_s']:.3f} s = "
        f"{k['steps_per_s'] / 1e6:.2f} M RK4 steps/s"
    )
    print(
        f"\nSame closed loop over {COMPARE_HORIZON:g} s "
        "(accuracy: max |e - e_ref|, ref = robtrack at dt = 2.5e-5)"
    )
    print(
        f"{'method':34s} {'wall [s]':>9s} {'x robtrack':>10s} {'RHS evals':>10s} "
        f"{'max dev [rad]':>14s}"
    )
    for row in results["comparisons"]:
        print(
            f"{row['method']:34s} {row['wall_s']:9.3f} {row['ratio_vs_robtrack']:10.1f} "
            f"{row['evaluations']:10d} {row['max_dev_rad']:14.3e}  {row.get('status', '')}"
        )
    s = results["scaling"]
    print(
        "\nScaling: "
        + "; ".join(f"t_final {r['t_final']} s: {r['wall_s']:.3f} s" for r in s["horizon"])
    )
    print(
        "         "
        + "; ".join(f"dt {r['dt']:g}: {r['steps_per_s'] / 1e6:.2f} M steps/s" for r in s["dt"])
    )
    print(
        "         "
        + "; ".join(f"n = {r['n']}: {r['steps_per_s'] / 1e6:.2f} M steps/s" for r in s["joints"])
    )
    c = results["serial_chains"]
    pin_loop = c["pinocchio_python_loop"]
    print(
        "\nSerial chains (Theorem 1, observer): PUMA 560 "
        f"{c['puma560']['steps_per_s'] / 1e3:.0f} k steps/s median, "
        f"{c['puma560']['steps_per_s_best'] / 1e3:.0f} k best "
        f"(generic model {c['puma560']['generic_steps_per_s'] / 1e3:.0f} k), "
        f"Panda {c['panda']['steps_per_s'] / 1e3:.0f} k steps/s "
        f"(generic {c['panda']['generic_steps_per_s'] / 1e3:.0f} k); PUMA baselines "
        + ", ".join(
            f"{law} {row['steps_per_s'] / 1e3:.0f} k (generic "
            f"{row['generic_steps_per_s'] / 1e3:.0f} k)"
            for law, row in c["puma560_baselines"].items()
        )
        + "; the PUMA loop with "
        f"pinocchio from Python {pin_loop['steps_per_s']:.0f} steps/s "
        f"(robtrack {pin_loop['robtrack_speedup']:.0f}x, max |e - e_pin| = "
        f"{pin_loop['max_dev_rad']:.1e} rad over {pin_loop['horizon_s']:g} s); first PUMA run "
        f"with an empty cache (compiling) {c['first_run_compiling_s']:.1f} s"
    )
    rates = [f"{name} {row['steps_per_s'] / 1e6:.2f} M steps/s ({row['vs_ideal']:.2f}x)"
             for name, row in results["sensing"].items()]  # fmt: skip
    print("\nSensing (case 1, 20 s): " + "; ".join(rates))
    e = results["end_to_end"]
    print(
        f"\nEnd to end: first run (compiling) {e['first_run_s']:.1f} s; warm `run --no-plots` "
        f"{e['warm_run_no_plots_s']:.2f} s; with figures {e['warm_run_with_plots_s']:.2f} s; "
        f"`--help` {e['help_s']:.2f} s"
    )
    print("Warm run profile: " + ", ".join(f"{k} {v:.3f} s" for k, v in e["profile"].items()))
    lf = results["long_run_figures"]
    print(
        f"A 1,200 s run ({lf['samples']} samples): simulation {lf['simulation_s']:.2f} s, "
        f"figures {lf['figures_s']:.2f} s ({lf['figures_over_simulation']:.2f}x)"
    )
    for row in results["sweeps"]:
        print(
            f"Sweep: {row['runs']} case-1 runs (20 s, traces off) on {row['workers']} worker(s): "
            f"{row['wall_s']:.1f} s, aggregate {row['aggregate_steps_per_s'] / 1e6:.2f} M steps/s"
        )
    kc = results["kernel_vs_c"]
    if "skipped" in kc:
        print(f"\nKernel vs C: skipped ({kc['skipped']})")
    else:
        print(f"\nKernel vs C (case 1, 20 s, best of {7}): robtrack "
              f"{kc['kernel_steps_per_s_best'] / 1e6:.2f} M steps/s, C "
              f"{kc['c_steps_per_s_best'] / 1e6:.2f} M steps/s: {kc['ratio_best']:.2f}x C "
              f"(medians {kc['ratio_median']:.2f}x); max |e_C - e| = "
              f"{kc['max_abs_e_difference_rad']:.1e} rad; the numba kernel "
              f"{kc['numba_steps_per_s_best'] / 1e6:.2f} M steps/s ({kc['numba_ratio_best']:.2f}x C"
              f", trace bit-equal: {kc['numba_trace_bit_equal']}); robtrack's kernel: "
              f"{kc['kernel']}")  # fmt: skip
    kl = results["kernel_vs_lean"]
    if "skipped" in kl:
        print(f"Kernel vs the lean loop: skipped ({kl['skipped']})")
    else:
        print(f"Kernel vs the lean loop (case 1, {kl['horizon_s']:g} s, best of 5): robtrack "
              f"{kl['kernel_steps_per_s_best'] / 1e6:.2f} M steps/s, lean loop "
              f"{kl['lean_steps_per_s_best'] / 1e6:.2f} M steps/s: {kl['ratio_best']:.2f}x "
              f"(medians {kl['ratio_median']:.2f}x)")  # fmt: skip
    agree = results["backends_agree"]
    print("Generated C against numba, every shipped config over 2 s: "
          + "; ".join(f"{name} {'bit-equal' if row['bit_equal'] else row['max_difference']}"
                      for name, row in agree.items()))  # fmt: skip
    ct = results["compile_times"]
    print("First compile of a variant, empty cache: generated C "
          + "; ".join(f"{name} {seconds:.2f} s" for name, seconds in ct["c"].items())
          + f"; numba, case 1: {ct['numba_case1_s']:.1f} s")  # fmt: skip
    mc = results["monte_carlo"]
    print(f"Monte Carlo, 1,000 case-1 seeds on 2 workers: {mc['no_traces_s']:.1f} s without "
          f"traces, {mc['traces_s']:.1f} s with; kernel time {mc['kernel_time_total_s']:.1f} s; "
          f"{mc['fraction_of_kernel_bound']:.2f} of the kernel-bound {mc['kernel_bound_s']:.1f} s; "
          f"worker start {mc['worker_start_s']:.2f} s; per run: "
          + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in mc["per_run"].items()))  # fmt: skip
    bo = mc["batch_vs_per_run"]
    print(f"  the shard layout: {mc['shards_s']:.1f} s, "
          f"{mc['shards_fraction_of_kernel_bound']:.2f} of kernel-bound; a worker's batch "
          f"in-process, per run beside its kernel: batch evaluation {bo['batch'] * 1e3:.1f} ms, "
          f"one by one {bo['one_by_one'] * 1e3:.1f} ms")  # fmt: skip
    tu = results["tuning"]
    print(f"Tuning study (Theorem 1, {tu['trials']} trials × 3 seeds, 10 → 20 s, 2 workers): "
          f"{tu['wall_s']:.1f} s against its kernel-bound {tu['kernel_bound_s']:.1f} s: "
          f"{tu['fraction_of_kernel_bound']:.2f} of kernel-bound")  # fmt: skip
    sp = tu["shared_pool"]
    print(f"  {sp['studies']} such studies on one pool, {sp['at_once']} at a time (as the report "
          f"tunes): {sp['wall_s']:.1f} s, {sp['fraction_of_kernel_bound']:.2f} of "
          "kernel-bound")  # fmt: skip
    ph = mc["phased"]
    print(f"  again, phase by phase: {ph['wall_s']:.1f} s ({ph['fraction_of_kernel_bound']:.2f} "
          f"of kernel-bound): to the first batch {ph['before_batches_s']:.2f} s, batches "
          f"{ph['batches_s']:.1f} s, after the last {ph['after_batches_s']:.2f} s; sweep process "
          f"CPU {ph['sweep_process_cpu_s']:.1f} s; workers' CPU beside their kernels "
          f"{ph['workers_cpu_beside_kernels_per_run_ms']:.1f} ms per run")  # fmt: skip
    d = results["dask"]
    if "skipped" not in d:
        rc = d["running_cluster"]
        print(
            f"Dask: {d['runs']} runs of {d['t_final_s']:g} s: local pool {d['local_s']:.1f} s, "
            f"--executor dask {d['dask_s']:.1f} s ({d['dask_overhead'] * 100:+.1f} %, with "
            f"starting its LocalCluster); on a running cluster {rc['wall_s']:.1f} s, workers "
            f"busy {rc['worker_busy_s']:.1f} s ({rc['idle_share'] * 100:.1f} % idle, "
            f"{rc['tasks']} tasks); starting the cluster {rc['cluster_start_s']:.1f} s"
        )
    sh = results["shards_100k"]
    print(f"Shards: {sh['runs']} runs of {sh['t_final_s']:g} s, killed after "
          f"{sh['killed_after_s']:.0f} s ({sh['finished_at_kill']} finished), resumed in "
          f"{sh['resume_s']:.0f} s: {sh['rows']} rows ({sh['ok']} ok), {sh['files']} files, "
          f"{sh['shards']} shards, {sh['bytes'] / 1e6:.0f} MB")  # fmt: skip
    r = results["refusal"]
    print(f"Refusal (CPU, fresh process): validate of an invalid file "
          f"{r['validate_invalid_cpu_s']:.2f} s, run of it {r['run_invalid_cpu_s']:.2f} s; "
          f"validate of case 1 {r['validate_valid_cpu_s']:.2f} s; of 100,000 seeds "
          f"{r['validate_100000_seeds_cpu_s']:.2f} s")  # fmt: skip
    path = Path(__file__).resolve().parent / "results.json"
    path.write_text(json.dumps(results, indent=2, default=str) + "\n")
    print(f"\nwrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
