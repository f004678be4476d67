"""Compiling generated C into a shared library, caching it, and loading it only once verified.

robtrack generates C in two places, both pure functions of numbers and fixed templates: a serial
chain's dynamics (:mod:`robtrack.compiled.chain_code`) and the closed loop of one kernel variant
(:mod:`robtrack.compiled.c_kernel`). Both are compiled here, once, by ``$CC`` (default gcc) with
:data:`CFLAGS`, into a folder of robtrack's cache that no other user can write
(:func:`robtrack.cache.trusted_folder`), named by the hash of the source, the compiler's version
and the flags. A sidecar ``<hash>.json`` records the library's SHA-256 and its source's; a file
whose digest does not check is rebuilt, never loaded. A compile that exceeds
``ROBTRACK_CC_TIMEOUT`` seconds is killed with its whole process group. This module imports
nothing heavy.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import math
import os
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from robtrack.cache import trusted_folder
from robtrack.errors import InputError
from robtrack.processes import pid_alive

#: the flags of every generated library: ISO C99, so gcc contracts no a·b + c into a fused
#: multiply-add (-ffp-contract=off says so twice) and every operation rounds as numba's does;
#: -O3 (no -ffast-math: no reassociation) ran the translated case-1 kernel 2–14 % faster than
#: -O2 here (three alternating pairs over 100 s with its summary: 1.01–1.05 against 0.88–0.99
#: M steps/s, the same numbers to the bit); no -march=native (5 % more), so an artefact in a
#: shared cache runs on any x86-64 that loads it
CFLAGS = ("-O3", "-std=c99", "-ffp-contract=off", "-shared", "-fPIC", "-fno-math-errno")


def library_dir(folder: str = "chains") -> Path:
    """Where compiled libraries of one kind are cached (``$ROBTRACK_CACHE_DIR/<folder>``), after
    checking that no other user can write there (:func:`robtrack.cache.trusted_folder`)."""
    return trusted_folder(folder, create=True)


#: the environment variable with the compile's time limit [s], and its default
TIMEOUT_ENVIRONMENT, DEFAULT_TIMEOUT_S = "ROBTRACK_CC_TIMEOUT", 120.0


#: the longest compile a setting may ask for [s] (one day): a larger value is refused, not
#: handed to the OS's timers (1e308 overflowed them)
MAX_TIMEOUT_S = 86_400.0


def compile_timeout() -> float:
    """Seconds a compile may take (``ROBTRACK_CC_TIMEOUT``, default 120 s, at most
    :data:`MAX_TIMEOUT_S`); then it is stopped (and the numba code runs instead)."""
    text = os.environ.get(TIMEOUT_ENVIRONMENT, "").strip()
    if not text:
        return DEFAULT_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= MAX_TIMEOUT_S):
        raise InputError(f"environment: {TIMEOUT_ENVIRONMENT}: needs a number of seconds above "
                         f"0 and at most {MAX_TIMEOUT_S:g}")  # fmt: skip
    return value


def _death_signal_setter() -> Any:
    """A function for the compiler's process to call before it starts (None off Linux): the
    kernel then kills it (SIGKILL) when robtrack dies, even by SIGKILL, so no compile outlives
    the run that asked for it. libc's prctl is looked up here, in robtrack's process: the
    forked child only calls it."""
    if not sys.platform.startswith("linux"):
        return None
    prctl = ctypes.CDLL(None, use_errno=True).prctl

    def set_death_signal() -> None:
        prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG

    return set_death_signal


def _kill_group(pid: int) -> None:
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _run_bounded(argv: Sequence[str], timeout: float) -> subprocess.CompletedProcess[str]:
    """Run a compiler command in a process group of its own, bounded by ``timeout``.

    Its output goes to unnamed temporary files, not pipes, so a process the compiler leaves in
    the background holding them cannot keep robtrack waiting; the time limit is on the driver
    itself. When the driver exits, exceeds ``timeout`` or robtrack is interrupted, the whole
    group is killed (the driver, the cc1 it started, anything it left behind)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        process = subprocess.Popen(list(argv), stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                   start_new_session=True,
                                   preexec_fn=_death_signal_setter(), close_fds=True)  # fmt: skip
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill_group(process.pid)
            process.wait()
            raise subprocess.TimeoutExpired(argv[0], timeout) from None
        except BaseException:
            _kill_group(process.pid)
            process.wait()
            raise
        _kill_group(process.pid)  # what the driver left running in its group
        out.seek(0)
        err.seek(0)
        text = [f.read(1 << 20).decode(errors="replace") for f in (out, err)]
    return subprocess.CompletedProcess(list(argv), process.returncode, *text)


@lru_cache(maxsize=1)
def _compiler() -> tuple[tuple[str, ...], str] | None:
    """(the compiler command, split as a shell would: ``CC="gcc -O0"`` works; its version
    line), or None without a compiler."""
    try:
        words = shlex.split(os.environ.get("CC", "gcc"))
    except ValueError:
        return None
    compiler = shutil.which(words[0]) if words else None
    if compiler is None:
        return None
    try:
        version = _run_bounded([compiler, *words[1:], "--version"], 30.0).stdout.splitlines()[0]
    except (OSError, subprocess.SubprocessError, IndexError):
        return None
    return (compiler, *words[1:]), version


#: the sidecar of a compiled library: what it was built from and its own SHA-256
SIDECAR_SUFFIX = ".json"


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _verified(target: Path, source_digest: str) -> int | None:
    """An open descriptor of ``target`` whose bytes match the SHA-256 its sidecar records for
    this source, or None (missing, foreign, truncated or not built from this source). The
    descriptor stays open until the library is loaded."""
    try:
        record = json.loads(target.with_suffix(SIDECAR_SUFFIX).read_text(encoding="utf-8"))
        expected = record["library_sha256"], record["source_sha256"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    try:
        fd = os.open(target, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_LIBRARY_BYTES:
            raise OSError
        digest = hashlib.sha256()
        while block := os.read(fd, 1 << 20):
            digest.update(block)
        if (digest.hexdigest(), source_digest) != expected:
            raise OSError
    except OSError:
        os.close(fd)
        return None
    return fd


#: a compiled chain or kernel is a few hundred kB; a larger file under its name is not robtrack's
MAX_LIBRARY_BYTES = 64 << 20


def compile_source(source: str, folder: str = "chains") -> tuple[Path, int]:
    """The shared library of ``source`` and an open descriptor of its verified bytes, compiled
    once: cached by the hash of the source, the compiler and its flags, with a sidecar holding
    the library's SHA-256. A cached file whose digest does not check (truncated, replaced, no
    sidecar) is rebuilt, with a warning; it is never loaded. Builds happen in a private
    temporary folder and are renamed into place, so concurrent workers may race safely."""
    found = _compiler()
    if found is None:
        raise RuntimeError("no C compiler (gcc) found")
    command, version = found
    source_digest = _sha256(source.encode())
    key = _sha256("\0".join([source, version, *command[1:], *CFLAGS]).encode())[:32]
    directory = library_dir(folder)
    target = directory / f"{key}.so"
    fd = _verified(target, source_digest)
    if fd is not None:
        return target, fd
    if target.exists() or target.is_symlink():
        warnings.warn(f"compiled library {target.name}: its digest does not check (damaged or not "
                      "robtrack's); rebuilding it", RuntimeWarning, stacklevel=2)  # fmt: skip
    _tidy_builds(directory)
    # the builder's pid in the name: a killed build's folder is removed by the next build
    with tempfile.TemporaryDirectory(
        dir=directory, prefix=f".build-{os.getpid()}-"
    ) as work:  # mode 0700
        c_file = Path(work) / "source.c"
        c_file.write_text(source, encoding="utf-8")
        built = Path(work) / "library.so"
        result = _run_bounded([*command, *CFLAGS, "-o", str(built), str(c_file), "-lm"],
                              compile_timeout())  # fmt: skip
        if result.returncode != 0:
            raise RuntimeError(f"the C compiler failed on the generated code (status "
                               f"{result.returncode})")  # fmt: skip
        sidecar = Path(work) / "library.json"
        sidecar.write_text(
            json.dumps(
                {
                    "library_sha256": _sha256(built.read_bytes()),
                    "source_sha256": source_digest,
                    "compiler": version,
                    "flags": [*command[1:], *CFLAGS],
                }
            ),
            encoding="utf-8",
        )
        # the library first, then its sidecar: a reader between the two sees a mismatch and
        # rebuilds, never an unchecked library
        os.replace(built, target)
        os.replace(sidecar, target.with_suffix(SIDECAR_SUFFIX))
    fd = _verified(target, source_digest)
    if fd is None:
        raise RuntimeError(f"compiled library {target.name} changed while it was written")
    return target, fd


def _tidy_builds(directory: Path) -> None:
    """Remove the build folders (``.build-<pid>-*``) of robtrack processes that died while
    compiling (a folder of a live process is left: it may be building now)."""
    try:
        with os.scandir(directory) as found:
            entries = [entry.name for entry in found if entry.name.startswith(".build-")]
    except OSError:
        return
    for name in entries:
        pid = name.split("-")[1] if name.count("-") >= 2 else ""
        if pid.isdigit() and not pid_alive(int(pid)):
            shutil.rmtree(directory / name, ignore_errors=True)


def _load_verified(path: Path, fd: int) -> ctypes.CDLL:
    """dlopen a library whose bytes :func:`compile_source` just verified through ``fd``.

    It is loaded by its path in the cache, a folder no other user can write
    (:func:`library_dir`), and the descriptor stays open until the loader has mapped the file.
    (Loading ``/proc/self/fd/N`` instead would close even the user's own window, but the loader
    takes two libraries of one name for the same one, and descriptor numbers repeat.)"""
    try:
        return ctypes.CDLL(str(path))
    finally:
        os.close(fd)
