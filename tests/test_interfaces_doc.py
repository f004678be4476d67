"""docs/interfaces.md documents exactly what robtrack writes: every summary.json key, trace.h5
dataset and attribute, and summary.csv column that a run or a sweep produces is in its tables."""

from __future__ import annotations

import json
import re

import h5py
from tests.conftest import CONFIGS, ROOT
from tests.test_cli import robtrack

DOC = (ROOT / "docs" / "interfaces.md").read_text(encoding="utf-8")


def section(title: str) -> str:
    start = DOC.index(title)
    end = DOC.find("\n## ", start + 1)
    following = DOC.find("\n### ", start + 1)
    ends = [e for e in (end, following) if e > 0]
    return DOC[start : min(ends) if ends else len(DOC)]


def documented_names(text: str) -> set[str]:
    """Every `name` in the first column of the section's table rows (split at commas)."""
    names = set()
    for line in text.splitlines():
        if line.startswith("| `"):
            first = line.split("|")[1]
            names.update(re.findall(r"`([^`]+)`", first))
    return names


def test_summary_trace_and_csv_are_documented(tmp_path):
    proc = robtrack("compare", write_sweep(tmp_path), "--out", tmp_path / "out", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = (tmp_path / "out" / "runs").iterdir()
    summary = json.loads((run_dir / "summary.json").read_text())
    summary_doc = documented_names(section("### `summary.json`"))
    assert set(summary) <= summary_doc, set(summary) - summary_doc
    with h5py.File(run_dir / "trace.h5") as f:
        datasets, attributes = set(f), set(f.attrs)
    trace_section = section("### `trace.h5`")
    assert datasets <= documented_names(trace_section), datasets - documented_names(trace_section)
    for name in attributes:
        assert f"`{name}`" in trace_section, name
    header = (tmp_path / "out" / "summary.csv").read_text().splitlines()[0].split(",")
    csv_doc = section("## The sweep folder")
    assert "`<key>_<joint>`" in csv_doc and "one column per grid path" in csv_doc
    for column in header:
        per_joint = re.fullmatch(r"(.+)_(\d+)", column)
        documented = (
            f"`{column}`" in csv_doc
            or column == "observer.eps"  # the sweep's grid path
            or (per_joint is not None and per_joint.group(1) in summary_doc)
        )
        assert documented, column


def write_sweep(tmp_path):
    import yaml

    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({
        "name": "doc", "base": str(CONFIGS / "case1.yaml"), "seeds": 1,
        "overrides": {"simulation.t_final": 0.3}, "grid": {"observer.eps": [0.005]},
    }))  # fmt: skip
    return path


def test_a_trace_opens_in_xarray_and_pandas_with_named_dimensions(tmp_path):
    import numpy as np

    import robtrack

    proc = robtrack_run(tmp_path)
    assert proc.returncode == 0, proc.stderr
    ds = robtrack.load_trace(tmp_path / "trace.h5")
    assert ds["q"].dims == ("time", "joint") and ds["switch_times"].dims == ("switch",)
    assert ds["tau"].attrs["units"] == "N*m" and ds["tau"].attrs["long_name"]
    assert ds.attrs["status"] == "ok" and ds.attrs["seed"] == 16 and ds.attrs["dt"] == 2e-4
    assert list(ds["joint_name"].values.astype(str)) == ["joint 1", "joint 2"]
    trace = robtrack.read_trace(tmp_path / "trace.h5")
    np.testing.assert_array_equal(ds["e"].values, trace.e)
    frame = trace.to_pandas()
    assert frame.index.name == "time" and list(frame.columns[:2]) == ["q_1", "q_2"]
    np.testing.assert_array_equal(frame["tau_2"].to_numpy(), trace.tau[:, 1])


def robtrack_run(out):
    return robtrack("run", CONFIGS / "case1.yaml", "--out", out, "--no-plots",
                    "--set", "simulation.t_final=0.5")  # fmt: skip


def test_compressed_traces_read_back_the_same(tmp_path):
    import h5py
    import numpy as np

    import robtrack as rt

    sets = ["--set", "simulation.t_final=1"]
    plain = robtrack(
        "run", CONFIGS / "case1.yaml", "--out", tmp_path / "plain", "--no-plots", *sets
    )
    packed = robtrack("run", CONFIGS / "case1.yaml", "--out", tmp_path / "gzip", "--no-plots",
                      *sets, "--set", "output.compression=gzip")  # fmt: skip
    assert plain.returncode == packed.returncode == 0, packed.stderr
    with h5py.File(tmp_path / "gzip" / "trace.h5") as f:
        assert f["tau"].compression == "gzip" and f["switch_times"].compression is None
    a, b = (rt.read_trace(tmp_path / d / "trace.h5") for d in ("plain", "gzip"))
    np.testing.assert_array_equal(a.tau, b.tau)
    assert rt.load_trace(tmp_path / "gzip" / "trace.h5")["q"].dims == ("time", "joint")
