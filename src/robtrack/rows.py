"""Sweep rows: one summary.csv row per run, grouped by (variant, grid cell), their statistics,
the comparison table, and the CSV they are written as.

Everything here works on rows (dicts of a run's labels and metrics), whichever layout the sweep
used and whether it is running or finished, so the figures (:mod:`robtrack.plots`) and the
report read sweeps without importing the runner (:mod:`robtrack.batch`).
"""

from __future__ import annotations

import csv
import io
import math
import re
import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robtrack.io import write_text

if TYPE_CHECKING:
    from robtrack.sweep import RunSpec

#: vector metrics of summary.json, expanded to one column per joint
VECTOR_METRICS = (
    "max_abs_error_final",
    "rms_error",
    "rms_error_final",
    "rms_error_transient",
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


def summary_row(run: RunSpec, result: dict[str, Any]) -> dict[str, Any]:
    """One row of summary.csv."""
    row: dict[str, Any] = {"run_id": run.run_id, "variant": run.variant}
    row.update(run.grid_values)
    summary = result["summary"] or {}
    row.update({"seed": run.seed, "status": result["status"], "error": result["error"],
                "divergence_reason": summary.get("divergence_reason") or "",
                "divergence_time": _blank_if_none(summary.get("divergence_time")),
                "scenario_hash": run.scenario_hash})  # fmt: skip
    # the verdicts at the shorter horizons of output.drift_horizons, as "300 s: settled; …"
    at = summary.get("drift_verdict_at") or {}
    row["drift_verdicts_at"] = "; ".join(f"{h} s: {v}" for h, v in at.items())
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
                           "divergence_censored", "drift_verdicts_at"})  # fmt: skip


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
    ("rms_error_transient", "RMS e transient [rad]"),
    ("rms_error_final", "RMS e final [rad]"),
    ("rms_error", "RMS e whole run [rad]"),
    ("max_abs_error_final", "max |e| final [rad]"),
    ("peak_torque", "peak |τ| [N·m]"),
    ("torque_range", "torque range [N·m]"),
    ("torque_range_after_transient", "torque range after transient [N·m]"),
    ("torque_variation_rate", "τ variation [N·m/s]"),
    ("torque_high_frequency_share", "τ power above chatter frequency"),
    ("velocity_estimate_error_rms", "velocity-estimate error [rad/s]"),
)


#: the metrics table.md shows with the 95 % bootstrap interval of their median (robtrack.stats)
INTERVAL_METRICS = frozenset({"rms_error_final"})


def _joint_columns(rows: list[dict[str, Any]], key: str) -> list[str]:
    pattern = re.compile(rf"^{key}_(\d+)$")
    found = {k for r in rows for k in r if pattern.match(k)}
    return sorted(found, key=lambda k: int(k.rsplit("_", 1)[1]))


#: table.md lists at most this many diverged or failed runs by name
MAX_LISTED = 200


#: table.md's tables, each narrow enough for a page: the runs' counts, then the metrics of
#: TABLE_METRICS in two groups (the tracking error, the torque)
TABLE_GROUPS = (
    ("Tracking", ("rms_error_transient", "rms_error_final", "rms_error", "max_abs_error_final",
                  "velocity_estimate_error_rms")),
    ("Torque", ("peak_torque", "torque_range", "torque_range_after_transient",
                "torque_variation_rate", "torque_high_frequency_share")),
)  # fmt: skip


def comparison_table(rows: list[dict[str, Any]], grid_paths: Sequence[str] = ()) -> str:
    """Markdown: one row per (variant, grid cell) in three tables, its ok / diverged / failed
    counts and drift verdicts, then the median over its ok runs of each metric, per joint
    (joint 1 / joint 2 / …), the tracking error apart from the torque (:data:`TABLE_GROUPS`).
    Diverged and failed runs are listed under the tables instead of entering the medians."""
    labels = {metric: label.replace("|", "\\|") for metric, label in TABLE_METRICS}
    keys = ["variant", *grid_paths]

    def table(columns: Sequence[str]) -> list[str]:
        header = [*keys, *columns]
        return ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]

    lines = table(["ok", "diverged", "failed", "drift of the ok runs"])
    groups = {title: table([labels[m] for m in metrics]) for title, metrics in TABLE_GROUPS}
    left_out: list[str] = []
    for key, group in group_rows(rows, grid_paths).items():
        counts = status_counts(group)
        ok = [r for r in group if r["status"] == "ok"]
        cells = []
        for metric, _ in TABLE_METRICS:
            # a blank or NaN cell is a metric a run could not measure: left out of the median
            columns = [[float(r[k]) for r in ok if r[k] not in ("", None)]
                       for k in _joint_columns(ok, metric)]  # fmt: skip
            if metric in INTERVAL_METRICS and len(ok) > 1:
                # the steady-state error with the bootstrap interval of its median
                from robtrack.stats import median_interval

                parts = [median_interval(c) for c in columns]
                cells.append(" / ".join(f"{mid:.4g} [{low:.3g}, {high:.3g}]"
                                        for mid, low, high in parts) or "–")  # fmt: skip
                continue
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
        lines.append("| " + " | ".join([*key, *counts_cells]) + " |")
        by_metric = dict(zip((m for m, _ in TABLE_METRICS), cells, strict=True))
        for title, metrics in TABLE_GROUPS:
            groups[title].append("| " + " | ".join([*key, *(by_metric[m] for m in metrics)])
                                 + " |")  # fmt: skip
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
    for title, group in groups.items():
        text += f"\n{title}:\n\n" + "\n".join(group) + "\n"
    text += (
        "\nMedians over the runs that finished ok; per joint, joint 1 / joint 2 / …; the "
        "final-window RMS e with the 95 % bootstrap interval of its median "
        "(robtrack.stats.median_interval) where a row has two runs or more.\n"
    )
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
