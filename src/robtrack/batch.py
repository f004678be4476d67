"""Running a sweep: parallel workers (local processes or a Dask cluster), resume, summaries.

In the folder layout each run writes ``runs/<run-id>/`` as ``robtrack run`` does (summary.json
last, atomically), plus ``curve.npy``, ‖e(t)‖ every 10 ms, for the envelope figure; in the shard
layout (big sweeps, :mod:`robtrack.shards`) the workers write nothing and the sweep process
stores each batch's summaries and curves as one shard. A run that fails or diverges is recorded
with its status and the others go on. ``resume=True`` skips runs already finished with the same
scenario hash. Workers receive the validated scenarios themselves (pickled), not YAML to parse.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robtrack import provenance
from robtrack.errors import DiskFullError
from robtrack.evaluation import curve_stride, error_curve
from robtrack.io import atomic_path, write_text
from robtrack.rows import comparison_table, summary_row, summary_stats, write_csv
from robtrack.shards import SHARD_THRESHOLD
from robtrack.stores import open_store
from robtrack.sweep import RunSpec, SweepFile, build_run_scenario

#: the envelope's sampling interval [s]
CURVE_DT = 0.01


@dataclass
class SweepOutcome:
    rows: list[dict[str, Any]]
    executed: int
    reused: int
    interrupted: bool
    out_dir: Path
    figures: list[Path]


@dataclass(frozen=True)
class RunTask:
    """One run as a worker receives it: the worker builds the run's scenario from the base
    tree (one object per sweep, so a pickled batch carries it once) and the run's overrides."""

    run_id: str
    base_tree: dict[str, Any]
    applied: tuple[tuple[str, Any], ...]
    name: str
    where: str
    scenario_hash: str
    #: the run's folder (folder layout), or None: results come back in memory (shard layout)
    run_dir: str | None
    keep_trace: bool
    overrides: tuple[str, ...] = ()
    command: tuple[str, ...] | None = None


def execute_batch(tasks: Sequence[RunTask]) -> list[dict[str, Any]]:
    """Run tasks here. Top-level so that worker processes and Dask can import it; the compiled
    kernel stays loaded across the batch.

    Every task that keeps no trace.h5 is run by batch evaluation (:mod:`robtrack.evaluation`:
    the batch's runs in one compiled call, their summaries and curves computed there), and its
    folder, in the folder layout, written from that; the others run one by one
    (:func:`execute_run`). Either way each comes back as the same row."""
    from robtrack.simulation import build_system, reseeded_system
    from robtrack.sweep import reseeded

    rows: list[dict[str, Any] | None] = [None] * len(tasks)
    batched: list[tuple[int, RunTask, Any, Any]] = []
    # runs that differ only in their seed (a sweep cell's, a trial's) share one validated
    # scenario and system: each run's are the cell's with its seed's switching and noise
    cells: dict[tuple[int, str], tuple[Any, Any]] = {}
    for i, task in enumerate(tasks):
        if task.run_dir is not None and task.keep_trace:
            rows[i] = execute_run(task)
            continue
        row = _empty_row(task)
        try:
            key = _cell_key(task)
            if key is not None and key in cells:
                cell, cell_system = cells[key]
                scenario = reseeded(cell, task.name, task.applied[-1][1])
                system = reseeded_system(cell_system, scenario)
            else:
                scenario = build_run_scenario(task.base_tree, task.applied, task.name,
                                              task.where)  # fmt: skip
                system = build_system(scenario)
                if key is not None:
                    cells[key] = (scenario, system)
            batched.append((i, task, scenario, system))
        except Exception as exc:  # recorded in the row, as execute_run does
            _record_failure(row, exc)
            rows[i] = row
    if batched:
        for i, row in zip([b[0] for b in batched], _execute_batched(batched), strict=True):
            rows[i] = row
    return rows  # type: ignore[return-value]


def _cell_key(task: RunTask) -> tuple[int, str] | None:
    """What a task's run shares with the others of its cell (its base tree and every override
    but the last, its seed); None when its last override is not ``switching.seed``."""
    if not task.applied or task.applied[-1][0] != "switching.seed":
        return None
    if not isinstance(task.applied[-1][1], int) or isinstance(task.applied[-1][1], bool):
        return None
    return id(task.base_tree), json.dumps(task.applied[:-1], default=repr)


def _empty_row(task: RunTask) -> dict[str, Any]:
    return {"run_id": task.run_id, "scenario_hash": task.scenario_hash, "status": "error",
            "error": "", "summary": None, "summary_json": None, "curve": None}  # fmt: skip


def _record_failure(row: dict[str, Any], exc: BaseException) -> None:
    """A failed run's row: its message (a full disk is marked, the sweep stops on it)."""
    from robtrack.errors import InputError, disk_full_path

    if isinstance(exc, InputError):
        row["error"] = str(exc)
        return
    full = disk_full_path(exc)
    if full is not None:
        row["disk_full"] = full
        row["error"] = str(DiskFullError(full))
    else:
        row["error"] = f"{type(exc).__name__}: {exc}"


def _execute_batched(batched: list[tuple[int, RunTask, Any, Any]]) -> list[dict[str, Any]]:
    """The rows of tasks run by batch evaluation, in their order; a task whose folder cannot be
    written fails alone, a failure of the compiled call fails them all."""
    from robtrack.evaluation import evaluate_runs
    from robtrack.io import json_text

    tasks = [task for _, task, _, _ in batched]
    rows = [_empty_row(task) for task in tasks]
    scenarios = [scenario for _, _, scenario, _ in batched]
    try:
        # a run's folder names its scenario.yaml in summary.json; a shard's runs write none
        yamls = [scenario.to_yaml() if task.run_dir is not None else ""
                 for task, scenario in zip(tasks, scenarios, strict=True)]  # fmt: skip
        found = evaluate_runs(
            scenarios, [system for *_, system in batched], [t.overrides for t in tasks],
            tasks[0].command,
            [{"run_id": t.run_id, "scenario_hash": t.scenario_hash} for t in tasks], yamls,
            curve_dt=None if all(t.run_dir is None and not t.keep_trace for t in tasks)
            else CURVE_DT,
        )  # fmt: skip
    except Exception as exc:  # a failing batch must not stop the sweep
        for row in rows:
            _record_failure(row, exc)
        return rows
    for row, task, yaml_text, evaluated in zip(rows, tasks, yamls, found, strict=True):
        try:
            summary = evaluated.summary
            if task.run_dir is not None:
                _write_run_folder(Path(task.run_dir), yaml_text, summary, evaluated.curve)
            elif task.keep_trace:
                row["curve"] = evaluated.curve
            row["summary_json"] = json_text(summary)
            row["summary"] = json.loads(row["summary_json"])
            row["status"] = summary["status"]
        except Exception as exc:  # a folder that cannot be written fails its run alone
            _record_failure(row, exc)
    return rows


def _write_run_folder(folder: Path, scenario_yaml: str, summary: dict[str, Any],
                      curve: np.ndarray | None) -> None:  # fmt: skip
    """A run's folder as ``robtrack run --no-trace`` writes it, plus curve.npy: replaced whole,
    summary.json last (the sweep's own folder: it holds the lock and tidied ``runs/``)."""
    from robtrack.io import replaced_folder, write_json

    with replaced_folder(folder, lock=False, tidy=False) as staging:
        write_text(staging / "scenario.yaml", scenario_yaml)
        with atomic_path(staging / "curve.npy") as tmp, open(tmp, "wb") as f:
            np.save(f, curve)
        write_json(staging / "summary.json", summary)


def execute_run(task: RunTask) -> dict[str, Any]:
    """One run with its trace; never raises: failures come back as status 'error' with the
    message.

    With a ``run_dir`` the run writes its folder as ``robtrack run`` does (plus curve.npy);
    without, nothing is written and the summary's JSON text and the curve come back.
    """
    from robtrack.experiment import run_scenario, simulate_summarized
    from robtrack.io import json_text

    row = _empty_row(task)
    extra = {"run_id": task.run_id, "scenario_hash": task.scenario_hash}
    try:
        scenario = build_run_scenario(task.base_tree, task.applied, task.name, task.where)
        stride = curve_stride(scenario, CURVE_DT)
        if task.run_dir is None:
            # no scenario.yaml in a shard: its run is identified by the scenario hash
            result, summary = simulate_summarized(scenario, None, task.overrides, task.command,
                                                  extra, scenario_yaml=False)  # fmt: skip
            if task.keep_trace:
                row["curve"] = error_curve(result.trace.time, result.trace.e, stride)
        else:

            def write_curve(folder: Path, result: Any) -> None:
                with atomic_path(folder / "curve.npy") as tmp, open(tmp, "wb") as f:
                    np.save(f, error_curve(result.trace.time, result.trace.e, stride))

            outcome = run_scenario(scenario, task.run_dir, plots=False, trace=task.keep_trace,
                                   extra=extra, extra_files=write_curve, lock=False,
                                   overrides=task.overrides, command=task.command)  # fmt: skip
            summary = outcome.summary
        # as summary.json holds it (NaN as null): the same row from memory, a folder, a shard
        row["summary_json"] = json_text(summary)
        row["summary"] = json.loads(row["summary_json"])
        row["status"] = summary["status"]
    except Exception as exc:  # a failing run must not stop the sweep, but a full disk does
        _record_failure(row, exc)
    return row


def _refuse_other_code(row: dict[str, Any], expected: str) -> None:
    """A result computed by other robtrack code (a cluster worker with another install) is
    not this sweep's: it becomes a failure that says so, and ``--resume`` runs it again."""
    ran = ((row.get("summary") or {}).get("provenance") or {}).get("code_hash")
    if row["status"] in ("ok", "diverged") and ran != expected:
        row.update(status="error", summary=None, summary_json=None, curve=None,
                   error=f"the worker ran robtrack code {ran}, this sweep's is {expected}: "
                   "install the same robtrack on every worker")  # fmt: skip


class Progress:
    """Progress of a sweep on stderr: rich's live bar on a terminal (shown from the start, so
    the first batch's compile and worker start-up are not silence), plain lines (every tenth of
    the runs) otherwise. The time left is estimated from the rate since the first batch came
    back, so worker start-up and compilation do not skew it."""

    def __init__(self, total: int, enabled: bool = True, verb: str = "done",
                 label: str = "robtrack",
                 first: str = "starting (compiles, workers)") -> None:  # fmt: skip
        self.total, self.done, self.failed = total, 0, 0
        #: what the count says was done (``validate`` checks scenarios, it runs nothing)
        self.verb = verb
        #: shown after the counts on the live bar (a tuning's best error so far)
        self.note = ""
        self.enabled = enabled and total > 0
        self.terminal = sys.stderr.isatty()
        self.first: tuple[float, int] | None = None
        self.next_line = 0
        self.bar: Any = None
        if self.enabled and self.terminal:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, SpinnerColumn, TextColumn
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(SpinnerColumn(), TextColumn(label.replace("[", "\\[")),
                                    BarColumn(), MofNCompleteColumn(),
                                    TextColumn("{task.description}"),
                                    console=Console(stderr=True), transient=False)  # fmt: skip
            self.task = self.bar.add_task(first, total=total)
            self.bar.start()

    def close(self) -> None:
        """Stop the live bar (an interrupted sweep leaves the terminal as it found it)."""
        if self.bar is not None:
            self.bar.stop()
            self.bar = None

    def time_left(self) -> float:
        """Seconds left at the rate since the first batch, NaN before the second."""
        if self.first is None or self.done <= self.first[1]:
            return float("nan")
        start, done_then = self.first
        rate = (self.done - done_then) / (time.perf_counter() - start)
        return (self.total - self.done) / rate

    def update(self, rows: Iterable[dict[str, Any]]) -> None:
        for row in rows:
            self.done += 1
            self.failed += row["status"] == "error"
        if self.first is None:
            self.first = (time.perf_counter(), self.done)
        if not self.enabled:
            return
        left = self.time_left()
        eta = "?" if math.isnan(left) else f"{left:5.1f} s"
        text = (f"{self.verb} {self.done}/{self.total}, failed {self.failed}, "
                f"remaining {self.total - self.done}, left {eta}")  # fmt: skip
        if self.bar is not None:
            shown = f"{self.verb}, failed {self.failed}, left {eta}"
            if self.note:
                shown = f"{self.verb}, {self.note}, left {eta}"
            self.bar.update(self.task, completed=self.done, description=shown)
            if self.done == self.total:
                self.close()
            return
        if self.terminal:
            return
        if self.done >= self.next_line or self.done == self.total:
            sys.stderr.write(f"robtrack: {text}\n")
            self.next_line = self.done + max(1, self.total // 10)
        sys.stderr.flush()


def _batches(tasks: list, workers: int) -> list[list]:
    """Batches of a few runs per worker message: fewer round trips for many short runs. The
    last ``workers`` batches' runs go in quarter batches, so that at the end no worker waits
    long for another to finish a full one."""
    size = max(1, min(20, len(tasks) // (4 * max(1, workers))))
    tail = max(0, len(tasks) // size - max(1, workers)) * size
    small = max(1, size // 4)
    return ([tasks[i : i + size] for i in range(0, tail, size)]
            + [tasks[i : i + small] for i in range(tail, len(tasks), small)])  # fmt: skip


def _die_with_parent(parent_pid: int) -> None:
    """Worker initializer: exit as soon as the sweep process is gone (even after its SIGKILL,
    which no handler sees), so no orphan keeps writing runs behind a --resume.

    On Linux the kernel itself kills the worker when its parent dies (prctl PR_SET_PDEATHSIG),
    before a --resume can start; elsewhere a watcher thread polls the parent every 0.2 s."""
    import threading

    if sys.platform.startswith("linux"):
        import ctypes
        import signal as signals

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, signals.SIGKILL, 0, 0, 0) == 0 and os.getppid() != parent_pid:
            os._exit(1)  # the parent died before the request took effect

    def watch() -> None:
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(0.2)

    threading.Thread(target=watch, daemon=True, name="robtrack-parent-watch").start()
    import signal

    # Ctrl-C goes to the whole process group: the parent handles it and stops the workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _LocalPool:
    """Spawned worker processes that die with this one."""

    def __init__(self, workers: int) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                        initializer=_die_with_parent,
                                        initargs=(os.getpid(),))  # fmt: skip

    def submit(self, batch: list) -> Any:
        return self.pool.submit(execute_batch, batch)

    def first_done(self, pending: set) -> set:
        from concurrent.futures import FIRST_COMPLETED, wait

        return wait(pending, return_when=FIRST_COMPLETED).done

    def close(self, failed: bool) -> None:
        if failed:
            # Ctrl-C or a failure: no new batch starts, and running workers are stopped now
            for process in list(getattr(self.pool, "_processes", {}).values()):
                process.terminate()
            self.pool.shutdown(wait=False, cancel_futures=True)
        else:
            self.pool.shutdown()


class _DaskPool:
    """A Dask cluster: the scheduler's, or a local one on loopback without a dashboard."""

    def __init__(self, scheduler: str | None, workers: int) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            from robtrack.errors import InputError

            raise InputError(
                "--executor dask needs the optional extra: pip install 'robtrack[dask]'"
            ) from None
        self.cluster = None
        if scheduler:
            self.client = Client(scheduler)
        else:
            # loopback only, and no dashboard: the scheduler's HTTP server (which distributed
            # always starts, on :8787 by default) gets no routes and an ephemeral loopback port
            import dask

            with dask.config.set({"distributed.scheduler.http.routes": []}):
                self.cluster = LocalCluster(
                    n_workers=max(1, workers), threads_per_worker=1, processes=True,
                    host="127.0.0.1", dashboard_address="127.0.0.1:0",
                )  # fmt: skip
            self.client = Client(self.cluster)

    def submit(self, batch: list) -> Any:
        return self.client.submit(execute_batch, batch, pure=False)

    def first_done(self, pending: set) -> set:
        from dask.distributed import wait

        return set(wait(list(pending), return_when="FIRST_COMPLETED").done)

    def close(self, failed: bool) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


@contextlib.contextmanager
def worker_pool(executor: str, scheduler: str | None, workers: int) -> Iterator[Any]:
    """Workers that run :func:`execute_batch` on a batch of run tasks: local spawned processes
    (``executor`` "local") or a Dask cluster ("dask"). The pool's ``submit(batch)`` returns a
    future, ``first_done(pending)`` the futures of ``pending`` that have finished (at least
    one, waiting for it)."""
    pool = _DaskPool(scheduler, workers) if executor == "dask" else _LocalPool(workers)
    try:
        yield pool
    except BaseException:
        pool.close(failed=True)
        raise
    pool.close(failed=False)


def _run_batches(batches: list[list], executor: str, scheduler: str | None, workers: int,
                 on_done: Callable[[list], None]) -> None:  # fmt: skip
    """Every batch through the workers, ``on_done`` called with each batch's results as they
    finish (in this process, one at a time and in order, without workers)."""
    if executor != "dask" and workers <= 1:
        for batch in batches:
            on_done(execute_batch(batch))
        return
    with worker_pool(executor, scheduler, workers) as pool:
        pending = {pool.submit(batch) for batch in batches}
        while pending:
            done = pool.first_done(pending)
            pending -= done
            for future in done:
                on_done(future.result())


def _prefetch_finishers(figures: bool) -> None:
    """Import what the sweep's end needs (scipy.stats for the table's intervals, matplotlib for
    the figures: about 2 s) in a background thread while the workers run, instead of after the
    last run while they sit idle. The sweep process itself only waits meanwhile."""
    import threading

    def load() -> None:
        try:
            import scipy.stats  # noqa: F401

            if figures:
                from robtrack.plots import _pyplot

                _pyplot()
        except Exception:  # the sweep's end imports them again and reports what fails
            pass

    threading.Thread(target=load, daemon=True, name="robtrack-prefetch").start()


LAYOUTS = ("auto", "folders", "shards")


def resolve_layout(layout: str, runs: int) -> str:
    """'folders' or 'shards': ``auto`` is shards above :data:`robtrack.shards.SHARD_THRESHOLD`
    runs."""
    from robtrack.errors import InputError

    if layout not in LAYOUTS:
        raise InputError(f"--layout: expected one of {', '.join(LAYOUTS)}, got {layout!r}")
    if layout == "auto":
        return "shards" if runs > SHARD_THRESHOLD else "folders"
    return layout


def run_sweep(
    sweep: SweepFile,
    runs: list[RunSpec],
    out_dir: str | Path,
    workers: int | None = None,
    resume: bool = False,
    keep_traces: bool = True,
    executor: str = "local",
    scheduler: str | None = None,
    stop_after: int | None = None,
    progress: bool = True,
    figures: bool = True,
    command: Sequence[str] | None = None,
    layout: str = "auto",
) -> SweepOutcome:
    """Run (or resume) a sweep into ``out_dir``; ``stop_after`` executes at most that many runs
    and then stops as an interrupted sweep would (for tests and partial runs).

    ``layout`` is ``folders`` (a folder per run under ``runs/``), ``shards`` (one HDF5 shard per
    batch and a manifest, :mod:`robtrack.shards`; a run keeps its summary and, with
    ``keep_traces``, its curve, not its whole trace) or ``auto`` (shards above
    :data:`robtrack.shards.SHARD_THRESHOLD` runs). summary.csv, the statistics, the table and
    the figures are the same from either.

    ``out_dir`` must be robtrack's (absent, empty or a sweep's folder:
    :func:`robtrack.io.owned_folder`), and the sweep holds its writer lock throughout: a second
    sweep into the same folder fails at once (exit 2), in either layout.
    """
    from robtrack.io import owned_folder

    with owned_folder(out_dir, "sweep") as out:
        return _run_sweep_locked(sweep, runs, out, workers, resume, keep_traces,
                                 executor, scheduler, stop_after, progress, figures, command,
                                 layout)  # fmt: skip


def _run_sweep_locked(
    sweep: SweepFile, runs: list[RunSpec], out: Path, workers: int | None, resume: bool,
    keep_traces: bool, executor: str, scheduler: str | None, stop_after: int | None,
    progress: bool, figures: bool, command: Sequence[str] | None, layout: str,
) -> SweepOutcome:  # fmt: skip
    store = open_store(resolve_layout(layout, len(runs)), out)
    workers = workers or os.cpu_count() or 1
    by_id = {run.run_id: run for run in runs}
    store.start(resume)
    # run id -> its summary.csv row
    rows = {run_id: summary_row(by_id[run_id], result)
            for run_id, result in store.finished(by_id).items()}  # fmt: skip
    frozen_command = tuple(command) if command is not None else None
    pending = [RunTask(run.run_id, run.base_tree, tuple(run.applied), run.name, run.where,
                       run.scenario_hash, store.run_folder(run), keep_traces,
                       tuple(run.overrides), frozen_command)
               for run in runs if run.run_id not in rows]  # fmt: skip
    reused = len(rows)
    interrupted = stop_after is not None and stop_after < len(pending)
    pending = pending[:stop_after] if stop_after is not None else pending
    bar = Progress(len(pending), progress)

    expected_code = provenance.code_hash()

    def on_done(batch_rows: list[dict[str, Any]]) -> None:
        for row in batch_rows:
            if row.get("disk_full"):
                # the sweep stops: its finished runs are on disk, a --resume goes on from them
                # (the failed run wrote nothing under its final name)
                raise DiskFullError(row["disk_full"])
        for row in batch_rows:
            _refuse_other_code(row, expected_code)
        store.take(batch_rows, sweep.name)
        for row in batch_rows:
            rows[row["run_id"]] = summary_row(by_id[row["run_id"]], row)
        bar.update(batch_rows)

    # no more processes than runs: a sweep of one run pays no worker start-up
    workers = max(1, min(workers, len(pending)))
    size = store.batch_size(len(pending), workers)
    if size is not None:
        batches = [pending[i : i + size] for i in range(0, len(pending), size)]
    else:
        batches = _batches(pending, workers)
    if workers > 1 or executor == "dask":
        _prefetch_finishers(figures)
    try:
        _run_batches(batches, executor, scheduler, workers, on_done)
    except KeyboardInterrupt:
        bar.close()
        # what finished is kept: the partial summary, then the interruption goes on
        for run_id, result in store.recover(runs, rows).items():
            rows[run_id] = summary_row(by_id[run_id], result)
        write_csv(out / "summary.partial.csv", [rows[r.run_id] for r in runs if r.run_id in rows])
        raise
    finally:
        bar.close()  # an error's line then starts on a clean line; a no-op when done
    ordered = [rows[run.run_id] for run in runs if run.run_id in rows]
    figure_paths: list[Path] = []
    if not interrupted:
        store.finish()
        write_csv(out / "summary.csv", ordered)
        write_csv(out / "summary_stats.csv", summary_stats(ordered, list(sweep.grid)))
        write_text(out / "table.md", comparison_table(ordered, list(sweep.grid)))
        if figures:
            from robtrack.plots import plot_sweep

            # the format the runs' scenarios ask for (output.figure_format, e.g. by --set)
            fmt = runs[0].cell.output.figure_format if runs else "png"
            figure_paths = plot_sweep(ordered, runs, out, list(sweep.grid), fmt,
                                      curves=store.curves())  # fmt: skip
    return SweepOutcome(ordered, len(pending), reused, interrupted, out, figure_paths)
