"""Shards: a big sweep's per-run results as one HDF5 file per batch, plus a manifest.

The shard layout of ``robtrack compare`` (``--layout shards``, the default above
:data:`SHARD_THRESHOLD` runs) writes, instead of a folder per run::

    <out>/shards/shard-<token>-<k>.h5   one per batch of runs
    <out>/manifest.jsonl                 one line per finished shard

A shard holds, per run, its id, scenario hash, status, error text, summary (the JSON text
summary.json would hold) and, unless traces are off, its curve ‖e(t)‖ every 10 ms. The sweep
process writes each shard whole (a temporary file renamed into place) and then appends its
manifest line (flushed and fsynced): the shard's name, its SHA-256 and the (run id, scenario
hash, status) of every run in it. A run is finished when a manifest line lists it and the shard
named there exists with that SHA-256; a shard the manifest does not list (the sweep was killed
between the rename and the append) is removed by the next resume. A sweep started without
``--resume`` appends a ``{"fresh": …}`` line: resuming reads the lines after the last one, and
a completed sweep deletes the shards no line after it lists.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robtrack.io import hdf5_file

#: above this many runs a sweep writes shards unless ``--layout folders`` is asked
SHARD_THRESHOLD = 2000
#: at most this many shards per invocation (so a 100,000-run sweep leaves a few hundred files)
MAX_SHARDS = 250
#: a shard's runs where MAX_SHARDS does not ask for more: a batch a worker finishes in seconds
BATCH_RUNS = 200
SHARD_DIR = "shards"
MANIFEST = "manifest.jsonl"
FORMAT = "robtrack-shard/1"
_SHARD_NAME = re.compile(r"^shard-[0-9a-f]+-\d{5,}\.h5$")


@dataclass(frozen=True)
class ShardRecord:
    """Where a finished run's results are: shard file name and row in it."""

    run_id: str
    scenario_hash: str
    status: str
    shard: str
    index: int


def row_digest(row: dict[str, Any]) -> str:
    """SHA-256 binding a run's result to its identity: run id, scenario hash, status, error and
    the summary's text, as the shard stores them."""
    parts = [str(row["run_id"]), str(row["scenario_hash"]), str(row["status"]),
             str(row["error"]), row["summary_json"] or ""]  # fmt: skip
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _well_formed(entry: Any) -> bool:
    """A manifest shard entry: a shard name, a digest and runs of four strings each."""
    if not isinstance(entry, dict):
        return False
    fields = (entry.get("shard"), entry.get("sha256"), entry.get("runs"))
    if not (isinstance(fields[0], str) and isinstance(fields[1], str)
            and isinstance(fields[2], list)):  # fmt: skip
        return False
    return all(isinstance(item, list) and len(item) == 4 and all(isinstance(v, str) for v in item)
               for item in entry["runs"])  # fmt: skip


def _shard_rows(path: Path) -> list[tuple[str, str, str, str]] | None:
    """(run id, scenario hash, status, content digest) of every row of a shard, recomputed from
    its contents; None if it is not a readable shard of this format."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                return None
            columns = [f[key].asstr()[...] for key in ("run_id", "scenario_hash", "status",
                                                       "error", "summary")]  # fmt: skip
    except (OSError, KeyError, TypeError, ValueError):
        return None
    rows = []
    for run_id, run_hash, status, error, summary in zip(*columns, strict=True):
        row = {"run_id": run_id, "scenario_hash": run_hash, "status": status, "error": error,
               "summary_json": summary}  # fmt: skip
        rows.append((str(run_id), str(run_hash), str(status), row_digest(row)))
    return rows


def shard_size(pending: int, workers: int) -> int:
    """Runs per shard: at most :data:`MAX_SHARDS` shards, otherwise at most :data:`BATCH_RUNS`
    runs each and a few shards per worker so that the work stays balanced."""
    balanced = -(-pending // (4 * max(1, workers)))
    fewest = -(-pending // MAX_SHARDS)
    return max(1, fewest, min(balanced, BATCH_RUNS))


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class ShardStore:
    """The shards and manifest of one sweep output folder (written by one process)."""

    #: manifest lines the last read skipped (malformed or of another shape)
    skipped_lines: int = 0

    def __init__(self, out_dir: str | Path) -> None:
        self.out = Path(out_dir)
        self.folder = self.out / SHARD_DIR
        self.manifest = self.out / MANIFEST
        self.token = f"{time.time_ns():x}"
        self.count = 0

    # -- writing -----------------------------------------------------------------------------
    def start(self, resume: bool) -> None:
        """Begin an invocation: without ``resume`` a fresh generation (older shards stay until
        this one completes); with it, shards the manifest never listed are removed (those of an
        older generation stay until the current one completes)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        if resume:
            listed = {entry["shard"] for entry in self._entries(every_generation=True)}
            for path in self._shard_files():
                if path.name not in listed:
                    path.unlink(missing_ok=True)
        else:
            self._append({"fresh": self.token})

    def write(self, rows: Sequence[dict[str, Any]], sweep_name: str) -> list[ShardRecord]:
        """Write one shard of finished runs (dicts with run_id, scenario_hash, status, error,
        summary_json, curve) and list it in the manifest; returns where each run now is."""
        import h5py

        name = f"shard-{self.token}-{self.count:05d}.h5"
        self.count += 1
        text = h5py.string_dtype()
        curves = [row.get("curve") for row in rows]
        lengths = [0 if c is None else len(c) for c in curves]
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        stacked = [c for c in curves if c is not None and len(c)]
        curve = np.concatenate(stacked) if stacked else np.zeros((0, 2))
        with hdf5_file(self.folder / name) as f:
            f.attrs["format"] = FORMAT
            f.attrs["sweep"] = sweep_name
            for key in ("run_id", "scenario_hash", "status", "error"):
                f.create_dataset(key, data=[str(row[key]) for row in rows], dtype=text)
            f.create_dataset("summary", data=[row["summary_json"] or "" for row in rows],
                             dtype=text, compression="gzip")  # fmt: skip
            f.create_dataset("curve_offsets", data=offsets)
            dataset = f.create_dataset("curve", data=curve, compression="gzip")
            dataset.attrs["columns"] = "time [s], ||e|| [rad]"
        digest = file_sha256(self.folder / name)
        listed = [[r["run_id"], r["scenario_hash"], r["status"], row_digest(r)] for r in rows]
        self._append({"shard": name, "sha256": digest, "runs": listed})
        return [ShardRecord(r["run_id"], r["scenario_hash"], r["status"], name, index)
                for index, r in enumerate(rows)]  # fmt: skip

    def finish(self) -> None:
        """A completed invocation: delete the shards of older generations no entry of the
        current one lists."""
        listed = {entry["shard"] for entry in self._entries()}
        for path in self._shard_files():
            if path.name not in listed:
                path.unlink(missing_ok=True)

    def _append(self, entry: dict[str, Any]) -> None:
        line = json.dumps(entry, separators=(",", ":")) + "\n"
        with open(self.manifest, "a+b") as f:
            f.seek(0, os.SEEK_END)
            if f.tell():  # a line cut by a kill is closed, so the new one stands alone
                f.seek(-1, os.SEEK_END)
                if f.read(1) != b"\n":
                    line = "\n" + line
            f.write(line.encode())
            f.flush()
            os.fsync(f.fileno())

    # -- reading -----------------------------------------------------------------------------
    def _shard_files(self) -> list[Path]:
        if not self.folder.is_dir():
            return []
        return [p for p in self.folder.iterdir() if _SHARD_NAME.match(p.name)]

    def _entries(self, every_generation: bool = False) -> list[dict[str, Any]]:
        """The manifest's shard entries after its last fresh start, or all of them. Lines that
        do not parse or do not have an entry's shape (cut by a kill, or edited) are skipped and
        counted in :attr:`skipped_lines`."""
        entries: list[dict[str, Any]] = []
        self.skipped_lines = 0
        if not self.manifest.is_file():
            return entries
        with open(self.manifest, encoding="utf-8", errors="replace") as f:
            for line in f:
                if not line.strip():
                    continue
                try:
                    entry = json.loads(line)
                except ValueError:
                    entry = None
                if isinstance(entry, dict) and "fresh" in entry:
                    entries = entries if every_generation else []
                elif _well_formed(entry):
                    entries.append(entry)
                else:
                    self.skipped_lines += 1
        return entries

    def finished(self) -> dict[str, ShardRecord]:
        """Run id → record of its latest result in an intact shard of the current generation.

        A result counts only while its binding holds: the shard's SHA-256 is the one its line
        records, and the shard's own row at the listed index carries the same run id, scenario
        hash and status, with the content digest the line records. Anything else (a shard from
        another sweep, swapped ids, a damaged row) is not reused: its runs run again. Skipped
        lines and unbound rows are counted in a warning."""
        import warnings

        records: dict[str, ShardRecord] = {}
        unbound = 0
        for entry in self._entries():
            path = self.folder / entry["shard"]
            if not _SHARD_NAME.match(entry["shard"]) or not path.is_file():
                continue
            if file_sha256(path) != entry.get("sha256"):
                continue  # a damaged shard: its runs run again
            rows = _shard_rows(path)
            for index, item in enumerate(entry["runs"]):
                run_id, run_hash, status, digest = item
                if (
                    rows is None
                    or index >= len(rows)
                    or rows[index] != (run_id, run_hash, status, digest)
                ):
                    unbound += 1
                    continue
                records[run_id] = ShardRecord(run_id, run_hash, status, entry["shard"], index)
        if self.skipped_lines or unbound:
            warnings.warn(f"{self.manifest}: {self.skipped_lines} malformed line(s) skipped, "
                          f"{unbound} run(s) whose shard row does not match its manifest entry "
                          "will run again", RuntimeWarning, stacklevel=2)  # fmt: skip
        return records

    def _by_shard(self, records: Sequence[ShardRecord]) -> Iterator[tuple[Any, list]]:
        """(open shard file, its records) for the shards the records are in, each opened once."""
        import h5py

        by_shard: dict[str, list[ShardRecord]] = {}
        for record in records:
            by_shard.setdefault(record.shard, []).append(record)
        for shard, group in by_shard.items():
            with h5py.File(self.folder / shard, "r") as f:
                yield f, group

    def summaries(self, records: Sequence[ShardRecord]) -> Iterator[tuple[ShardRecord, dict]]:
        """(record, summary) for each record."""
        for f, group in self._by_shard(records):
            texts = f["summary"].asstr()[...]
            for record in group:
                yield record, json.loads(texts[record.index])

    def curves(self, records: Sequence[ShardRecord]) -> Iterator[tuple[ShardRecord, np.ndarray]]:
        """(record, curve of (time, ‖e‖) rows) for each record that has one."""
        for f, group in self._by_shard(records):
            offsets, curve = f["curve_offsets"][...], f["curve"][...]
            for record in group:
                start, end = offsets[record.index], offsets[record.index + 1]
                if end > start:
                    yield record, curve[start:end]
