"""Sweep files: a base scenario, named variants, a grid of overrides and switching seeds.

    name: case2_controllers
    base: ../case2.yaml                 # relative to the sweep file
    overrides: {simulation.t_final: 20} # applied to every run (optional)
    variants:                           # optional: name -> overrides
      theorem2: {controller.type: theorem2}
      hinf: {controller.type: hinf}
    grid:                               # optional: dotted path -> values (cartesian product)
      observer.eps: [0.005, 0.01]
    seeds: 50                           # a count (0 … N−1) or a list, applied to switching.seed

Every run gets a readable, stable id (variant, grid values, seed) and its own resolved
scenario; its content hash lets ``--resume`` recognise finished runs.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from robtrack import __version__, provenance
from robtrack.errors import InputError
from robtrack.names import slug
from robtrack.scenario import (
    Scenario,
    apply_override,
    copy_tree,
    format_validation_error,
    parse_override,
    read_yaml,
    scenario_from_dict,
)


class SweepFile(BaseModel):
    """The validated content of a sweep file (unknown keys rejected, no coercion, finite)."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

    name: str = "sweep"
    description: str = ""
    base: str = Field(description="path of the base scenario, relative to the sweep file")
    overrides: dict[str, Any] = {}
    variants: dict[str, dict[str, Any]] = {}
    grid: dict[str, list[Any]] = {}
    seeds: int | list[int] = Field(1, description="a count (seeds 0 … N−1) or explicit seeds")
    expect_divergence: bool = Field(
        False, description="diverged runs are an expected outcome: compare exits 0 with them"
    )
    max_runs: int = Field(
        100_000, gt=0, description="refuse sweeps of more runs (a budget; raise it deliberately)"
    )

    max_cells: int = Field(
        5_000,
        gt=0,
        description="refuse sweeps of more distinct scenarios (variants × grid "
        "cells), each validated and built once (about 10 ms each); raise it deliberately",
    )

    @model_validator(mode="after")
    def _check_size(self) -> SweepFile:
        # both budgets from the counts alone, before a single cell is expanded or validated
        cells = max(1, len(self.variants))
        for values in self.grid.values():
            cells *= len(values)
        if cells > self.max_cells:
            raise ValueError(
                f"the sweep has {cells:g} distinct scenarios (variants × grid cells), over the "
                f"budget max_cells = {self.max_cells:g} (raise max_cells in the sweep file to "
                "run it)"
            )
        count = cells * len(self.seed_list_lazy())
        if count > self.max_runs:
            raise ValueError(
                f"the sweep has {count:g} runs, over the budget max_runs = {self.max_runs:g} "
                "(raise max_runs in the sweep file to run it)"
            )
        return self

    def seed_list_lazy(self) -> range | list[int]:
        return range(self.seeds) if isinstance(self.seeds, int) else self.seeds

    @field_validator("seeds")
    @classmethod
    def _check_seeds(cls, value: int | list[int]) -> int | list[int]:
        if isinstance(value, int) and value < 1:
            raise ValueError("seeds must be a positive count or a list")
        if isinstance(value, list) and (not value or len(set(value)) != len(value)):
            raise ValueError("seeds must be a non-empty list without repeats")
        if isinstance(value, list) and not all(0 <= seed < MAX_SEED for seed in value):
            raise ValueError("seeds: each seed must be an integer with 0 ≤ seed < 2**63")
        return value

    @field_validator("grid")
    @classmethod
    def _check_grid(cls, value: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for path, values in value.items():
            if not values:
                raise ValueError(f"grid.{path}: needs at least one value")
            shown = [json.dumps(v, sort_keys=True, default=str) for v in values]
            repeated = sorted({v for v in shown if shown.count(v) > 1})
            if repeated:
                raise ValueError(f"{path}: the value {repeated[0]} is given twice")
        return value

    @property
    def seed_list(self) -> list[int]:
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


@dataclass
class RunSpec:
    """One run of a sweep, cheap to hold by the hundred thousand: its own scenario is built on
    demand (:attr:`scenario`, or a worker's :func:`build_run_scenario`) from the shared base
    tree and the overrides it applies.

    ``cell`` is the validated scenario of the run's variant and grid cell at the sweep's first
    seed, shared by the cell's runs: they differ only in ``switching.seed``, an integer no
    validation rejects, so the cell's validation is each run's.
    """

    run_id: str
    variant: str
    grid_values: dict[str, Any]
    seed: int
    cell: Scenario
    scenario_hash: str
    #: the overrides applied to the base scenario, as ``--set`` texts (the run's provenance)
    overrides: list[str]
    #: the base scenario's raw tree (shared by every run) and the (dotted key, value) pairs
    #: applied to it, in order
    base_tree: dict[str, Any] = field(repr=False)
    applied: list[tuple[str, Any]] = field(repr=False)
    #: the run's scenario name (``<sweep name>/<run id>``) and where its errors say it is
    name: str = ""
    where: str = ""

    @property
    def joints(self) -> int:
        return self.cell.robot.joints

    @functools.cached_property
    def scenario(self) -> Scenario:
        """The run's own resolved scenario."""
        return build_run_scenario(self.base_tree, self.applied, self.name, self.where)


def build_run_scenario(
    base_tree: dict[str, Any], applied: Sequence[tuple[str, Any]], name: str, where: str
) -> Scenario:
    """The validated scenario of a sweep run: ``applied`` (dotted key, value) pairs set in a copy
    of ``base_tree``, the run named ``name`` (the sweep's name / run id)."""
    tree = copy_tree(base_tree)
    try:
        for key, value in applied:
            apply_override(tree, key.split("."), value, key)
        tree["name"] = name
        return scenario_from_dict(tree, where)
    except InputError as exc:
        message = str(exc).removeprefix("--set ")
        raise InputError(message if message.startswith(where) else f"{where}: {message}") from None


def reseeded(cell: Scenario, name: str, seed: int) -> Scenario:
    """``cell`` (a validated run scenario) under another name and ``switching.seed``: the
    scenario :func:`build_run_scenario` gives for the same overrides with that seed (nothing
    the scenario's validation checks depends on either but the seed's own range, which the
    ``switching`` section's validation checks again here)."""
    if not isinstance(name, str):
        raise TypeError("a run's name is a string")
    switching = type(cell.switching).model_validate({**cell.switching.model_dump(), "seed": seed})
    return cell.model_copy(update={"name": name, "switching": switching})


#: seeds are 0 ≤ seed < 2⁶³ (the counter-based generators' key is a signed 64-bit integer)
MAX_SEED = 2**63


def scenario_hash(scenario: Scenario) -> str:
    """Content hash of a resolved scenario, of the robot file it names (a serial chain's) and of
    the code that runs it (version and sources), so ``--resume`` re-executes a run after any
    change of the code or of the robot's description."""
    return _run_hash(_hash_key(scenario), scenario.name, scenario.switching.seed)


def _hash_key(scenario: Scenario) -> str:
    """Everything a run's hash covers but its name and switching seed: shared by a sweep cell's
    runs."""
    resolved = scenario.model_dump(mode="json")
    resolved["name"] = resolved["switching"]["seed"] = None
    # canonical JSON of the resolved values: what the YAML says, at a twentieth of its cost
    parts = [__version__, provenance.code_hash(),
             json.dumps(resolved, sort_keys=True, allow_nan=False)]  # fmt: skip
    digest = provenance.description_digest(scenario)
    return "\n".join(parts if digest is None else [*parts, digest])


def _run_hash(key: str, name: str, seed: int) -> str:
    text = f"{key}\nname={json.dumps(name)}\nseed={seed}"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: the sweep file's own keys that ``--set`` may change (the rest of a --set is the runs')
SWEEP_KEYS = ("seeds", "max_runs", "max_cells", "expect_divergence")


def load_sweep(path: str | Path, overrides: Iterable[str] = ()) -> tuple[SweepFile, list[RunSpec]]:
    """Validate a sweep file and expand it into its runs (all validated before any runs).

    ``overrides`` (``--set`` texts) apply to every run, after the sweep's own ``overrides``
    and before its variants and grid (which still set their own keys); those of the sweep's
    own keys (:data:`SWEEP_KEYS`: ``seeds=5``) change the sweep file instead.
    """
    path = Path(path)
    raw = read_yaml(path)
    if "base" not in raw and "robot" in raw:
        raise InputError(f"{path}: a scenario file, not a sweep (it has 'robot' and no 'base'): "
                         "run it with robtrack run")  # fmt: skip
    parsed = [(".".join(parts), value) for parts, value in map(parse_override, overrides)]
    # the sweep's own keys (--set seeds=5: a shipped 100-seed sweep tried on 5) apply to the
    # sweep file; every other key to every run's scenario
    raw = {**raw, **{key: value for key, value in parsed if key in SWEEP_KEYS}}
    try:
        sweep = SweepFile.model_validate(raw)
    except ValidationError as exc:
        raise InputError(format_validation_error(str(path), exc, SweepFile)) from None
    extra = {key: value for key, value in parsed if key not in SWEEP_KEYS}
    if extra:
        sweep = sweep.model_copy(update={"overrides": {**sweep.overrides, **extra}})
    return sweep, expand_sweep(sweep, path.parent, str(path))


def expand_sweep(sweep: SweepFile, folder: str | Path, where: str) -> list[RunSpec]:
    """The runs of a sweep whose ``base`` is relative to ``folder`` (or absolute); ``where``
    names the sweep in error messages."""
    base_path = (Path(folder) / sweep.base).resolve()
    if not base_path.is_file():
        raise InputError(f"{where}: base: scenario file not found: {sweep.base}")
    base = read_yaml(base_path)
    variants = sweep.variants or {"base": {}}
    grid_paths = list(sweep.grid)
    seeds = sweep.seed_list
    width = max(3, len(str(max(seeds))))
    runs: list[RunSpec] = []
    for variant, changes in variants.items():
        for combo in itertools.product(*(sweep.grid[p] for p in grid_paths)):
            grid_values = dict(zip(grid_paths, combo, strict=True))
            parts = [slug(variant)] + [f"{p}={slug(v)}" for p, v in grid_values.items()]
            cell_applied = [*sweep.overrides.items(), *changes.items(), *grid_values.items()]
            cell_overrides = [f"{key}={json.dumps(value)}" for key, value in cell_applied]
            cell: Scenario | None = None
            for seed in seeds:
                run_id = "__".join([*parts, f"seed{seed:0{width}d}"])
                applied = [*cell_applied, ("switching.seed", seed)]
                name, run_where = f"{sweep.name}/{run_id}", f"{where} ({run_id})"
                # validated once per cell: its runs differ only in their name and seed
                if cell is None:
                    cell = build_run_scenario(base, applied, name, run_where)
                    key = _hash_key(cell)
                runs.append(RunSpec(run_id, variant, grid_values, seed, cell,
                                    _run_hash(key, name, seed),
                                    [*cell_overrides, f"switching.seed={seed}"], base, applied,
                                    name, run_where))  # fmt: skip
    seen: dict[str, RunSpec] = {}
    for run in runs:
        if run.run_id in seen:
            other = seen[run.run_id]
            raise InputError(
                f"{where}: variants {other.variant!r} and {run.variant!r} give the same run id "
                f"{run.run_id!r} (names differ only in characters a folder name cannot hold)"
            )
        seen[run.run_id] = run
    return runs
