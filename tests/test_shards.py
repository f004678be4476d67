"""The shard layout of big sweeps: same results as folders, resume, damage, SIGKILL, file count."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import pytest
import yaml
from tests.conftest import CONFIGS
from tests.test_robustness import invoke

from robtrack.batch import resolve_layout, run_sweep
from robtrack.errors import InputError
from robtrack.rows import read_csv
from robtrack.shards import MANIFEST, SHARD_DIR, SHARD_THRESHOLD, ShardStore, shard_size
from robtrack.sweep import load_sweep

SHORT = {"simulation.t_final": 0.3, "output.plots": False}


def write_sweep(tmp_path, **content):
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "t", "base": str(CONFIGS / "case1.yaml"), **content}))
    return path


def comparable(rows):
    """Rows without the kernel's wall time (a column of summary.csv, a metric of the stats)."""
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows
            if row.get("metric") != "wall_time_s"]  # fmt: skip


def files_under(folder) -> int:
    return sum(len(names) for _, _, names in os.walk(folder))


def sweep_of(tmp_path, seeds=3, **extra):
    variants = {"thm1": {}, "pd": {"controller.type": "pd"}}
    return load_sweep(write_sweep(tmp_path, overrides=SHORT, seeds=seeds, variants=variants,
                                  **extra))  # fmt: skip


def test_the_layout_is_shards_above_the_threshold_and_a_bad_one_exits_2(tmp_path):
    assert resolve_layout("auto", SHARD_THRESHOLD) == "folders"
    assert resolve_layout("auto", SHARD_THRESHOLD + 1) == "shards"
    assert resolve_layout("folders", 10**5) == "folders"
    with pytest.raises(InputError, match="--layout"):
        resolve_layout("tables", 1)
    code, output = invoke("compare", write_sweep(tmp_path, overrides=SHORT), "--layout", "x")
    assert code == 2 and "--layout: expected one of auto, folders, shards" in output
    assert not (tmp_path / "results").exists()
    code, output = invoke("compare", "--help")
    assert code == 0 and f"shards above {SHARD_THRESHOLD} runs" in " ".join(output.split())
    # a 100,000-run sweep: a few hundred shards of at most a thousand runs
    assert 100 <= -(-100_000 // shard_size(100_000, 2)) <= 250
    assert shard_size(10, 2) == 2 and shard_size(1, 8) == 1


def test_shards_give_the_folders_summaries_tables_and_figures(tmp_path):
    sweep, runs = sweep_of(tmp_path)
    folders = run_sweep(sweep, runs, tmp_path / "f", workers=1, progress=False, layout="folders")
    shards = run_sweep(sweep, runs, tmp_path / "s", workers=2, progress=False, layout="shards")
    assert shards.executed == folders.executed == 6
    for name in ("summary.csv", "summary_stats.csv"):
        assert comparable(read_csv(tmp_path / "s" / name)) == comparable(
            read_csv(tmp_path / "f" / name)
        ), name
    assert (tmp_path / "s" / "table.md").read_text() == (tmp_path / "f" / "table.md").read_text()
    assert not (tmp_path / "s" / "runs").exists()
    envelopes = sorted(p.name for p in (tmp_path / "s" / "figures").glob("envelope_*"))
    assert envelopes == sorted(p.name for p in (tmp_path / "f" / "figures").glob("envelope_*"))
    assert len(envelopes) == 2
    # a shard holds each run's summary.json content and its curve
    shard = next((tmp_path / "s" / SHARD_DIR).glob("*.h5"))
    with h5py.File(shard) as f:
        run_id = f["run_id"].asstr()[0]
        summary = json.loads(f["summary"].asstr()[0])
        offsets, curve = f["curve_offsets"][...], f["curve"][...]
    on_disk = json.loads((tmp_path / "f" / "runs" / run_id / "summary.json").read_text())
    # the same but for the kernel's time, the provenance's clock, and no scenario.yaml to hash
    skip = ("wall_time_s", "provenance", "scenario_sha256")
    assert summary["scenario_sha256"] is None and on_disk["scenario_sha256"]
    assert {k: v for k, v in summary.items() if k not in skip} == {
        k: v for k, v in on_disk.items() if k not in skip}  # fmt: skip
    import numpy as np

    np.testing.assert_array_equal(
        curve[offsets[0] : offsets[1]], np.load(tmp_path / "f" / "runs" / run_id / "curve.npy")
    )


def test_shards_resume_skip_what_finished_and_rerun_what_changed(tmp_path):
    sweep, runs = sweep_of(tmp_path, seeds=4)
    out = tmp_path / "out"
    first = run_sweep(sweep, runs, out, workers=1, stop_after=3, progress=False, figures=False,
                      layout="shards")  # fmt: skip
    assert first.interrupted and not (out / "summary.csv").exists()
    second = run_sweep(sweep, runs, out, workers=1, resume=True, progress=False, figures=False,
                       layout="shards")  # fmt: skip
    assert (second.executed, second.reused) == (5, 3)
    again = run_sweep(sweep, runs, out, workers=2, resume=True, progress=False, figures=False,
                      layout="shards")  # fmt: skip
    assert (again.executed, again.reused) == (0, 8)
    whole = run_sweep(sweep, runs, tmp_path / "b", workers=2, progress=False, figures=False,
                      layout="shards")  # fmt: skip
    assert comparable(read_csv(out / "summary.csv")) == comparable(
        read_csv(tmp_path / "b" / "summary.csv")
    )
    assert whole.executed == 8
    # a changed scenario is a different run: its result is not reused
    changed = load_sweep(write_sweep(tmp_path, overrides={**SHORT, "controller.gamma": 0.9},
                                     seeds=4, variants={"thm1": {}, "pd": {"controller.type":
                                                                             "pd"}}))  # fmt: skip
    rerun = run_sweep(*changed, out, workers=1, resume=True, progress=False, figures=False,
                      layout="shards")  # fmt: skip
    assert (rerun.executed, rerun.reused) == (8, 0)


def test_a_damaged_or_unlisted_shard_is_not_trusted(tmp_path):
    sweep, runs = sweep_of(tmp_path, seeds=4)
    out = tmp_path / "out"
    run_sweep(sweep, runs, out, workers=1, progress=False, figures=False, layout="shards")
    shards = sorted((out / SHARD_DIR).glob("*.h5"))
    assert len(shards) >= 2
    with h5py.File(shards[0]) as f:
        damaged = len(f["run_id"])
    with open(shards[0], "r+b") as f:  # one byte flipped: the SHA-256 no longer matches
        f.seek(os.path.getsize(shards[0]) // 2)
        byte = f.read(1)
        f.seek(-1, os.SEEK_CUR)
        f.write(bytes([byte[0] ^ 0xFF]))
    orphan = out / SHARD_DIR / "shard-abc-00000.h5"  # a shard whose manifest line never came
    orphan.write_bytes(b"")
    with open(out / MANIFEST, "a") as f:
        f.write('{"shard": "shard-abc-0')  # a line cut by a kill
    again = run_sweep(sweep, runs, out, workers=1, resume=True, progress=False, figures=False,
                      layout="shards")  # fmt: skip
    assert (again.executed, again.reused) == (damaged, 8 - damaged)
    assert not orphan.exists()
    assert len(read_csv(out / "summary.csv")) == 8
    # the damaged shard is no longer listed after a completed fresh sweep
    run_sweep(sweep, runs, out, workers=1, progress=False, figures=False, layout="shards")
    assert not shards[0].exists()
    assert len(ShardStore(out).finished()) == 8


def test_a_fresh_sweep_keeps_the_old_results_until_it_completes(tmp_path):
    sweep, runs = sweep_of(tmp_path, seeds=2)
    out = tmp_path / "out"
    run_sweep(sweep, runs, out, workers=1, progress=False, figures=False, layout="shards")
    before = set((out / SHARD_DIR).glob("*.h5"))
    run_sweep(sweep, runs, out, workers=1, stop_after=1, progress=False, figures=False,
              layout="shards")  # fmt: skip
    assert before <= set((out / SHARD_DIR).glob("*.h5"))  # nothing old deleted yet
    # and a resume after that continues the fresh sweep, not the old one
    # a resume that does not complete keeps them too
    partly = run_sweep(sweep, runs, out, workers=1, resume=True, stop_after=1, progress=False,
                       figures=False, layout="shards")  # fmt: skip
    assert partly.interrupted and before <= set((out / SHARD_DIR).glob("*.h5"))
    resumed = run_sweep(sweep, runs, out, workers=1, resume=True, progress=False, figures=False,
                        layout="shards")  # fmt: skip
    assert (resumed.executed, resumed.reused) == (2, 2)
    assert not before & set((out / SHARD_DIR).glob("*.h5"))


@pytest.mark.slow
def test_a_sigkilled_sharded_sweep_resumes_to_the_whole_result_in_few_files(tmp_path):
    runs = 1000
    path = write_sweep(tmp_path, seeds=runs, overrides={"simulation.t_final": 0.05,
                                                         "output.plots": False})  # fmt: skip
    out = tmp_path / "out"
    command = [sys.executable, "-m", "robtrack", "compare", str(path), "--out", str(out),
               "--workers", "2", "-q", "--layout", "shards"]  # fmt: skip
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline and len(ShardStore(out).finished()) < 100:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(ShardStore(out).finished())
    assert 0 < done < runs
    result = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    rows = read_csv(out / "summary.csv")
    assert len(rows) == runs and {r["status"] for r in rows} == {"ok"}
    assert len({r["run_id"] for r in rows}) == runs
    assert f"reused {done}" in result.stdout + result.stderr
    assert files_under(out) < 150


@pytest.mark.parametrize("layout", ["folders", "shards"])
def test_a_result_from_other_robtrack_code_is_a_failure(tmp_path, monkeypatch, layout):
    from robtrack import batch

    real = batch.execute_batch

    def other_install(tasks):
        rows = real(tasks)
        for row in rows:
            if row["run_id"].endswith("seed001"):
                row["summary"]["provenance"]["code_hash"] = "0123456789abcdef"
        return rows

    monkeypatch.setattr(batch, "execute_batch", other_install)
    sweep, runs = sweep_of(tmp_path, seeds=2)
    outcome = run_sweep(sweep, runs, tmp_path / "out", workers=1, progress=False,
                        figures=False, layout=layout)  # fmt: skip
    failed = [row for row in outcome.rows if row["status"] == "error"]
    assert [row["run_id"] for row in failed] == [r.run_id for r in runs if r.seed == 1]
    assert "ran robtrack code 0123456789abcdef" in failed[0]["error"]
    assert "install the same robtrack on every worker" in failed[0]["error"]
