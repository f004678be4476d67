"""The reproduction report: the paper's claims checked by robtrack's own runs (`robtrack report`).

A package of three modules and this one: :mod:`~robtrack.report.declarations` (the horizons,
the studies as sweep declarations, their runner), :mod:`~robtrack.report.verdicts` (every claim
and question judged from the runs) and :mod:`~robtrack.report.sections` (the Markdown, tables
and figures); :func:`build_report` here puts them together.

The report is a set of *studies*, each a sweep (:class:`robtrack.sweep.SweepFile`) run by the
sweep machinery under ``OUT/studies/<study>/``: in parallel, and resumed by content hash (the
scenario and the code), so a second report reuses every run that is still valid. It writes
``OUT/REPORT.md`` with its figures under ``OUT/figures/`` and every number it used in
``OUT/measurements.json``.

Every verdict is computed from the runs by the explicit thresholds below, over the horizon it
names, and none is granted from a run that diverged. ``quick=True`` uses short horizons and few
seeds (for CI); its verdicts are about those short runs only, and the report says so.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path

from robtrack.report.declarations import (
    BASELINES,
    CHAIN_LAWS,
    CONFIGS,
    DIVERGENCE_EPS,
    DOCS,
    FULL,
    MAP_GRID,
    MAP_P_CAPS,
    PROJECTION_MARGIN,
    PROSPECTIVE,
    PROSPECTIVE_SEEDS,
    QUICK,
    REMEDIES,
    REMEDY_SWEEP,
    SENSED_REMEDIES,
    Horizons,
    run_studies,
    studies,
    thresholds,
)
from robtrack.report.sections import (
    _baselines_section,
    _checked_section,
    _divergence_section,
    _figures,
    _header,
    _in_short,
    _links_from,
    _long_horizon,
    _map_section,
    _p_scale_section,
    _p_section,
    _remedies_section,
    _sensing_section,
    _sensitivity,
    _table1,
    _tuned_section,
    divergence_fit,
    verdict_cell,
)
from robtrack.report.verdicts import questions, sensing_cells, verdicts

#: the report's interface: the study declarations (robtrack.report.declarations), the verdicts
#: (robtrack.report.verdicts) and the report itself; the sections are robtrack.report.sections
__all__ = ["BASELINES", "CHAIN_LAWS", "CONFIGS", "DIVERGENCE_EPS", "FULL", "MAP_GRID", "MAP_P_CAPS",
           "PROJECTION_MARGIN", "PROSPECTIVE", "PROSPECTIVE_SEEDS", "QUICK", "REMEDIES", "REMEDY_SWEEP", "SENSED_REMEDIES", "Horizons", "build_report",
           "divergence_fit", "questions", "run_studies", "sensing_cells", "studies", "thresholds",
           "verdicts"]  # fmt: skip


def build_report(
    out: str | Path = "results/report",
    quick: bool = False,
    overrides: Sequence[str] = (),
    workers: int | None = None,
    progress: bool = False,
) -> Path:
    """Run (or reuse) what the report needs and write ``REPORT.md``; returns its path.

    ``overrides`` are applied to every run (``--set`` syntax), e.g. to see how a verdict moves;
    the report's header lists them with the horizons the runs really had.
    """
    from robtrack.io import owned_folder

    with owned_folder(out, "report") as folder:
        return _build_report(folder, quick, overrides, workers, progress)


def _build_report(out: Path, quick: bool, overrides: Sequence[str], workers: int | None,
                  progress: bool) -> Path:  # fmt: skip
    from robtrack.io import write_text

    (out / "studies").mkdir(parents=True, exist_ok=True)
    h = QUICK if quick else FULL
    if quick and workers is None:
        workers = 1  # a few short runs: in-process beats starting worker processes
    m = run_studies(out, h, overrides, workers, progress)
    lines = _header(m, quick)
    _in_short(m, quick, lines, out)
    _table1(lines)
    _p_section(lines)
    _figures(out, m, lines)
    _long_horizon(m, lines)
    _checked_section(m, lines)
    _divergence_section(out, m, lines)
    _map_section(m, lines)
    _p_scale_section(m, lines)
    _remedies_section(out, m, lines)
    lines += ["## 6. The paper's claims", "",
              "Each verdict names the horizon and the seeds it rests on.", "",
              "| claim | verdict | evidence |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {c} | {verdict_cell(v, quick)} | {e} |" for c, v, e in verdicts(m)]
    lines += ["", "### robtrack's own questions (the paper does not ask them)", "",
              "| question | verdict | evidence |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {c} | {verdict_cell(v, quick)} | {e} |" for c, v, e in questions(m)]
    lines.append("")
    _sensitivity(m, lines)
    _baselines_section(m, lines)
    _sensing_section(out, m, lines)
    _tuned_section(out, m, lines)
    lines += ["## 11. Errata and the realizable law", ""]
    for name in ("errata.md", "control-law.md"):
        path = DOCS / name
        if path.is_file():  # a source checkout: include the text, one heading level down
            text = _links_from(out, path.read_text(encoding="utf-8"))
            lines += [re.sub(r"^(#+)", r"\1##", line) for line in text.splitlines()] + [""]
        else:
            lines += [f"See `docs/{name}` in robtrack's source.", ""]
    report = out / "REPORT.md"
    write_text(report, "\n".join(lines))
    # per-joint metrics are arrays in memory (robtrack.metrics), lists in the file
    as_json = lambda value: value.tolist() if hasattr(value, "tolist") else float(value)  # noqa: E731
    write_text(out / "measurements.json", json.dumps(m, indent=2, default=as_json) + "\n")
    return report
