"""Where a sweep keeps its runs: a folder per run, or HDF5 shards and a manifest.

:func:`robtrack.batch.run_sweep` talks to a :class:`RunStore` only; the two layouts are its two
implementations:

- :class:`FolderStore`: ``runs/<run-id>/`` per run, written by the worker itself as
  ``robtrack run`` writes a folder (summary.json last, atomically), plus ``curve.npy``;
- :class:`ShardedStore`: the workers write nothing; the sweep process stores each batch's
  summaries and curves as one shard (:class:`robtrack.shards.ShardStore`).

A store says which runs are already finished (``--resume``), where a worker writes a run (or
nowhere), takes each finished batch, recovers what finished when the sweep is interrupted, and
hands the figures the runs' ‖e(t)‖ curves.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from robtrack import provenance
from robtrack.shards import ShardRecord, ShardStore, shard_size
from robtrack.sweep import RunSpec

#: a finished run as a worker returns it: run_id, status, error, summary (and in the shard
#: layout its summary's JSON text and its curve)
Result = dict[str, Any]
#: run ids → (run id, curve) pairs, for the sweep's figures (None: read curve.npy per folder)
CurveReader = Callable[[Sequence[str]], Iterator[tuple[str, np.ndarray]]]


class RunStore(Protocol):
    """What a sweep needs from the place its runs are kept."""

    def start(self, resume: bool) -> None:
        """Prepare the store (``resume``: keep what a previous sweep left)."""

    def finished(self, runs: Mapping[str, RunSpec]) -> dict[str, Result]:
        """The runs of ``runs`` (by id) already finished with their scenario hash and this
        code, as a worker would have returned them."""

    def run_folder(self, run: RunSpec) -> str | None:
        """Where a worker writes ``run`` (None: it writes nothing, its result comes back)."""

    def batch_size(self, pending: int, workers: int) -> int | None:
        """The runs per batch this store wants (None: the runner's default)."""

    def take(self, results: Sequence[Result], sweep_name: str) -> None:
        """Keep a finished batch's results."""

    def recover(self, runs: Sequence[RunSpec], done: Mapping[str, Any]) -> dict[str, Result]:
        """After an interruption: runs not in ``done`` that finished all the same."""

    def finish(self) -> None:
        """The sweep is complete: make the store final."""

    def curves(self) -> CurveReader | None:
        """The reader of the runs' curves for the figures (None: the folders' curve.npy)."""


def finished_result(run: RunSpec, summary: dict[str, Any]) -> Result:
    """The result of a run found finished in a store, as a worker returns one."""
    return {"run_id": run.run_id, "status": summary["status"], "error": "", "summary": summary}


class FolderStore:
    """A folder per run under ``<out>/runs/``, written by the workers."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.resume = False

    def start(self, resume: bool) -> None:
        from robtrack.io import tidy_leftovers

        self.resume = resume
        (self.out / "runs").mkdir(parents=True, exist_ok=True)
        # what killed workers left, once for every run (a worker's run does not search again)
        tidy_leftovers(self.out / "runs")

    def _summary(self, run: RunSpec) -> dict[str, Any] | None:
        path = self.out / "runs" / run.run_id / "summary.json"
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

    def finished(self, runs: Mapping[str, RunSpec]) -> dict[str, Result]:
        if not self.resume:
            return {}
        found = {run_id: self._summary(run) for run_id, run in runs.items()}
        return {run_id: finished_result(runs[run_id], summary)
                for run_id, summary in found.items() if summary is not None}  # fmt: skip

    def run_folder(self, run: RunSpec) -> str | None:
        return str(self.out / "runs" / run.run_id)

    def batch_size(self, pending: int, workers: int) -> int | None:
        return None

    def take(self, results: Sequence[Result], sweep_name: str) -> None:
        pass  # the workers wrote their folders

    def recover(self, runs: Sequence[RunSpec], done: Mapping[str, Any]) -> dict[str, Result]:
        # the runs of batches still in flight that had finished theirs on disk
        found = {run.run_id: (run, self._summary(run)) for run in runs if run.run_id not in done}
        return {run_id: finished_result(run, summary)
                for run_id, (run, summary) in found.items() if summary is not None}  # fmt: skip

    def finish(self) -> None:
        pass

    def curves(self) -> CurveReader | None:
        return None


class ShardedStore:
    """HDF5 shards and a manifest (:mod:`robtrack.shards`), written by the sweep process."""

    def __init__(self, out: Path) -> None:
        self.shards = ShardStore(out)
        self.records: dict[str, ShardRecord] = {}
        self.resume = False

    def start(self, resume: bool) -> None:
        self.resume = resume
        self.shards.start(resume)

    def finished(self, runs: Mapping[str, RunSpec]) -> dict[str, Result]:
        if not self.resume:
            return {}
        reusable = [record for run_id, record in self.shards.finished().items()
                    if run_id in runs and record.scenario_hash == runs[run_id].scenario_hash
                    and record.status in ("ok", "diverged")]  # fmt: skip
        results = {}
        for record, summary in self.shards.summaries(reusable):
            results[record.run_id] = finished_result(runs[record.run_id], summary)
            self.records[record.run_id] = record
        return results

    def run_folder(self, run: RunSpec) -> str | None:
        return None

    def batch_size(self, pending: int, workers: int) -> int | None:
        return shard_size(pending, workers)

    def take(self, results: Sequence[Result], sweep_name: str) -> None:
        for record in self.shards.write(results, sweep_name):
            self.records[record.run_id] = record

    def recover(self, runs: Sequence[RunSpec], done: Mapping[str, Any]) -> dict[str, Result]:
        return {}  # a batch is stored whole or not at all

    def finish(self) -> None:
        self.shards.finish()

    def curves(self) -> CurveReader | None:
        def read(run_ids: Sequence[str]) -> Iterator[tuple[str, np.ndarray]]:
            wanted = [self.records[i] for i in run_ids if i in self.records]
            for record, curve in self.shards.curves(wanted):
                yield record.run_id, curve

        return read


def open_store(layout: str, out: Path) -> RunStore:
    """The store of ``layout`` ('folders' or 'shards') in ``out``."""
    return ShardedStore(out) if layout == "shards" else FolderStore(out)
