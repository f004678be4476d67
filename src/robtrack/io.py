"""Reading and writing run outputs: ``trace.h5``, ``summary.json``, ``scenario.yaml``.

Every file is written under a temporary name in the same folder and then renamed, so a crash never
leaves a half-written file under the final name and an existing result stays whole until the new
one replaces it.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

import numpy as np

from robtrack.processes import pid_alive
from robtrack.trace import TRACE_DIMS, TRACE_LONG_NAMES, TRACE_UNITS, Trace, joint_units


def current_umask() -> int:
    """The process's umask (read by setting and restoring it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    The file ends with the permissions the umask gives a new file (mkstemp's are 0600).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        if exc.filename is None:  # a write's error names no file: this is the one
            raise type(exc)(exc.errno, exc.strerror, str(path)) from exc
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


#: how long a writer waits for a lock whose holder is gone but whose workers are still exiting
#: (they inherit the lock and die with their parent) [s]
ORPHAN_WAIT_S = 10.0


@contextmanager
def writer_lock(target: str | Path) -> Iterator[None]:
    """Hold the exclusive writer lock of the output folder ``target`` (flock on the sibling
    ``.<name>.lock``, released by the kernel even on SIGKILL; the file records the holder's
    pid). A second writer fails at once with an InputError naming the folder and the holder.

    Worker processes forked while the lock is held share it, so a sweep killed with SIGKILL
    keeps its folder locked until its last worker has stopped writing: a writer that finds the
    recorded holder dead waits up to :data:`ORPHAN_WAIT_S` for those workers instead of racing
    them.
    """
    import fcntl
    import time

    from robtrack.errors import InputError
    from robtrack.ownership import absolute

    target = absolute(target)
    parent = target.parent
    path = parent / f".{target.name}.lock"

    def opened() -> int:
        try:
            parent.mkdir(parents=True, exist_ok=True)
            return os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise InputError(f"{target}: cannot write the output folder "
                             f"({exc.strerror})") from None  # fmt: skip

    fd = opened()
    held = False
    try:
        deadline = None
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                if not _same_file(fd, path):
                    # the holder before us removed the file as it finished (below): this lock
                    # guards nothing; take the lock of the file now at the path instead
                    os.close(fd)
                    fd = opened()
                    continue
                if not _lock_content(fd):
                    # a file of that name that robtrack did not write (its lock holds a pid or
                    # nothing): not truncated, not removed
                    raise InputError(f"{path}: a file robtrack did not write is where its lock "
                                     "goes; nothing was changed (move it away)")  # fmt: skip
                held = True
                break
            except BlockingIOError:
                holder = _recorded_pid(fd)
                if holder is not None and not pid_alive(holder):
                    deadline = deadline or time.monotonic() + ORPHAN_WAIT_S
                    if time.monotonic() < deadline:
                        time.sleep(0.05)
                        continue
                who = f" (pid {holder})" if holder is not None else ""
                raise InputError(
                    f"{target}: another robtrack process{who} is writing this folder now"
                ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        if held and os.getpid() == _recorded_pid(fd):
            # no lock file is left beside the output: removed while still held, so a writer
            # that opened it meanwhile finds it gone and takes the next one (_same_file); a
            # kill leaves it, and the next writer reuses it
            with suppress(OSError):
                path.unlink()
        os.close(fd)


def _lock_content(fd: int) -> bool:
    """Whether the open file ``fd`` reads as a writer lock's: empty, or one pid and a newline."""
    try:
        data = os.pread(fd, 64, 0)
    except OSError:
        return False
    return data == b"" or (data.endswith(b"\n") and data[:-1].isdigit() and len(data) <= 21)


def _same_file(fd: int, path: Path) -> bool:
    """Whether the open file ``fd`` is still the file at ``path``."""
    try:
        found = path.stat()
    except OSError:
        return False
    mine = os.fstat(fd)
    return (mine.st_dev, mine.st_ino) == (found.st_dev, found.st_ino)


@contextmanager
def owned_folder(target: str | Path, kind: str, option: str = "--out") -> Iterator[Path]:
    """Hold ``target`` as an output folder of ``kind`` that robtrack fills file by file (a
    sweep, a tuning study, a report): checked to be robtrack's
    (:func:`robtrack.ownership.claim_output`) before anything is written, locked
    (:func:`writer_lock`), checked again under the lock, created and marked. Yields it absolute.
    """
    from robtrack.errors import InputError
    from robtrack.ownership import claim_output, marker_kind, write_marker

    path = claim_output(target, kind, option)
    with writer_lock(path):
        claim_output(path, kind, option)
        try:
            path.mkdir(parents=True, exist_ok=True)
            if marker_kind(path) is None:
                write_marker(path, kind)
        except OSError as exc:
            raise InputError(f"{option} {path}: cannot write the output folder "
                             f"({exc.strerror})") from None  # fmt: skip
        yield path


def _recorded_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode("ascii").strip()
        return int(text) if text.isdigit() else None
    except (OSError, UnicodeDecodeError):
        return None


#: a killed writer's leftovers beside its target: ``.<name>.old-<tag>`` (a swap cut short) and
#: ``.<name>.tmp-<tag>`` (a staging folder); the tags hold no dot
_LEFTOVER = re.compile(r"\.(?P<name>.+)\.(?P<kind>old|tmp)-[^.]+")


def tidy_leftovers(parent: str | Path, name: str | None = None) -> None:
    """Undo what killed writers of :func:`replaced_folder` left in ``parent`` (of the target
    ``name`` only, or of every target): a swap cut short puts its old run back, stale staging
    folders and older runs are removed. One listing of ``parent``, so a sweep tidies its
    ``runs/`` once when it starts rather than once per run. Only folders robtrack wrote (its
    marker, :mod:`robtrack.ownership`) or empty ones are moved or removed: a user's folder that
    happens to match the pattern, a file or a link is left as it is."""
    import shutil

    from robtrack.ownership import holds_only_a_marker_temp, marker_kind, may_delete

    parent = Path(parent)
    found: dict[str, tuple[list[Path], list[Path]]] = {}
    with os.scandir(parent) as entries:
        for entry in entries:
            match = _LEFTOVER.fullmatch(entry.name)
            if match is None or (name is not None and match["name"] != name):
                continue
            path = parent / entry.name
            # a staging folder whose writer was killed while marking it holds only the marker's
            # temporary file: robtrack's too (mkdtemp made it, write_marker wrote that)
            killed_marking = match["kind"] == "tmp" and holds_only_a_marker_temp(path)
            if not (may_delete(path) or killed_marking):
                continue
            olds, stagings = found.setdefault(match["name"], ([], []))
            (olds if match["kind"] == "old" else stagings).append(parent / entry.name)
    for target, (olds, stagings) in found.items():
        olds.sort(key=lambda path: path.stat().st_mtime)
        if olds and marker_kind(olds[-1]) is not None and not os.path.lexists(parent / target):
            os.rename(olds.pop(), parent / target)  # a swap was cut short: the old run comes back
        for stale in [*olds, *stagings]:
            shutil.rmtree(stale, ignore_errors=True)


@contextmanager
def replaced_folder(
    target: str | Path, lock: bool = True, tidy: bool = True, kind: str = "run"
) -> Iterator[Path]:
    """Yield an empty staging folder; when the block succeeds it replaces ``target`` whole.

    ``target`` must be robtrack's to replace (:func:`robtrack.ownership.claim_output`: absent,
    empty, or marked as a folder of ``kind``), checked before anything is written and again
    just before the swap; the staging folder carries the marker from its first moment. The
    staging folder ``.<name>.tmp-*`` and, during the swap, the old run ``.<name>.old-*`` are
    siblings of ``target``: a reader sees the old run or the new one, never a mix. If the process
    dies between the two renames of the swap, the next writer puts the old run back before
    anything else; leftovers of killed writers are removed (:func:`tidy_leftovers`; ``tidy=False``
    when the caller tidied the parent already, as a sweep does its ``runs/``). An empty folder
    at ``target`` is filled in place (it stays the same folder), ``summary.json`` last. With
    ``lock`` the writer holds :func:`writer_lock`, so a second writer into the same folder fails
    at once with an InputError.
    """
    import shutil
    import uuid

    from robtrack.errors import InputError
    from robtrack.ownership import claim_output, is_empty_folder, write_marker

    target = claim_output(target, kind, option="")
    parent = target.parent
    with writer_lock(target) if lock else _no_lock(parent):
        if tidy:
            tidy_leftovers(parent, target.name)
        if lock:  # again, now that no other writer can change it (unlocked: the caller's)
            claim_output(target, kind, option="")
        try:
            staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=parent))
            write_marker(staging, kind)
        except OSError as exc:
            raise InputError(f"{target}: cannot write the output folder ({exc.strerror})") from None
        os.chmod(staging, 0o777 & ~current_umask())
        try:
            yield staging
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        claim_output(target, kind, option="")
        if is_empty_folder(target):
            _fill_in_place(staging, target)
        elif os.path.lexists(target):
            old = parent / f".{target.name}.old-{uuid.uuid4().hex[:8]}"
            os.rename(target, old)
            os.rename(staging, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(staging, target)


#: written last when a staging folder's entries are moved one by one: its presence says done
_LAST = "summary.json"


def _fill_in_place(staging: Path, target: Path) -> None:
    """Move the staging folder's entries into the empty folder ``target``: the marker first
    (so a crash midway leaves a folder robtrack may replace), ``summary.json`` last."""
    from robtrack.ownership import MARKER

    names = sorted(os.listdir(staging), key=lambda n: (n != MARKER, n == _LAST, n))
    for name in names:
        os.rename(staging / name, target / name)
    os.rmdir(staging)


@contextmanager
def _no_lock(parent: Path) -> Iterator[None]:
    from robtrack.errors import InputError

    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{parent}: cannot write the output folder ({exc.strerror})") from None
    yield


def write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json(path: str | Path, data: Any) -> None:
    """Write JSON atomically (NaN and infinities as null, so any JSON reader accepts it)."""
    write_text(path, json_text(data, indent=2) + "\n")


def json_text(data: Any, indent: int | None = None) -> str:
    """``data`` (with numpy arrays and scalars) as strict JSON: NaN and infinities as null."""
    return json.dumps(_json_safe(data), indent=indent, allow_nan=False)


def _json_safe(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _json_safe(v) for k, v in data.items()}
    if isinstance(data, np.ndarray):
        data = data.tolist()
    elif isinstance(data, np.generic):
        data = data.item()
    if isinstance(data, list | tuple):
        return [_json_safe(v) for v in data]
    if isinstance(data, float) and not np.isfinite(data):
        return None
    return data


@contextmanager
def hdf5_file(path: str | Path) -> Iterator[Any]:
    """An HDF5 file (h5py) built in memory and written to ``path`` atomically when the block
    succeeds. HDF5 itself never writes to the disk: on a full disk its error path can crash
    the process (SIGSEGV, seen on a full tmpfs), while a write of bytes from Python raises a
    plain OSError (ENOSPC) that robtrack reports in one line."""
    import io

    import h5py

    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as f:
        yield f
    with atomic_path(path) as tmp, open(tmp, "wb") as out:
        out.write(buffer.getbuffer())


def write_trace(path: str | Path, trace: Trace, compression: str = "none") -> None:
    """Write ``trace.h5`` (datasets at the root, each with a ``units`` attribute) atomically.

    ``compression``: ``none``, ``gzip`` (level 1, with shuffle; readable by any HDF5 reader) or
    ``lzf`` (h5py's fast filter); the time series only, the small datasets stay plain.
    """
    options: dict[str, Any] = {}
    if compression == "gzip":
        options = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
    elif compression == "lzf":
        options = {"compression": "lzf", "shuffle": True}
    with hdf5_file(path) as f:
        n = trace.joints
        for name, units in TRACE_UNITS.items():
            data = np.asarray(getattr(trace, name))
            big = data.size > 1024 and not name.startswith("switch")
            ds = f.create_dataset(name, data=data, **(options if big else {}))
            per_joint = joint_units(name, trace.joint_kinds, n)
            if TRACE_DIMS[name] == ("time", "joint") and len(set(per_joint)) > 1:
                # a chain with prismatic joints: one unit per joint (m, m/s, N for those)
                ds.attrs["units"] = " | ".join(per_joint)
                ds.attrs["units_per_joint"] = per_joint
            else:
                ds.attrs["units"] = units
            ds.attrs["long_name"] = TRACE_LONG_NAMES[name]
        if trace.P is not None:
            ds = f.create_dataset("P", data=trace.P)
            ds.attrs["units"] = "1"
            ds.attrs["long_name"] = "the P the controller used"
        if trace.controller_state is not None:
            ds = f.create_dataset("controller_state", data=trace.controller_state, **options)
            ds.attrs["units"] = "per state: controller_state_units"
            ds.attrs["long_name"] = "the controller's own states"
        _dimension_scales(f, trace)
        simulation = trace.scenario.get("simulation", {})
        f.attrs["dt"] = float(simulation.get("dt", float("nan")))
        f.attrs["record_dt"] = float(simulation.get("record_dt", float("nan")))
        f.attrs["seed"] = int(trace.scenario.get("switching", {}).get("seed", -1))
        f.attrs["status"] = "diverged" if trace.diverged else "ok"
        f.attrs["scenario"] = trace.scenario_yaml
        f.attrs["robtrack_version"] = trace.robtrack_version
        f.attrs["created"] = trace.created
        f.attrs["diverged"] = bool(trace.diverged)
        f.attrs["divergence_reason"] = trace.divergence_reason
        f.attrs["divergence_time"] = float(trace.divergence_time)
        f.attrs["divergence_detail"] = trace.divergence_detail
        f.attrs["provenance"] = json.dumps(trace.provenance)
        f.attrs["non_realizable"] = json.dumps(trace.non_realizable)
        f.attrs["notes"] = json.dumps(trace.notes)


def _dimension_scales(f: Any, trace: Trace) -> None:
    """Name every axis (HDF5 dimension scales, as netCDF-4 does), so xarray and other netCDF
    readers see ``time``, ``joint``, ``switch`` and ``P_row``/``P_col`` instead of phony
    dimensions; ``joint_name`` labels the joints."""
    n = trace.joints
    f["time"].make_scale("time")
    scales = {
        "joint": np.arange(1, n + 1),
        "switch": np.arange(1, trace.switch_times.size + 1),
    }
    if trace.P is not None:
        scales["P_row"] = scales["P_col"] = np.arange(1, 2 * n + 1)
    for name, values in scales.items():
        f.create_dataset(name, data=values).make_scale(name)
    names = trace.joint_names or [f"joint {j}" for j in range(1, n + 1)]
    f.create_dataset("joint_name", data=[name.encode() for name in names])
    f.create_dataset("joint_kind", data=[kind.encode() for kind in
                                         (trace.joint_kinds or ["revolute"] * n)])  # fmt: skip
    f["joint_kind"].dims[0].attach_scale(f["joint"])
    f["joint_name"].dims[0].attach_scale(f["joint"])
    for name, dims in TRACE_DIMS.items():
        if name == "time":
            continue
        for axis, dim in enumerate(dims):
            f[name].dims[axis].attach_scale(f[dim])
    if trace.P is not None:
        f["P"].dims[0].attach_scale(f["P_row"])
        f["P"].dims[1].attach_scale(f["P_col"])
    if trace.controller_state is not None:
        names, units = _state_labels(trace.controller_state_names)
        f.create_dataset("controller_state_index", data=np.arange(1, len(names) + 1))
        f["controller_state_index"].make_scale("controller_state_index")
        import h5py

        text = h5py.string_dtype("utf-8")  # units such as rad/s² are not ASCII
        for label, values in (("controller_state_name", names), ("controller_state_units", units)):
            f.create_dataset(label, data=values, dtype=text)
            f[label].dims[0].attach_scale(f["controller_state_index"])
        f["controller_state"].dims[0].attach_scale(f["time"])
        f["controller_state"].dims[1].attach_scale(f["controller_state_index"])


def _state_labels(labels: list[str]) -> tuple[list[str], list[str]]:
    """("eso_position_1 [rad]", …) → (names, units)."""
    names, units = [], []
    for label in labels:
        name, _, unit = label.partition(" [")
        names.append(name)
        units.append(unit.rstrip("]") or "1")
    return names, units


def load_trace(path: str | Path) -> Any:
    """A ``trace.h5`` as an :class:`xarray.Dataset` (dimensions ``time``, ``joint``, ``switch``;
    units and long names as attributes; the run's facts as the dataset's attributes).

    Needs the optional extra ``robtrack[xarray]`` (xarray and h5netcdf).
    """
    try:
        import xarray
    except ImportError:
        raise ImportError(
            "load_trace needs xarray and h5netcdf: pip install 'robtrack[xarray]'"
        ) from None
    return xarray.open_dataset(path, engine="h5netcdf").load()


def read_trace(path: str | Path) -> Trace:
    """Read a ``trace.h5`` written by :func:`write_trace`."""
    import h5py

    with h5py.File(path, "r") as f:
        arrays = {name: np.asarray(f[name]) for name in TRACE_UNITS if name in f}
        # traces written before switch_loads existed: rebuild it from the sampled σ
        if "switch_loads" not in arrays:
            index = np.searchsorted(arrays["time"], arrays["switch_times"])
            arrays["switch_loads"] = arrays["sigma"][np.minimum(index, arrays["sigma"].size - 1)]
        return Trace(
            **arrays,
            scenario_yaml=str(f.attrs.get("scenario", "")),
            robtrack_version=str(f.attrs.get("robtrack_version", "")),
            created=str(f.attrs.get("created", "")),
            P=np.asarray(f["P"]) if "P" in f else None,
            non_realizable=json.loads(f.attrs.get("non_realizable", "[]")),
            notes=json.loads(f.attrs.get("notes", "[]")),
            diverged=bool(f.attrs.get("diverged", False)),
            divergence_reason=str(f.attrs.get("divergence_reason", "")),
            divergence_time=float(f.attrs.get("divergence_time", float("nan"))),
            divergence_detail=str(f.attrs.get("divergence_detail", "")),
            provenance=json.loads(f.attrs.get("provenance", "{}")),
            controller_state=(np.asarray(f["controller_state"]) if "controller_state" in f
                              else None),
            controller_state_names=[
                f"{name} [{unit}]" for name, unit in zip(
                    f["controller_state_name"].asstr()[()],
                    f["controller_state_units"].asstr()[()], strict=True)
            ] if "controller_state" in f else [],
            joint_names=(list(f["joint_name"].asstr()[()]) if "joint_name" in f else None),
            joint_kinds=(list(f["joint_kind"].asstr()[()]) if "joint_kind" in f else None),
        )  # fmt: skip


def write_atomically_with(path: str | Path, writer: Callable[[Path], None]) -> None:
    """Call ``writer(tmp)`` and rename ``tmp`` onto ``path`` (for figures and other formats)."""
    with atomic_path(path) as tmp:
        writer(tmp)
