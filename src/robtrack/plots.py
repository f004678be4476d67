"""Figures of a run, in the layout of the paper's Figures 3 and 4.

``tracking.png``: (a) tracking error, (b) control effort, (c) switching signal;
``estimate.png``: the adaptive estimate φ̂ or Ŷ; ``observer.png``: the observer's velocity error.
Intervals where a load other than load 1 is active are shaded on every time axis.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robtrack.io import write_atomically_with
from robtrack.trace import Trace

#: the paper's column width [in]; figures stay legible at that size
COLUMN_WIDTH = 3.5


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: above this many intervals of σ ≠ 1 a run's figures shade none (the shading would be a solid
#: block) and the σ panel shows switches per window instead of σ itself
MAX_SHADED = 150


def _dense_switching(trace: Trace) -> bool:
    return trace.switch_times.size > 2 * MAX_SHADED


def _shade_loads(ax, trace: Trace) -> None:
    """Shade the intervals where σ ≠ 1, so the switching instants are visible on every axis
    (not when switching is dense: see :data:`MAX_SHADED`)."""
    if trace.sigma.size == 0 or _dense_switching(trace):
        return
    other = trace.sigma != 1
    edges = np.flatnonzero(np.diff(other.astype(int)))
    starts = list(trace.time[edges + 1][other[edges + 1]])
    stops = list(trace.time[edges + 1][~other[edges + 1]])
    if other[0]:
        starts.insert(0, trace.time[0])
    if len(stops) < len(starts):
        stops.append(trace.time[-1])
    for a, b in zip(starts, stops, strict=False):
        ax.axvspan(a, b, color="0.85", lw=0, zorder=0)


def _title(trace: Trace, text: str) -> str:
    lines = [text]
    if trace.diverged:
        lines[0] += f" [diverged at t = {trace.time[-1]:.3f} s]"
    if trace.non_realizable:
        lines.append(f"[non-realizable: {'; '.join(trace.non_realizable)}]")
    lines += [note for note in trace.notes if note.startswith("WARNING")]
    return "\n".join(lines)


#: the figure formats robtrack writes (``output.figure_format``, ``robtrack plot --format``)
FORMATS = ("png", "pdf", "svg")


def _save(fig, path: Path, fmt: str = "png") -> Path:
    path = path.with_suffix(f".{fmt}")
    write_atomically_with(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=150))
    _pyplot().close(fig)
    return path


#: above this many samples a curve is drawn as its min/max envelope over bins (same look, a
#: fraction of the points): a 300 s run records 300 001 samples
MAX_POINTS = 20_000
#: runs longer than this [s] draw |e| on a log axis
LONG_RUN_S = 200.0
#: joint j's line style, so that lines differ by more than colour (colour-blind-safe)
LINE_STYLES = ("-", "--", ":", "-.")


def _style(j: int) -> dict:
    return {"color": f"C{j % 10}", "linestyle": LINE_STYLES[j % len(LINE_STYLES)]}


def _decimated(time: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(time, values) as min/max pairs over bins when there are more than MAX_POINTS samples,
    keeping every extreme a reader would see at the figure's resolution (vectorised: a 3,000 s
    run's 3 million samples bin in milliseconds)."""
    if time.size <= MAX_POINTS:
        return time, values
    bins = MAX_POINTS // 2
    width = -(-time.size // bins)  # samples per bin; the last bin may be shorter
    padded = np.full(bins * width, np.nan)
    padded[: values.size] = values
    rows = padded.reshape(bins, width)
    keep = ~np.all(np.isnan(rows), axis=1)
    rows = rows[keep]
    base = np.flatnonzero(keep) * width
    lo, hi = base + np.nanargmin(rows, axis=1), base + np.nanargmax(rows, axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    index = np.column_stack([first, second]).ravel()
    index = index[np.concatenate([[True], np.diff(index) != 0])]  # lo == hi: once
    return time[index], values[index]


def _upper_envelope(time: np.ndarray, values: np.ndarray, bins: int = 1000) -> tuple:
    """(bin end times, the largest value in each of ``bins`` bins): a long run's envelope."""
    width = max(1, -(-time.size // bins))
    count = -(-time.size // width)
    padded = np.full(count * width, -np.inf)
    padded[: values.size] = values
    ends = np.minimum(np.arange(1, count + 1) * width, time.size) - 1
    return time[ends], np.maximum(padded.reshape(count, width).max(axis=1), 1e-12)


def _line(ax, time: np.ndarray, values: np.ndarray, **kwargs) -> None:
    ax.plot(*_decimated(time, values), **kwargs)


def _shading_legend(ax, trace: Trace | None = None) -> None:
    from matplotlib.patches import Patch

    handles, _ = ax.get_legend_handles_labels()
    if trace is None or not _dense_switching(trace):
        handles.append(Patch(color="0.85", label="load σ ≠ 1 active"))
    ax.legend(handles=handles, loc="upper right", fontsize=7)


def _switching_panel(ax, trace: Trace) -> None:
    """σ as a step through its switches (a point per switch, not per sample), or, when the
    switching is dense, the number of switches per window."""
    t0, t1 = float(trace.time[0]), float(trace.time[-1])
    if _dense_switching(trace):
        counts, edges = np.histogram(trace.switch_times, bins=100, range=(t0, t1))
        ax.stairs(counts, edges, color="k", lw=0.9)
        ax.set_ylabel(f"switches\nper {(t1 - t0) / 100:.3g} s")
        return
    times = np.concatenate([[t0], trace.switch_times, [t1]])
    first = trace.sigma[0] if trace.sigma.size else 1
    loads = np.concatenate(
        [
            [first],
            trace.switch_loads,
            [trace.switch_loads[-1] if trace.switch_loads.size else first],
        ]
    )
    ax.step(times, loads, where="post", color="k", lw=0.9)
    ax.set_ylabel(r"$\sigma$")
    ax.set_yticks(sorted(set(trace.sigma.tolist())) or [1])


def _torque_limits(ax, trace: Trace, values: np.ndarray) -> None:
    """A diverged run's torque axis scaled by the torque before its final spike, the spike
    written on the panel and the divergence marked (else the 180 s before a ±10⁴ N·m spike are
    a flat line)."""
    if not trace.diverged or trace.time.size < 10:
        return
    t_end = float(trace.time[-1])
    before = trace.time < t_end - max(1.0, 0.01 * (t_end - float(trace.time[0])))
    if before.sum() < 2:
        return
    usual = float(np.nanmax(np.abs(values[before])))
    peak = float(np.nanmax(np.abs(values)))
    if usual > 0 and peak > 3.0 * usual:
        ax.set_ylim(-1.3 * usual, 1.3 * usual)
        ax.text(0.995, 0.04, f"reaches {peak:.3g} N·m at divergence (clipped)",
                transform=ax.transAxes, ha="right", fontsize=7)  # fmt: skip
    ax.axvline(t_end, color="r", lw=0.8, ls="--")


def _facts(trace: Trace) -> dict:
    """The controller and observer of the run (from its resolved scenario)."""
    tree = trace.scenario
    return {"controller": tree.get("controller", {}).get("type", ""),
            "observer": tree.get("observer", {}).get("type", "hgo")}  # fmt: skip


def plot_tracking(trace: Trace, path: Path, name: str = "", fmt: str = "png") -> Path:
    """The paper's layout, one joint per torque panel: (a) tracking error [rad], (b…) each
    joint's control effort [N·m], then σ."""
    plt = _pyplot()
    n = trace.joints
    fig, axes = plt.subplots(
        2 + n, 1, sharex=True, figsize=(2 * COLUMN_WIDTH, 3.0 + 1.9 * n),
        gridspec_kw={"height_ratios": [3] + [2] * n + [1.2]},
    )  # fmt: skip
    # a long run's error on a log axis of |e_j|: its slow growth is invisible on a linear one
    long_run = trace.time[-1] - trace.time[0] > LONG_RUN_S
    for j in range(n):
        if long_run:  # its upper envelope: the zero crossings would fill a log axis
            axes[0].plot(*_upper_envelope(trace.time, np.abs(trace.e[:, j])), lw=0.9,
                         label=f"max $|e_{j + 1}|$ per bin", **_style(j))  # fmt: skip
        else:
            _line(axes[0], trace.time, trace.e[:, j], lw=0.9, label=f"$e_{j + 1}$", **_style(j))
        _line(axes[1 + j], trace.time, trace.tau[:, j], lw=0.6, **_style(j))
        axes[1 + j].set_ylabel(rf"$\tau_{j + 1}$ [N·m]")
        _torque_limits(axes[1 + j], trace, trace.tau[:, j])
    if long_run:
        axes[0].set_yscale("log")
    _switching_panel(axes[-1], trace)
    axes[0].set_ylabel("|tracking error| [rad]" if long_run else "tracking error [rad]")
    axes[-1].set_xlabel("time [s]")
    for k, ax in enumerate(axes):
        _shade_loads(ax, trace)
        ax.grid(alpha=0.3)
        ax.text(0.005, 0.97, f"({chr(ord('a') + k)})", transform=ax.transAxes, va="top",
                fontsize=9)  # fmt: skip
    _shading_legend(axes[0], trace)
    axes[0].set_title(
        _title(trace, f"{name}: tracking error, control effort, switching signal"), fontsize=9
    )
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_estimate(trace: Trace, path: Path, name: str = "", fmt: str = "png") -> Path:
    """The adaptive estimate (φ̂ for Theorem 1, Ŷ for Theorem 2)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(2 * COLUMN_WIDTH, 2.6))
    _shade_loads(ax, trace)
    _line(ax, trace.time, trace.estimate, color="C2", lw=1.0, label="estimate")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("adaptive estimate [-]")
    ax.grid(alpha=0.3)
    _shading_legend(ax, trace)
    ax.set_title(_title(trace, f"{name}: adaptive estimate"), fontsize=9)
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_observer(trace: Trace, path: Path, name: str = "", fmt: str = "png") -> Path:
    """The observer's velocity error ê2 − ė [rad/s], one panel per joint, on a linear axis
    whose range leaves out the peaking transient (its extent is written on the panel)."""
    plt = _pyplot()
    n = trace.joints
    err = trace.velocity_error
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(2 * COLUMN_WIDTH, 1.2 + 1.6 * n),
                             squeeze=False)  # fmt: skip
    settled = trace.time >= trace.time[0] + 0.02 * (trace.time[-1] - trace.time[0])
    for j, ax in enumerate(axes[:, 0]):
        _shade_loads(ax, trace)
        _line(ax, trace.time, err[:, j], lw=0.7, label=rf"$\hat e_{{2,{j + 1}}} - \dot e_{j + 1}$",
              **_style(j))  # fmt: skip
        late = err[settled, j] if settled.any() else err[:, j]
        bound = float(np.nanmax(np.abs(late))) if late.size else 1.0
        peak = float(np.nanmax(np.abs(err[:, j])))
        if bound > 0 and peak > 1.5 * bound:
            ax.set_ylim(-1.2 * bound, 1.2 * bound)
            ax.text(0.995, 0.04, f"start-up peaking up to {peak:.3g} rad/s clipped",
                    transform=ax.transAxes, ha="right", fontsize=7)  # fmt: skip
        ax.set_ylabel("[rad/s]")
        ax.grid(alpha=0.3)
        _shading_legend(ax, trace)
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(_title(trace, f"{name}: observer velocity error"), fontsize=9)
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_lyapunov(trace: Trace, path: Path, name: str = "", fmt: str = "png") -> Path:
    """EᵀPE with E = [e; ė] (true ė) on a log scale: the quantity the proofs bound."""
    plt = _pyplot()
    de = trace.dq - np.gradient(trace.q_d, trace.time, axis=0)
    E = np.hstack([trace.e, de])
    P = trace.P if trace.P is not None else np.eye(E.shape[1])
    value = np.einsum("ti,ij,tj->t", E, P, E)
    fig, ax = plt.subplots(figsize=(2 * COLUMN_WIDTH, 2.6))
    _shade_loads(ax, trace)
    _line(ax, trace.time, np.maximum(value, 1e-300), color="C3", lw=0.9, label=r"$E^TPE$")
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$E^\top P E$ [-]")
    ax.grid(alpha=0.3, which="both")
    _shading_legend(ax, trace)
    ax.set_title(_title(trace, f"{name}: $E^TPE$ with the controller's P"), fontsize=9)
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_run(trace: Trace, out_dir: str | Path, name: str = "", fmt: str = "png") -> list[Path]:
    """The figures that apply to this run, into ``out_dir``; returns their paths.

    ``tracking.png`` always; ``estimate.png`` only for the adaptive laws, ``lyapunov.png`` only
    for the laws that use P; ``observer.png`` only with an observer the law uses (ADRC and the
    dirty-derivative PD estimate the velocity themselves). None for a run that recorded fewer
    than two samples: there is no curve to draw.
    """
    from robtrack.controllers import ADAPTIVE, CONTROLLERS, NEEDS_P

    if trace.time.size < 2:
        return []
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    facts = _facts(trace)
    paths = [plot_tracking(trace, out_dir / "tracking.png", name, fmt)]
    if facts["controller"] in ADAPTIVE:
        paths.append(plot_estimate(trace, out_dir / "estimate.png", name, fmt))
    spec = CONTROLLERS.get(facts["controller"])
    if facts["observer"] != "none" and (spec is None or spec.uses_observer):
        paths.append(plot_observer(trace, out_dir / "observer.png", name, fmt))
    if facts["controller"] in NEEDS_P:
        paths.append(plot_lyapunov(trace, out_dir / "lyapunov.png", name, fmt))
    return paths


# --- sweeps ----------------------------------------------------------------------------------


#: an envelope is drawn over at most this many ok runs of a unit (the first ones; said in its title)
MAX_ENVELOPE_RUNS = 5000


def folder_curves(out_dir: str | Path) -> Callable[[Sequence[str]], Iterator[tuple[str, Any]]]:
    """The curves of a folder-layout sweep: ``runs/<id>/curve.npy`` for the ids that have one."""

    def load(run_ids: Sequence[str]) -> Iterator[tuple[str, Any]]:
        for run_id in run_ids:
            path = Path(out_dir) / "runs" / run_id / "curve.npy"
            if path.is_file():
                yield run_id, np.load(path)

    return load


def plot_sweep(
    rows: list[dict], runs: list, out_dir: str | Path, grid_paths: list[str] | None = None,
    fmt: str = "png",
    curves: Callable[[Sequence[str]], Iterator[tuple[str, Any]]] | None = None,
) -> list[Path]:  # fmt: skip
    """A sweep's figures, one unit per (variant, grid cell): the envelope of ‖e(t)‖ across the
    unit's runs that finished ok, box plots of the final error and peak torque per unit, and
    (when traces were kept and there are at most four units) the paper's Figures 5–6 layout
    comparing each unit's first ok run per link. Diverged runs are left out and counted.
    ``fmt`` is one of :data:`FORMATS`; ``curves(run_ids)`` yields (run id, curve) pairs for
    those of the ids that have one (default: the folder layout's, :func:`folder_curves`)."""
    from robtrack.names import slug
    from robtrack.rows import group_label, group_rows, status_counts

    grid_paths = grid_paths or []
    out = Path(out_dir) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    load = curves or folder_curves(out_dir)
    groups = group_rows(rows, grid_paths)
    first_ok: dict[str, str] = {}
    for key, group in groups.items():
        label = group_label(key, grid_paths)
        counts = status_counts(group)
        ok_ids = [row["run_id"] for row in group if row["status"] == "ok"]
        found = list(load(ok_ids[:MAX_ENVELOPE_RUNS]))
        if found:
            first_ok.setdefault(label, found[0][0])
            name = "envelope_" + "__".join(slug(part) for part in key) + ".png"
            shown = [curve for _, curve in found]
            paths.append(plot_envelope(shown, out / name, label, counts, fmt, len(ok_ids)))
    paths.append(plot_boxplots(rows, grid_paths, out / "boxplots.png", fmt))
    if 2 <= len(first_ok) <= 4:
        from robtrack.io import read_trace

        traces = {}
        for label, run_id in first_ok.items():
            trace_path = Path(out_dir) / "runs" / run_id / "trace.h5"
            if trace_path.is_file():
                traces[label] = read_trace(trace_path)
        if len(traces) >= 2:
            paths.extend(plot_comparison(traces, out, fmt))
    return paths


def _left_out(counts: dict[str, int]) -> str:
    parts = [f"{counts[k]} {word}" for k, word in (("diverged", "diverged"), ("error", "failed"))
             if counts[k]]  # fmt: skip
    return f" ({', '.join(parts)}: left out)" if parts else ""


def plot_envelope(
    curves: list[np.ndarray], path: Path, name: str, counts: dict[str, int] | None = None,
    fmt: str = "png", ok_runs: int | None = None,
) -> Path:  # fmt: skip
    """Median and 5–95 % band of ‖e(t)‖ [rad] across runs (curves of (time, ‖e‖) columns);
    ``ok_runs`` is how many ok runs the unit has when the curves are only the first of them."""
    plt = _pyplot()
    length = min(c.shape[0] for c in curves)
    time = curves[0][:length, 0]
    values = np.array([c[:length, 1] for c in curves])
    fig, ax = plt.subplots(figsize=(2 * COLUMN_WIDTH, 2.8))
    lo, med, hi = np.percentile(values, [5, 50, 95], axis=0)
    ax.fill_between(time, lo, hi, color="C0", alpha=0.3, lw=0, label="5–95 %")
    ax.plot(time, med, color="C0", lw=1.0, label="median")
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\|e(t)\|$ [rad]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper right", fontsize=8)
    across = f"{len(curves)} ok runs"
    if ok_runs is not None and ok_runs > len(curves):
        across = f"the first {len(curves)} of {ok_runs} ok runs"
    title = f"{name}: tracking error across {across}{_left_out(counts or {})}"
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, path, fmt)


def _metric(row: dict, key: str) -> float:
    values = [float(v) for k, v in row.items() if k.startswith(key + "_") and v not in ("", None)]
    return max(values) if values else float("nan")


def plot_boxplots(rows: list[dict], grid_paths: list[str], path: Path, fmt: str = "png") -> Path:
    """Final error and peak torque (each the max over joints) per (variant, grid cell), over
    the runs that finished ok; the tick labels count the runs left out."""
    from robtrack.rows import group_label, group_rows, status_counts

    plt = _pyplot()
    groups = group_rows(rows, grid_paths)
    labels = []
    for key, group in groups.items():
        counts = status_counts(group)
        extra = f"\n{counts['diverged']} diverged" if counts["diverged"] else ""
        extra += f"\n{counts['error']} failed" if counts["error"] else ""
        labels.append(f"{group_label(key, grid_paths, sep=chr(10))}\nn={counts['ok']}{extra}")
    width = max(2 * COLUMN_WIDTH, 0.7 * len(groups) + 1.5)
    fig, axes = plt.subplots(1, 2, figsize=(width, 3.2))
    for ax, key, label in ((axes[0], "max_abs_error_final", "max |e| over the final window [rad]"),
                           (axes[1], "peak_torque", "peak |τ| [N·m]")):  # fmt: skip
        data = [[_metric(r, key) for r in group if r["status"] == "ok"]
                for group in groups.values()]  # fmt: skip
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=labels)
        # no offset axis: with one run per box a 5e-5 rad difference filled the whole height
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.set_ylabel(label + " (max over joints)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(axis="x", labelrotation=0 if len(groups) <= 4 else 60, labelsize=6)
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_comparison(traces: dict[str, Trace], out: Path, fmt: str = "png") -> list[Path]:
    """The paper's Figures 5–6 layout: per link, (a) tracking error and (b) control effort of
    each controller on shared axes."""
    plt = _pyplot()
    paths = []
    first = next(iter(traces.values()))
    for j in range(first.joints):
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(2 * COLUMN_WIDTH, 4.5))
        for k, (name, trace) in enumerate(traces.items()):
            axes[0].plot(trace.time, trace.e[:, j], lw=0.9, color=f"C{k}", label=name)
            axes[1].plot(trace.time, trace.tau[:, j], lw=0.6, color=f"C{k}", label=name)
        _shade_loads(axes[0], first)
        _shade_loads(axes[1], first)
        axes[0].set_ylabel(f"$e_{j + 1}$ [rad]")
        axes[1].set_ylabel(rf"$\tau_{j + 1}$ [N·m]")
        axes[1].set_xlabel("time [s]")
        for label, ax in zip("ab", axes, strict=True):
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
            ax.text(0.005, 0.97, f"({label})", transform=ax.transAxes, va="top", fontsize=9)
        seed = first.scenario.get("switching", {}).get("seed")
        title = (
            f"link {j + 1}: "
            + " vs ".join(traces)
            + (f" (switching seed {seed})" if seed is not None else "")
        )
        if "hinf" in traces:
            title += "\n(hinf: Chen, Lee & Feng 1994, standing in for the paper's unprinted ref 25)"
        axes[0].set_title(title, fontsize=9)
        fig.tight_layout()
        paths.append(_save(fig, out / f"comparison_link{j + 1}.png", fmt))
    return paths


def plot_sensing_heatmap(cells: list[dict], path: Path, fmt: str = "png") -> Path:
    """The sensing grid as a heat map: one panel per control period, ε across and the encoder
    down, each cell coloured by its median max |e| over the last window (largest joint, log
    colour scale) with the value written in it; a cell whose runs all diverged is grey and
    says so, one with some diverged runs counts them (``cells`` from
    :func:`robtrack.report.sensing_cells`)."""
    plt = _pyplot()
    from matplotlib.colors import LogNorm

    periods = list(dict.fromkeys(c["period"] for c in cells))
    eps = sorted({c["eps"] for c in cells})
    counts = list(dict.fromkeys(c["counts"] for c in cells))
    errors = [max(c["error"]) for c in cells if c["error"] is not None
              and np.isfinite(c["error"]).all() and max(c["error"]) > 0]  # fmt: skip
    norm = LogNorm(min(errors), max(errors)) if errors and min(errors) < max(errors) else None
    fig, axes = plt.subplots(1, len(periods), figsize=(2 * COLUMN_WIDTH, 0.6 + 0.45 * len(counts)),
                             sharey=True, squeeze=False)  # fmt: skip
    image = None
    for ax, period in zip(axes[0], periods, strict=True):
        grid = np.full((len(counts), len(eps)), np.nan)
        for c in (c for c in cells if c["period"] == period):
            i, j = counts.index(c["counts"]), eps.index(c["eps"])
            worst = None if c["error"] is None else max(c["error"])
            if worst is not None and np.isfinite(worst) and worst > 0:
                grid[i, j] = worst
            text = "all\ndiverged" if not c["ok"] else f"{worst:.2g}"
            if c["ok"] and c["diverged"]:
                text += f"\n{len(c['diverged'])} div."
            dark = norm is not None and np.isfinite(grid[i, j]) and norm(grid[i, j]) > 0.5
            ax.text(j, i, text, ha="center", va="center", fontsize=6,
                    color="white" if dark else "black")  # fmt: skip
        ax.set_facecolor("0.85")  # a cell with nothing measured shows the axes' grey
        image = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis_r", norm=norm, aspect="auto")
        ax.set_xticks(range(len(eps)), [f"{e:g}" for e in eps], fontsize=7)
        ax.set_yticks(
            range(len(counts)),
            ["exact q" if k is None else f"{k} counts" for k in counts],
            fontsize=7,
        )
        ax.set_xlabel("ε [s]")
        ax.set_title("continuous control" if period is None else
                     f"sampled, T = {period * 1e3:g} ms", fontsize=8)  # fmt: skip
    if image is not None and norm is not None:
        from matplotlib.ticker import NullFormatter

        bar = fig.colorbar(image, ax=list(axes[0]), label="max |e| final [rad]", shrink=0.9)
        bar.ax.yaxis.set_minor_formatter(NullFormatter())  # the decades alone: readable
        bar.ax.tick_params(labelsize=7)
    return _save(fig, path, fmt)


def plot_remedies(studies: dict[str, list[dict]], path: Path, fmt: str = "png") -> Path:
    """Each remedy's error against its chattering, one panel per study (label → points): x the
    median share of the torque's power above the chatter frequency, y the median max |e| over
    the last window (largest joint each); filled where every run settled at every checked
    horizon, open where it settled only at the last, × where a run diverged or did not settle
    (placed at its median error where any run finished). Each point is named."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(studies), figsize=(2 * COLUMN_WIDTH, 2.8), sharey=True,
                             squeeze=False)  # fmt: skip
    shapes = {"every": {"marker": "o"}, "last": {"marker": "o", "facecolors": "none"},
              "not": {"marker": "x"}}  # fmt: skip
    labels = {"every": "settled at every horizon", "last": "settled at the last only",
              "not": "diverged or not settled"}  # fmt: skip
    for ax, (title, points) in zip(axes[0], studies.items(), strict=True):
        shown = [p for p in points if p["error"] is not None and p["share"] is not None
                 and p["error"] > 0 and p["share"] > 0]  # fmt: skip
        for outcome, style in shapes.items():
            chosen = [p for p in shown if p["outcome"] == outcome]
            if chosen:
                ax.scatter([p["share"] for p in chosen], [p["error"] for p in chosen], s=18,
                           color="C0" if outcome != "not" else "C3", label=labels[outcome],
                           **style)  # fmt: skip
        for p in shown:
            ax.annotate(p["name"], (p["share"], p["error"]), fontsize=5, xytext=(2, 2),
                        textcoords="offset points")  # fmt: skip
        lost = [p["name"] for p in points if p not in shown]
        if shown:
            from matplotlib.ticker import NullFormatter

            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):  # the decades alone: minor labels overlapped
                axis.set_minor_formatter(NullFormatter())
            ax.legend(fontsize=6)
        else:
            ax.text(0.5, 0.5, "nothing finished", transform=ax.transAxes, ha="center")
        ax.set_xlabel("τ power above the chatter frequency")
        ax.set_title(title + (f"\n(no run finished: {', '.join(lost)})" if lost else ""),
                     fontsize=7)  # fmt: skip
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("max |e| final [rad]")
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_sensing(cells: list[dict], path: Path, fmt: str = "png") -> Path:
    """The observer's velocity-estimate error against ε, one line per encoder resolution, one
    panel per control period (``cells`` from :func:`robtrack.report.sensing_cells`: medians
    over the ok runs of each cell; a cell whose runs all diverged is marked × at the top)."""
    plt = _pyplot()

    def measured(cell: dict) -> bool:  # ok runs long enough to be measured after the transient
        error = cell["velocity_error"]
        return error is not None and bool(np.isfinite(error).all())

    periods = list(dict.fromkeys(c["period"] for c in cells))
    fig, axes = plt.subplots(1, len(periods), figsize=(2 * COLUMN_WIDTH, 2.6), sharey=True,
                             squeeze=False)  # fmt: skip
    for ax, period in zip(axes[0], periods, strict=True):
        chosen = [c for c in cells if c["period"] == period]
        for j, counts in enumerate(dict.fromkeys(c["counts"] for c in chosen)):
            line = sorted((c for c in chosen if c["counts"] == counts), key=lambda c: c["eps"])
            label = "exact q" if counts is None else f"{counts} counts"
            ok = [c for c in line if measured(c)]
            shown = ax.plot([c["eps"] for c in ok], [max(c["velocity_error"]) for c in ok],
                            marker="o", label=label, **_style(j))  # fmt: skip
            lost = [c["eps"] for c in line if c["velocity_error"] is None]  # all diverged
            if lost:
                ax.plot(lost, [1.0] * len(lost), "x", color=shown[0].get_color() if shown
                        else None, transform=ax.get_xaxis_transform())  # fmt: skip
        if any(measured(c) for c in chosen):
            ax.set_xscale("log")
            ax.set_yscale("log")
            # narrow panels: the log axis's minor labels (2×10⁻³ …) ran into each other
            from matplotlib.ticker import NullFormatter

            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.tick_params(axis="x", labelsize=7)
        else:
            ax.text(0.5, 0.5, "nothing measured", transform=ax.transAxes, ha="center")
        ax.set_xlabel("ε [s]")
        title = "continuous control" if period is None else f"sampled, T = {period * 1e3:g} ms"
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("RMS ê2 − ė [rad/s]")
    if any(c["velocity_error"] is None for c in cells):
        # the crosses' own legend entry (their colour is their encoder's line)
        axes[0][-1].plot([], [], "x", color="0.3", label="× every run diverged")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_time_to_divergence(
    diverged: Sequence[tuple[float, float]], censored: Sequence[tuple[float, float]],
    fit: dict | None, horizon: float, path: Path, fmt: str = "png",
) -> Path:  # fmt: skip
    """Time to divergence [s] against ε [s] on log–log axes: a dot per diverged run, a
    triangle at the horizon per censored one (no divergence seen up to it), and the fit
    ``t ∝ ε^k`` when there is one."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH * 1.4, 3.0))
    if diverged:
        ax.plot(*zip(*diverged, strict=True), "o", color="C3", ms=4, label="diverged")
    if censored:
        ax.plot(*zip(*censored, strict=True), "^", color="C0", ms=5, mfc="none",
                label=f"no divergence up to {horizon:g} s (censored)")  # fmt: skip
    if fit is not None:
        eps = np.geomspace(min(e for e, _ in diverged), max(e for e, _ in diverged), 50)
        ax.plot(eps, np.exp(fit["intercept"]) * eps ** fit["exponent"], "k--", lw=0.9,
                label=f"fit: $t \\propto \\varepsilon^{{{fit['exponent']:.2f}}}$")  # fmt: skip
    ax.axhline(horizon, color="0.6", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"observer $\varepsilon$ [s]")
    ax.set_ylabel("time to divergence [s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return _save(fig, path, fmt)


def _law_styles(labels: Sequence[str]) -> dict[str, dict]:
    """One colour per law and one marker per budget, for variants named ``<law>@<budget>``."""
    laws = list(dict.fromkeys(name.split("@")[0] for name in labels))
    budgets = list(dict.fromkeys(name.partition("@")[2] for name in labels))
    markers = "os^Dv<>"
    return {name: {"color": f"C{laws.index(name.split('@')[0]) % 10}",
                   "marker": markers[budgets.index(name.partition("@")[2]) % len(markers)]}
            for name in labels}  # fmt: skip


def _scatter_by_variant(points: dict[str, list[tuple[float, float]]], xlabel: str,
                        ylabel: str, title: str, path: Path, fmt: str) -> Path:  # fmt: skip
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH * 1.6, 3.4))
    styles = _law_styles(list(points))
    for name, values in points.items():
        if values:
            xs, ys = zip(*values, strict=True)
            ax.plot(xs, ys, ls="none", ms=4, mfc="none", label=name, **styles[name])
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=8)
    ax.grid(alpha=0.3, which="both")
    if points:
        ax.legend(fontsize=6, ncol=2, loc="upper right")
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_tuned_fronts(fronts: dict[str, list[tuple[float, float]]], path: Path,
                      fmt: str = "png") -> Path:  # fmt: skip
    """Every feasible tuning trial of each law at each budget: training error [rad] against
    peak |τ| [N·m] (the lower-left edge of each law's points is its front)."""
    return _scatter_by_variant(fronts, "peak |τ|, largest joint [N·m] (training)",
                               "RMS e final, median over seeds [rad]",
                               "feasible tuning trials per law @ torque budget", path,
                               fmt)  # fmt: skip


def plot_tuned_effort(points: dict[str, list[tuple[float, float]]], path: Path,
                      fmt: str = "png") -> Path:  # fmt: skip
    """Held-out runs of the tuned laws: final-window RMS e [rad] against peak |τ| [N·m], one
    point per seed per law."""
    return _scatter_by_variant(points, "peak |τ|, largest joint [N·m]",
                               "RMS e final, largest joint [rad]",
                               "tuned laws on held-out seeds (one point per seed)", path,
                               fmt)  # fmt: skip


def plot_long_horizon(curves: dict[str, tuple[np.ndarray, np.ndarray, float | None]], path: Path,
                      fmt: str = "png") -> Path:  # fmt: skip
    """‖e(t)‖ [rad] over the long horizon on a log axis, one run per label (the envelope of 1,000
    bins, so growth stays visible over thousands of seconds), with its divergence time marked
    (``curves``: label → (time [s], ‖e‖ [rad], divergence time or None))."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH * 1.8, 3.2))
    for k, (name, (time, norm, diverged_at)) in enumerate(curves.items()):
        if time.size == 0:
            continue
        t, upper = _upper_envelope(time, norm)
        ax.plot(t, upper, color=f"C{k % 10}", lw=0.8, label=name)
        if diverged_at is not None:
            ax.axvline(diverged_at, color=f"C{k % 10}", lw=0.6, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("‖e(t)‖, envelope [rad]")
    ax.set_title("the long horizon: one seed per ε (dotted: diverged)", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    if curves:
        ax.legend(fontsize=6, ncol=3, loc="upper left")
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_convergence_curves(curves: dict[str, list[list[float | None]]], path: Path,
                            fmt: str = "png") -> Path:  # fmt: skip
    """Each tuning's best feasible training error [rad] against trials, one panel per torque
    budget, one colour per law, one line per tuning run (``curves``: ``<law>@<budget>`` → its
    runs' curves, None before the first feasible trial)."""
    plt = _pyplot()
    budgets = list(dict.fromkeys(name.partition("@")[2] for name in curves))
    fig, axes = plt.subplots(1, max(1, len(budgets)), figsize=(COLUMN_WIDTH * 2.0, 3.0),
                             sharey=True, squeeze=False)  # fmt: skip
    styles = _law_styles(list(curves))
    for name, runs in curves.items():
        ax = axes[0][budgets.index(name.partition("@")[2])]
        for k, curve in enumerate(runs):
            trials = [i + 1 for i, v in enumerate(curve) if v is not None]
            values = [v for v in curve if v is not None]
            if values:
                ax.plot(trials, values, color=styles[name]["color"], lw=0.8, alpha=0.8,
                        drawstyle="steps-post",
                        label=name.split("@")[0] if k == 0 else None)  # fmt: skip
    for ax, budget in zip(axes[0], budgets or [""], strict=False):
        ax.set_yscale("log")
        ax.set_xlabel("trials")
        ax.set_title(f"peak |τ| ≤ {budget} N·m" if budget else "", fontsize=8)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("best feasible training error [rad]")
    if curves:
        axes[0][-1].legend(fontsize=6, ncol=2, loc="upper right")
    fig.suptitle("tuning convergence: one line per tuning run (sampler seed)", fontsize=8)
    fig.tight_layout()
    return _save(fig, path, fmt)


def plot_performance_profiles(values: dict[str, list[float | None]], path: Path,
                              fmt: str = "png") -> Path:  # fmt: skip
    """Each law's performance profile: the fraction of its runs (every tuning run and seed)
    whose metric [rad] is at most τ, against τ on a log axis; a diverged run (None) never
    counts (rliable's profiles, for a metric where smaller is better)."""
    from robtrack.stats import performance_profile

    plt = _pyplot()
    finite = [v for runs in values.values() for v in runs if v is not None and np.isfinite(v)]
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH * 1.6, 3.2))
    if finite:
        taus = np.geomspace(min(finite) * 0.9, max(finite) * 1.1, 200)
        styles = _law_styles(list(values))
        for name, runs in values.items():
            ax.plot(taus, performance_profile(runs, taus), color=styles[name]["color"], lw=0.9,
                    ls="-" if styles[name]["marker"] == "o" else "--", label=name)  # fmt: skip
        ax.set_xscale("log")
        ax.legend(fontsize=6, ncol=2, loc="lower right")
    ax.set_xlabel("τ: RMS e final, largest joint [rad]")
    ax.set_ylabel("fraction of runs ≤ τ")
    ax.set_ylim(0, 1.02)
    ax.set_title("performance profiles, held out (every tuning run × seed)", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return _save(fig, path, fmt)


#: the verdict matrix's cell marks: what a comparison's verdict says, in one glyph
VERDICT_MARKS = {"smaller": "<", "larger": ">", "equal": "=",
                 "undecided: depends on the tuning run": "±"}  # fmt: skip


def plot_verdict_matrix(cells: Sequence[tuple[str, str, float, str]], path: Path, title: str,
                        fmt: str = "png") -> Path:  # fmt: skip
    """The paper's laws (rows: ``<law>@<budget>, joint j``) against every other law (columns),
    each cell coloured by the probability of improvement P(a < b) (blue: a smaller, red:
    larger, white: ½) and marked by its verdict (:data:`VERDICT_MARKS`; "?" undecided).
    ``cells``: (row, column, probability, verdict)."""
    plt = _pyplot()
    rows = list(dict.fromkeys(row for row, _, _, _ in cells))
    columns = list(dict.fromkeys(column for _, column, _, _ in cells))
    grid = np.full((len(rows), len(columns)), np.nan)
    marks = {}
    for row, column, probability, verdict in cells:
        grid[rows.index(row), columns.index(column)] = probability
        marks[rows.index(row), columns.index(column)] = VERDICT_MARKS.get(verdict, "?")
    width = max(COLUMN_WIDTH * 1.6, 1.2 + 0.55 * len(columns))
    fig, ax = plt.subplots(figsize=(width, 1.0 + 0.28 * max(1, len(rows))))
    image = ax.imshow(np.ma.masked_invalid(grid), cmap="RdBu", vmin=0.0, vmax=1.0,
                      aspect="auto")  # fmt: skip
    for (i, j), mark in marks.items():
        dark = abs(grid[i, j] - 0.5) > 0.3  # white on the saturated ends of the map
        ax.text(j, i, mark, ha="center", va="center", fontsize=7,
                color="white" if dark else "black")  # fmt: skip
    ax.set_xticks(range(len(columns)), columns, rotation=45, ha="right", fontsize=6)
    ax.set_yticks(range(len(rows)), rows, fontsize=6)
    bar = fig.colorbar(image, ax=ax, fraction=0.04)
    bar.set_label("P(a < b)", fontsize=7)
    bar.ax.tick_params(labelsize=6)
    ax.set_title(f"{title}: < smaller, > larger, = equal, ± depends on the tuning run, "
                 "? undecided", fontsize=7)  # fmt: skip
    fig.tight_layout()
    return _save(fig, path, fmt)


#: the drift verdicts' colours, from settled to gone (robtrack.drift)
VERDICT_COLOURS = {"settled": "#1a9850", "borderline": "#fee08b", "undetermined": "#d9d9d9",
                   "drifting": "#fc8d59", "diverged": "#d73027",
                   "not reached": "#ffffff"}  # fmt: skip


def plot_verdict_strip(rows: dict[str, dict[float, dict[str, int]]], path: Path, title: str,
                       fmt: str = "png") -> Path:  # fmt: skip
    """Each setting (row) at each checked horizon [s] (column): one bar split by the share of
    its runs per drift verdict (:data:`VERDICT_COLOURS`; ``rows``: label → horizon → verdict →
    runs), so whether anything settles, and when it stops, reads at a glance."""
    plt = _pyplot()
    horizons = sorted({h for counts in rows.values() for h in counts})
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH * 2.0, 0.6 + 0.32 * max(1, len(rows))))
    labels = list(rows)
    for i, label in enumerate(labels):
        for j, horizon in enumerate(horizons):
            counts = rows[label].get(horizon, {})
            total = sum(counts.values()) or 1
            left = float(j)
            for verdict, colour in VERDICT_COLOURS.items():
                share = counts.get(verdict, 0) / total
                if share:
                    ax.barh(i, 0.9 * share, left=left, height=0.7, color=colour,
                            edgecolor="white", linewidth=0.3)  # fmt: skip
                    left += 0.9 * share
    ax.set_yticks(range(len(labels)), labels, fontsize=6)
    ax.invert_yaxis()
    ax.set_xticks([j + 0.45 for j in range(len(horizons))],
                  [f"{h:g} s" for h in horizons], fontsize=7)  # fmt: skip
    ax.set_xlim(-0.05, len(horizons))
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in VERDICT_COLOURS.values()]
    ax.legend(handles, list(VERDICT_COLOURS), fontsize=6, ncol=len(VERDICT_COLOURS),
              loc="upper center", bbox_to_anchor=(0.5, -0.12 if len(labels) > 3 else -0.3),
              frameon=False)  # fmt: skip
    ax.set_title(title, fontsize=8)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    fig.tight_layout()
    return _save(fig, path, fmt)
