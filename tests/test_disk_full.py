"""A full disk is one line naming the path and "no space left", a sweep that stops cleanly and
resumes once space is freed, and nothing half-written counted done."""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import pytest
from tests.conftest import CONFIGS
from tests.test_cli import robtrack

SHORT = ["--set", "simulation.t_final=0.3"]


def sweep_file(tmp_path: Path, seeds: int) -> Path:
    path = tmp_path / "sweep.yaml"
    path.write_text(f"name: full\nbase: {CONFIGS / 'case1.yaml'}\nseeds: {seeds}\n")
    return path


@pytest.fixture
def disk_full_after(monkeypatch):
    """Make every HDF5 file after the first ``n`` fail to reach the disk with ENOSPC, as a
    write() on a full device does (an OSError without a file name)."""
    from robtrack import io as io_module

    real = io_module.hdf5_file

    def arm(n: int) -> None:
        count = {"files": 0}

        @contextlib.contextmanager
        def failing(path):
            count["files"] += 1
            with real(path) as f:
                yield f
                if count["files"] > n:
                    with io_module.atomic_path(path):
                        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        monkeypatch.setattr(io_module, "hdf5_file", failing)
        import robtrack.shards

        monkeypatch.setattr(robtrack.shards, "hdf5_file", failing)  # its own reference

    return arm


def test_a_full_disk_stops_the_sweep_in_one_line_and_resume_goes_on(tmp_path, disk_full_after):
    out = tmp_path / "out"
    sweep = sweep_file(tmp_path, 6)
    disk_full_after(2)
    proc = robtrack("compare", sweep, "--out", out, "--workers", "1", "--layout", "folders",
                    "--no-traces", *SHORT)  # fmt: skip
    # --no-traces writes no HDF5: every run finishes
    assert proc.returncode == 0, proc.stderr
    shutil.rmtree(out)
    proc = robtrack("compare", sweep, "--out", out, "--workers", "1", "--layout", "folders",
                    *SHORT)  # fmt: skip
    assert proc.returncode == 1
    (line,) = proc.stderr.strip().splitlines()[-1:]
    assert "no space left on device" in line and str(out) in line and "Traceback" not in proc.stderr
    finished = sorted(p.name for p in (out / "runs").iterdir() if not p.name.startswith("."))
    assert finished == ["base__seed000", "base__seed001"]  # the run that failed is not there
    assert not (out / "summary.csv").exists()
    disk_full_after(10**6)  # space freed
    proc = robtrack("compare", sweep, "--out", out, "--workers", "1", "--layout", "folders",
                    "--resume", *SHORT)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "executed 4, reused 2; ok 6" in proc.stdout
    assert [p.name for p in (out / "runs").iterdir() if ".tmp-" in p.name] == []


def test_a_full_disk_in_a_run_and_in_a_shard_is_one_line(tmp_path, disk_full_after):
    disk_full_after(0)
    proc = robtrack("run", CONFIGS / "case1.yaml", "--out", tmp_path / "run", "--no-plots", *SHORT)
    assert proc.returncode == 1 and "no space left on device" in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "run").exists()
    proc = robtrack("compare", sweep_file(tmp_path, 2), "--out", tmp_path / "shards",
                    "--workers", "1", "--layout", "shards", *SHORT)  # fmt: skip
    assert proc.returncode == 1 and "shard-" in proc.stderr and "no space left" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 2, proc.stderr  # the count line, then it


def _mount_tmpfs(folder: Path, size: str) -> bool:
    if not sys.platform.startswith("linux") or shutil.which("mount") is None:
        return False
    folder.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                          capture_output=True)  # fmt: skip
    return proc.returncode == 0


@pytest.mark.slow
def test_a_real_full_tmpfs_with_two_workers(tmp_path):
    """On a 2 MB tmpfs (where the machine lets a test mount one): HDF5 never writes to the
    disk itself (it crashed the workers with SIGSEGV on a full device), so the sweep ends in one
    line and resumes on a larger device."""
    small = tmp_path / f"small-{uuid.uuid4().hex[:6]}"
    if not _mount_tmpfs(small, "2m"):
        pytest.skip("cannot mount a tmpfs here")
    try:
        out = small / "out"
        sweep = sweep_file(tmp_path, 40)
        args = ("compare", sweep, "--out", out, "--workers", "2", "--layout", "folders",
                "--set", "simulation.t_final=2")  # fmt: skip
        proc = robtrack(*args)
        assert proc.returncode == 1, proc.stderr
        assert proc.stderr.strip().splitlines()[-1].endswith("--resume)"), proc.stderr
        assert "Traceback" not in proc.stderr and "BrokenProcessPool" not in proc.stderr
        subprocess.run(["mount", "-o", "remount,size=200m", str(small)], check=True)
        proc = robtrack(*args, "--resume")
        assert proc.returncode == 0, proc.stderr
        assert "ok 40, diverged 0, failed 0" in proc.stdout
    finally:
        subprocess.run(["umount", "-l", str(small)], capture_output=True)
