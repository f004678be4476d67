"""Which folders robtrack may fill, replace or delete: the ones it wrote, told by a marker.

Every folder robtrack writes as a whole (a run, a sweep, a tuning study, a report, a plot's
figures) carries a small file :data:`MARKER` naming its kind. Before robtrack writes into or
replaces an output folder it asks :func:`claim_output`, which accepts only

- a path where nothing exists yet (robtrack creates the folder),
- an empty folder (there is nothing to lose; it is filled in place, so it stays the same folder,
  say the shell's working directory),
- a folder that carries the marker of the same kind,

and refuses everything else with an InputError (exit 2) that names the path, before anything is
touched: a folder with files robtrack did not write, a file, a symbolic link (robtrack never
writes through a link at ``--out``, nor renames one), a robtrack folder of another kind. The check
is on the path as given (``--out .`` is the working directory, made absolute), not on where its
links lead. Imports nothing heavy: the command line asks before it imports numpy.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path

from robtrack.errors import InputError

#: the marker's file name in every folder robtrack writes
MARKER = ".robtrack"
#: the kinds of folder robtrack writes (the marker's ``kind``)
KINDS = ("run", "sweep", "tune", "report", "figures")
#: the marker's largest size: anything longer is not robtrack's [bytes]
_MARKER_BYTES = 4096


def absolute(path: str | Path) -> Path:
    """``path`` made absolute without resolving its links (``.`` is the working directory)."""
    return Path(os.path.abspath(os.fspath(path)))


def marker_kind(folder: str | Path) -> str | None:
    """The kind recorded by ``folder``'s marker, or None when it has none robtrack wrote (no
    marker, a marker that is a link or not a regular file, or one whose content is not a
    robtrack marker)."""
    path = Path(folder) / MARKER
    try:
        info = os.lstat(path)
    except OSError:
        return None
    if not stat.S_ISREG(info.st_mode) or info.st_size > _MARKER_BYTES:
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("written_by") != "robtrack":
        return None
    kind = data.get("kind")
    return kind if kind in KINDS else None


def marker_text(kind: str) -> str:
    """The marker's content for a folder of ``kind``."""
    from robtrack import __version__

    if kind not in KINDS:
        raise ValueError(f"unknown output kind {kind!r}")
    return json.dumps({"written_by": "robtrack", "kind": kind, "robtrack_version": __version__})


def write_marker(folder: str | Path, kind: str) -> None:
    """Mark ``folder`` as robtrack's output of ``kind`` (written before anything else in it, so
    a folder robtrack started is one it may replace)."""
    path = Path(folder) / MARKER
    tmp = path.with_name(f"{MARKER}.{os.getpid()}.tmp")
    tmp.write_text(marker_text(kind) + "\n", encoding="utf-8")
    os.replace(tmp, path)


#: the temporary file write_marker renames onto the marker: a writer killed between the two
#: leaves a staging folder holding only this
_MARKER_TEMP = re.compile(rf"{re.escape(MARKER)}\.\d+\.tmp")


def holds_only_a_marker_temp(path: str | Path) -> bool:
    """``path`` is a real folder whose only entries are write_marker's temporary files (small
    regular files): a staging folder whose writer was killed while marking it."""
    try:
        if not stat.S_ISDIR(os.lstat(path).st_mode):
            return False
        with os.scandir(path) as entries:
            found = list(entries)
    except OSError:
        return False
    return bool(found) and all(
        _MARKER_TEMP.fullmatch(e.name)
        and e.is_file(follow_symlinks=False)
        and e.stat(follow_symlinks=False).st_size <= 4096
        for e in found
    )


def is_empty_folder(path: Path) -> bool:
    """``path`` is a real folder (not a link) with nothing in it."""
    try:
        if not stat.S_ISDIR(os.lstat(path).st_mode):
            return False
        with os.scandir(path) as entries:
            return next(entries, None) is None
    except OSError:
        return False


def claim_output(target: str | Path, kind: str, option: str = "--out") -> Path:
    """Check that robtrack may write the output folder ``target`` of ``kind``; returns it
    absolute. Raises InputError naming ``target`` (and ``option``) when it may not, having
    touched nothing."""
    path = absolute(target)
    shown = f"{option} {path}" if option else str(path)
    try:
        info = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        _check_parent(path, shown)
        return path
    except OSError as exc:
        raise InputError(f"{shown}: cannot read ({exc.strerror})") from None
    if stat.S_ISLNK(info.st_mode):
        raise InputError(f"{shown}: is a symbolic link; robtrack does not write through it "
                         "(give the folder it points to); nothing was changed")  # fmt: skip
    if not stat.S_ISDIR(info.st_mode):
        raise InputError(f"{shown}: exists and is not a folder; nothing was changed")
    found = marker_kind(path)
    if found == kind:
        return path
    if found is not None:
        raise InputError(f"{shown}: holds a robtrack {found} output, not a {kind}'s; "
                         "nothing was changed (choose another folder)")  # fmt: skip
    if is_empty_folder(path) or written_before_the_marker(path, kind):
        return path
    raise InputError(f"{shown}: a folder robtrack did not write (no {MARKER} marker); "
                     "nothing was changed (choose a new or empty folder, or remove it "
                     "yourself)")  # fmt: skip


#: what a folder of each kind held before robtrack marked its folders (robtrack 0.1.0 up to
#: 2026-12-21): its only entries, and the file whose keys say robtrack wrote it
_LEGACY = {
    "run": ({"summary.json", "scenario.yaml", "trace.h5", "figures", "curve.npy"},
            "summary.json", ("provenance", "scenario_sha256")),
    "sweep": ({"summary.csv", "summary_stats.csv", "summary.partial.csv", "table.md", "runs",
               "shards", "manifest.jsonl", "figures"}, None, ()),
    "tune": ({"study.db", "study.json", "trials.csv", "tuned.yaml", "front.csv"}, "study.json",
             ("settings", "sampler", "budget")),
    "report": ({"REPORT.md", "measurements.json", "figures", "studies", "tuning"},
               "measurements.json", ("horizons", "studies")),
}  # fmt: skip


def written_before_the_marker(folder: Path, kind: str) -> bool:
    """Whether ``folder`` is an output of ``kind`` that robtrack wrote before it marked its
    folders: it holds robtrack's file names only, and its signature file (a JSON object) has
    robtrack's keys. A user's file beside them (notes.txt) makes it a folder robtrack did not
    write. Such a folder is replaced (and marked) as if it carried the marker."""
    import json

    names, signature, keys = _LEGACY.get(kind, (set(), None, ()))
    try:
        with os.scandir(folder) as entries:
            found = {entry.name for entry in entries}
    except OSError:
        return False
    if not found or not found <= names:
        return False
    if signature is None:
        return bool(found & {"runs", "shards", "summary.csv"})
    path = folder / signature
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode) or os.lstat(path).st_size > 64_000_000:
            return False
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and all(key in data for key in keys)


def _check_parent(path: Path, shown: str) -> None:
    # the nearest existing ancestor must be a folder: "a/b" under a file "a" cannot be made
    for parent in path.parents:
        try:
            info = os.stat(parent)
        except (FileNotFoundError, NotADirectoryError):
            continue
        except OSError as exc:
            raise InputError(f"{shown}: cannot write the output folder ({exc.strerror})") from None
        if not stat.S_ISDIR(info.st_mode):
            raise InputError(f"{shown}: cannot write the output folder ({parent} is not a "
                             "folder)")  # fmt: skip
        return


def may_delete(path: str | Path) -> bool:
    """``path`` is a folder robtrack may delete: a real folder (not a link) that carries its
    marker, or an empty one."""
    path = Path(path)
    try:
        if not stat.S_ISDIR(os.lstat(path).st_mode):
            return False
    except OSError:
        return False
    return marker_kind(path) is not None or is_empty_folder(path)


def mark_figures(folder: str | Path) -> None:
    """Create ``folder`` for figures (if need be) and mark it robtrack's (``figures``)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if marker_kind(folder) is None:
            write_marker(folder, "figures")
    except OSError as exc:
        raise InputError(f"--out {folder}: cannot write the figures ({exc.strerror})") from None
