"""Running a sweep: parallel workers (local processes or a Dask cluster), resume, summaries.

In the folder layout each run writes ``runs/<run-id>/`` as ``robtrack run`` does (summary.json
last, atomically), plus ``curve.npy``, ‖e(t)‖ every 10 ms, for the envelope figure; in the shard
layout (big sweeps, :mod:`robtrack.shards`) the workers write nothing and the sweep process
stores each batch's summaries and curves as one shard. A run that fails or diverges is recorded
with its status and the others go on. ``resume=True`` skips runs already finished with the same
scenario hash. Workers receive the validated scenarios themselves (pickled), not YAML to parse.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import statistics
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robtrack import provenance
from robtrack.io import atomic_path, write_text
from robtrack.shards import SHARD_THRESHOLD, ShardRecord, ShardStore, shard_size
from robtrack.sweep import RunSpec, SweepFile, build_run_scenario

#: vector metrics of summary.json, expanded to one column per joint
VECTOR_METRICS = (
    "max_abs_error_final",
    "rms_error",
    "rms_error_final",
    "peak_torque",
    "rms_torque",
    "torque_range",
    "torque_range_after_transient",
    "torque_variation_rate",
    "torque_high_frequency_share",
    "velocity_estimate_error_rms",
)
SCALAR_METRICS = ("final_estimate", "switches", "diverged", "t_end", "steps", "wall_time_s",
                  "time_to_divergence", "divergence_censored", "drift_verdict",
                  "drift_rate_error", "drift_rate_torque", "drift_rate_estimate",
                  "drift_rate_velocity_error")  # fmt: skip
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
    """Run tasks here, one after the other. Top-level so that worker processes and Dask can
    import it; the compiled kernel stays loaded across the batch."""
    return [execute_run(task) for task in tasks]


def execute_run(task: RunTask) -> dict[str, Any]:
    """One run; never raises: failures come back as status 'error' with the message.

    With a ``run_dir`` the run writes its folder as ``robtrack run`` does (plus curve.npy);
    without, nothing is written and the summary's JSON text and the curve come back.
    """
    from robtrack.errors import InputError
    from robtrack.experiment import run_scenario, simulate_summarized
    from robtrack.io import json_text

    row: dict[str, Any] = {"run_id": task.run_id, "scenario_hash": task.scenario_hash,
                           "status": "error", "error": "", "summary": None,
                           "summary_json": None, "curve": None}  # fmt: skip
    extra = {"run_id": task.run_id, "scenario_hash": task.scenario_hash}
    try:
        scenario = build_run_scenario(task.base_tree, task.applied, task.name, task.where)
        stride = max(1, round(CURVE_DT / scenario.simulation.record_dt))
        if task.run_dir is None:
            # no scenario.yaml in a shard: its run is identified by the scenario hash
            result, summary = simulate_summarized(scenario, None, task.overrides, task.command,
                                                  extra, scenario_yaml=False)  # fmt: skip
            if task.keep_trace:
                row["curve"] = _curve(result.trace, stride)
        else:

            def write_curve(folder: Path, result: Any) -> None:
                with atomic_path(folder / "curve.npy") as tmp, open(tmp, "wb") as f:
                    np.save(f, _curve(result.trace, stride))

            outcome = run_scenario(scenario, task.run_dir, plots=False, trace=task.keep_trace,
                                   extra=extra, extra_files=write_curve, lock=False,
                                   overrides=task.overrides, command=task.command)  # fmt: skip
            summary = outcome.summary
        # as summary.json holds it (NaN as null): the same row from memory, a folder, a shard
        row["summary_json"] = json_text(summary)
        row["summary"] = json.loads(row["summary_json"])
        row["status"] = summary["status"]
    except InputError as exc:
        row["error"] = str(exc)
    except Exception as exc:  # a failing run must not stop the sweep
        row["error"] = f"{type(exc).__name__}: {exc}"
    return row


def _curve(trace: Any, stride: int) -> np.ndarray:
    return np.column_stack([trace.time[::stride], np.linalg.norm(trace.e[::stride], axis=1)])


def _refuse_other_code(row: dict[str, Any], expected: str) -> None:
    """A result computed by other robtrack code (a cluster worker with another install) is
    not this sweep's: it becomes a failure that says so, and ``--resume`` runs it again."""
    ran = ((row.get("summary") or {}).get("provenance") or {}).get("code_hash")
    if row["status"] in ("ok", "diverged") and ran != expected:
        row.update(status="error", summary=None, summary_json=None, curve=None,
                   error=f"the worker ran robtrack code {ran}, this sweep's is {expected}: "
                   "install the same robtrack on every worker")  # fmt: skip


def _finished_summary(run: RunSpec, run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / "summary.json"
    if not path.is_file():
        return None
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if summary.get("scenario_hash") != run.scenario_hash or summary.get("status") not in (
        "ok",
        "diverged",
    ):
        return None
    if (summary.get("provenance") or {}).get("code_hash") != provenance.code_hash():
        return None  # written by a worker with other code
    return summary


def _finished_row(run: RunSpec, summary: dict[str, Any]) -> dict[str, Any]:
    """The result of a run found finished on disk, as execute_run returns one."""
    return {"run_id": run.run_id, "status": summary["status"], "error": "", "summary": summary}


class Progress:
    """Progress of a sweep on stderr: a one-line bar on a terminal, plain lines (every tenth of
    the runs) otherwise. The time left is estimated from the rate since the first batch came
    back, so worker start-up and compilation do not skew it."""

    def __init__(self, total: int, enabled: bool = True, verb: str = "done") -> None:
        self.total, self.done, self.failed = total, 0, 0
        #: what the count says was done (``validate`` checks scenarios, it runs nothing)
        self.verb = verb
        self.enabled = enabled and total > 0
        self.terminal = sys.stderr.isatty()
        self.first: tuple[float, int] | None = None
        self.next_line = 0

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
        if self.terminal:
            width = 30
            filled = int(width * self.done / self.total)
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {text}  ")
            if self.done == self.total:
                sys.stderr.write("\n")
        elif self.done >= self.next_line or self.done == self.total:
            sys.stderr.write(f"robtrack: {text}\n")
            self.next_line = self.done + max(1, self.total // 10)
        sys.stderr.flush()


def _batches(tasks: list, workers: int) -> list[list]:
    """Batches of a few runs per worker message: fewer round trips for many short runs."""
    size = max(1, min(20, len(tasks) // (4 * max(1, workers))))
    return [tasks[i : i + size] for i in range(0, len(tasks), size)]


def _run_local(batches: list[list], workers: int, on_done: Callable[[list], None]) -> None:
    if workers <= 1:
        for batch in batches:
            on_done(execute_batch(batch))
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_die_with_parent,
        initargs=(os.getpid(),),
    )
    try:
        futures = [pool.submit(execute_batch, batch) for batch in batches]
        for future in as_completed(futures):
            on_done(future.result())
    except BaseException:
        # Ctrl-C or a failure: no new batch starts, and running workers are stopped now
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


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


def _run_dask(
    batches: list[list], scheduler: str | None, workers: int, on_done: Callable[[list], None]
) -> None:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        from robtrack.errors import InputError

        raise InputError(
            "--executor dask needs the optional extra: pip install 'robtrack[dask]'"
        ) from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        # loopback only, and no dashboard: the scheduler's HTTP server (which distributed always
        # starts, on :8787 by default) gets no routes and an ephemeral loopback port
        import dask

        with dask.config.set({"distributed.scheduler.http.routes": []}):
            cluster = LocalCluster(
                n_workers=max(1, workers), threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address="127.0.0.1:0",
            )  # fmt: skip
        client = Client(cluster)
    try:
        futures = client.map(execute_batch, batches, pure=False)
        for future in as_completed(futures):
            on_done(future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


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

    The sweep holds the writer lock of ``out_dir`` (:func:`robtrack.io.writer_lock`) throughout:
    a second sweep into the same folder fails at once (exit 2), in either layout.
    """
    from robtrack.io import writer_lock

    with writer_lock(out_dir):
        return _run_sweep_locked(sweep, runs, Path(out_dir), workers, resume, keep_traces,
                                 executor, scheduler, stop_after, progress, figures, command,
                                 layout)  # fmt: skip


def _run_sweep_locked(
    sweep: SweepFile, runs: list[RunSpec], out: Path, workers: int | None, resume: bool,
    keep_traces: bool, executor: str, scheduler: str | None, stop_after: int | None,
    progress: bool, figures: bool, command: Sequence[str] | None, layout: str,
) -> SweepOutcome:  # fmt: skip
    layout = resolve_layout(layout, len(runs))
    workers = workers or os.cpu_count() or 1
    by_id = {run.run_id: run for run in runs}
    rows: dict[str, dict[str, Any]] = {}  # run id -> its summary.csv row
    store = ShardStore(out) if layout == "shards" else None
    records: dict[str, ShardRecord] = {}
    if store is not None:
        store.start(resume)
        found = store.finished() if resume else {}
        reusable = [record for run_id, record in found.items() if run_id in by_id
                    and record.scenario_hash == by_id[run_id].scenario_hash
                    and record.status in ("ok", "diverged")]  # fmt: skip
        for record, summary in store.summaries(reusable):
            rows[record.run_id] = summary_row(
                by_id[record.run_id], _finished_row(by_id[record.run_id], summary)
            )
            records[record.run_id] = record
    else:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    frozen_command = tuple(command) if command is not None else None
    pending: list[RunTask] = []
    for run in runs:
        if run.run_id in rows:
            continue
        run_dir = out / "runs" / run.run_id
        finished = _finished_summary(run, run_dir) if resume and store is None else None
        if finished is not None:
            rows[run.run_id] = summary_row(run, _finished_row(run, finished))
            continue
        pending.append(RunTask(run.run_id, run.base_tree, tuple(run.applied), run.name,
                               run.where, run.scenario_hash,
                               None if store is not None else str(run_dir), keep_traces,
                               tuple(run.overrides), frozen_command))  # fmt: skip
    reused = len(rows)
    interrupted = stop_after is not None and stop_after < len(pending)
    pending = pending[:stop_after] if stop_after is not None else pending
    bar = Progress(len(pending), progress)

    expected_code = provenance.code_hash()

    def on_done(batch_rows: list[dict[str, Any]]) -> None:
        for row in batch_rows:
            _refuse_other_code(row, expected_code)
        if store is not None:
            for record in store.write(batch_rows, sweep.name):
                records[record.run_id] = record
        for row in batch_rows:
            rows[row["run_id"]] = summary_row(by_id[row["run_id"]], row)
        bar.update(batch_rows)

    # no more processes than runs: a sweep of one run pays no worker start-up
    workers = max(1, min(workers, len(pending)))
    if store is not None:
        size = shard_size(len(pending), workers)
        batches = [pending[i : i + size] for i in range(0, len(pending), size)]
    else:
        batches = _batches(pending, workers)
    try:
        if executor == "dask":
            _run_dask(batches, scheduler, workers, on_done)
        else:
            _run_local(batches, workers, on_done)
    except KeyboardInterrupt:
        # what finished is kept (in the folder layout also the runs of batches still in flight
        # that had finished theirs on disk): the partial summary, then the interruption goes on
        for run in runs if store is None else ():
            finished = None if run.run_id in rows else _finished_summary(
                run, out / "runs" / run.run_id)  # fmt: skip
            if finished is not None:
                rows[run.run_id] = summary_row(run, _finished_row(run, finished))
        write_csv(out / "summary.partial.csv", [rows[r.run_id] for r in runs if r.run_id in rows])
        raise
    ordered = [rows[run.run_id] for run in runs if run.run_id in rows]
    figure_paths: list[Path] = []
    if not interrupted:
        if store is not None:
            store.finish()
        write_csv(out / "summary.csv", ordered)
        write_csv(out / "summary_stats.csv", summary_stats(ordered, list(sweep.grid)))
        write_text(out / "table.md", comparison_table(ordered, list(sweep.grid)))
        if figures:
            from robtrack.plots import plot_sweep

            def shard_curves(run_ids: Sequence[str]) -> Iterator[tuple[str, np.ndarray]]:
                assert store is not None
                wanted = [records[i] for i in run_ids if i in records]
                for record, curve in store.curves(wanted):
                    yield record.run_id, curve

            # the format the runs' scenarios ask for (output.figure_format, e.g. by --set)
            fmt = runs[0].cell.output.figure_format if runs else "png"
            figure_paths = plot_sweep(ordered, runs, out, list(sweep.grid), fmt,
                                      curves=None if store is None else shard_curves)  # fmt: skip
    return SweepOutcome(ordered, len(pending), reused, interrupted, out, figure_paths)


def summary_row(run: RunSpec, result: dict[str, Any]) -> dict[str, Any]:
    """One row of summary.csv."""
    row: dict[str, Any] = {"run_id": run.run_id, "variant": run.variant}
    row.update(run.grid_values)
    summary = result["summary"] or {}
    row.update({"seed": run.seed, "status": result["status"], "error": result["error"],
                "divergence_reason": summary.get("divergence_reason") or "",
                "divergence_time": _blank_if_none(summary.get("divergence_time")),
                "scenario_hash": run.scenario_hash})  # fmt: skip
    n = run.joints
    for key in SCALAR_METRICS:
        row[key] = summary.get(key, "")
    for key in VECTOR_METRICS:
        values = summary.get(key)
        for j, value in enumerate([""] * n if values is None else values, start=1):
            # blank: a metric the run could not measure (NaN in memory, null in summary.json)
            number = math.nan if value is None or value == "" else float(value)
            row[f"{key}_{j}"] = "" if math.isnan(number) else number
    return row


def _blank_if_none(value: Any) -> Any:
    # not ``value or ""``: a run that diverged at its first step diverged at t = 0.0
    return "" if value is None else value


#: columns of summary.csv that are labels, not metrics
LABEL_COLUMNS = frozenset({"run_id", "variant", "seed", "status", "error", "divergence_reason",
                           "divergence_time", "scenario_hash", "drift_verdict",
                           "divergence_censored"})  # fmt: skip


def group_rows(
    rows: list[dict[str, Any]], grid_paths: Sequence[str]
) -> dict[tuple[str, ...], list[dict[str, Any]]]:
    """Rows by (variant, grid cell), in the sweep's order: the unit every aggregate is over."""
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for row in rows:
        key = (str(row["variant"]), *(str(row[p]) for p in grid_paths))
        groups.setdefault(key, []).append(row)
    return groups


def group_label(key: tuple[str, ...], grid_paths: Sequence[str], sep: str = ", ") -> str:
    """'variant' or 'variant, eps=0.01, gamma=1.4' (the last part of each grid path)."""
    cells = [f"{path.rsplit('.', 1)[-1]}={value}" for path, value in zip(grid_paths, key[1:],
                                                                         strict=True)]  # fmt: skip
    return sep.join([key[0], *cells])


def status_counts(group: Iterable[dict[str, Any]]) -> dict[str, int]:
    """How many runs of a group finished ok, diverged and failed."""
    statuses = [row["status"] for row in group]
    return {s: statuses.count(s) for s in ("ok", "diverged", "error")}


def summary_stats(rows: list[dict[str, Any]], grid_paths: list[str]) -> list[dict[str, Any]]:
    """Per variant and grid cell: mean, std, min, median, max of each metric across the runs
    that finished ok. Diverged and failed runs are counted (columns ``diverged``, ``failed``) and
    left out: a statistic over runs that blew up describes nothing."""
    skip = LABEL_COLUMNS | set(grid_paths)
    out = []
    for group in group_rows(rows, grid_paths).values():
        first = group[0]
        counts = status_counts(group)
        ok = [r for r in group if r["status"] == "ok"]
        for metric in (k for k in first if k not in skip):
            values = [float(r[metric]) for r in ok if r[metric] not in ("", None)]
            # NaN marks a metric a run could not measure (a window it did not reach): missing
            values = [v for v in values if not math.isnan(v)]
            if not values:
                continue
            out.append({
                "variant": first["variant"], **{p: first[p] for p in grid_paths},
                "metric": metric, "runs": len(values), "diverged": counts["diverged"],
                "failed": counts["error"], "mean": statistics.fmean(values),
                "std": statistics.stdev(values) if len(values) > 1 else 0.0,
                "min": min(values), "median": statistics.median(values), "max": max(values),
            })  # fmt: skip
    return out


TABLE_METRICS = (
    ("rms_error", "RMS e [rad]"),
    ("max_abs_error_final", "max |e| final [rad]"),
    ("peak_torque", "peak |τ| [N·m]"),
    ("torque_range", "torque range [N·m]"),
    ("torque_range_after_transient", "torque range after transient [N·m]"),
    ("torque_variation_rate", "τ variation [N·m/s]"),
    ("torque_high_frequency_share", "τ power above chatter frequency"),
    ("velocity_estimate_error_rms", "velocity-estimate error [rad/s]"),
)


def _joint_columns(rows: list[dict[str, Any]], key: str) -> list[str]:
    pattern = re.compile(rf"^{key}_(\d+)$")
    found = {k for r in rows for k in r if pattern.match(k)}
    return sorted(found, key=lambda k: int(k.rsplit("_", 1)[1]))


#: table.md lists at most this many diverged or failed runs by name
MAX_LISTED = 200


def comparison_table(rows: list[dict[str, Any]], grid_paths: Sequence[str] = ()) -> str:
    """Markdown: one row per (variant, grid cell) with its ok / diverged / failed counts and the
    median over its ok runs of each metric, per joint (joint 1 / joint 2 / …). Diverged and
    failed runs are listed under the table instead of entering the medians."""
    escape = [label.replace("|", "\\|") for _, label in TABLE_METRICS]
    header = ["variant", *grid_paths, "ok", "diverged", "failed", "drift of the ok runs", *escape]
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    left_out: list[str] = []
    for key, group in group_rows(rows, grid_paths).items():
        counts = status_counts(group)
        ok = [r for r in group if r["status"] == "ok"]
        cells = []
        for metric, _ in TABLE_METRICS:
            # a blank or NaN cell is a metric a run could not measure: left out of the median
            columns = [[float(r[k]) for r in ok if r[k] not in ("", None)]
                       for k in _joint_columns(ok, metric)]  # fmt: skip
            medians = [statistics.median(v for v in c if not math.isnan(v))
                       if any(not math.isnan(v) for v in c) else float("nan")
                       for c in columns]  # fmt: skip
            cells.append(" / ".join(f"{v:.4g}" for v in medians) if medians else "–")
        times = [float(r["divergence_time"]) for r in group if r["status"] == "diverged"
                 and r.get("divergence_time") not in ("", None)]  # fmt: skip
        diverged = str(counts["diverged"])
        if times:
            diverged += f" (at {statistics.median(times):.4g} s, median)"
        # the drift diagnostic's verdicts (robtrack.drift): surviving is not settling
        verdicts = Counter(str(r.get("drift_verdict") or "–") for r in ok)
        drift = ", ".join(f"{v} {n}" for v, n in sorted(verdicts.items())) or "–"
        counts_cells = [str(counts["ok"]), diverged, str(counts["error"]), drift]
        lines.append("| " + " | ".join([*key, *counts_cells, *cells]) + " |")
        for r in group:
            if len(left_out) == MAX_LISTED:
                break
            if r["status"] == "diverged":
                when = r.get("divergence_time")
                when_text = f" at t = {float(when):.4g} s" if when not in ("", None) else ""
                left_out.append(f"- {r['run_id']}: diverged{when_text} "
                                f"({r.get('divergence_reason') or 'unknown'})")  # fmt: skip
            elif r["status"] == "error":
                left_out.append(f"- {r['run_id']}: failed: {r['error']}")
    text = "\n".join(lines) + "\n"
    text += "\nMedians over the runs that finished ok; per joint, joint 1 / joint 2 / ….\n"
    if left_out:
        text += "\nLeft out of the medians:\n\n" + "\n".join(left_out) + "\n"
        unlisted = sum(r["status"] != "ok" for r in rows) - len(left_out)
        if unlisted:
            text += f"- and {unlisted} more (summary.csv has every run)\n"
    return text


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """CSV with every float at full precision (repr), written atomically."""
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    write_text(path, buffer.getvalue())


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """summary.csv back as a list of dicts of strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
