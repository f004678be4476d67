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

import hashlib
import itertools
import json
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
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

    @model_validator(mode="after")
    def _check_size(self) -> SweepFile:
        count = max(1, len(self.variants)) * len(self.seed_list_lazy())
        for values in self.grid.values():
            count *= len(values)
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
    """One run of a sweep."""

    run_id: str
    variant: str
    grid_values: dict[str, Any]
    seed: int
    scenario: Scenario
    scenario_hash: str = field(default="")
    #: the overrides applied to the base scenario, as ``--set`` texts (the run's provenance)
    overrides: list[str] = field(default_factory=list)


def slug(value: Any) -> str:
    """A value as a file-name-safe token (letters, digits, '.', '+', '-'; the rest '_'; no
    leading dot), so a name can never become a path that leaves its folder."""
    text = (
        value if isinstance(value, str) else yaml.safe_dump(value, default_flow_style=True).strip()
    )
    token = re.sub(r"[^A-Za-z0-9.+-]+", "_", str(text))
    token = re.sub(r"_+", "_", re.sub(r"\.\.+", "_", token)).strip("_.")
    return token or "x"


def scenario_hash(scenario: Scenario) -> str:
    """Content hash of a resolved scenario, of the robot file it names (a serial chain's) and of
    the code that runs it (version and sources), so ``--resume`` re-executes a run after any
    change of the code or of the robot's description."""
    from robtrack.experiment import description_digest

    # canonical JSON of the resolved values: what the YAML says, at a twentieth of its cost
    resolved = json.dumps(scenario.model_dump(mode="json"), sort_keys=True, allow_nan=False)
    parts = [__version__, provenance.code_hash(), resolved]
    digest = description_digest(scenario)
    text = "\n".join(parts if digest is None else [*parts, digest])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_sweep(path: str | Path, overrides: Iterable[str] = ()) -> tuple[SweepFile, list[RunSpec]]:
    """Validate a sweep file and expand it into its runs (all validated before any runs).

    ``overrides`` (``--set`` texts) apply to every run, after the sweep's own ``overrides``
    and before its variants and grid (which still set their own keys).
    """
    path = Path(path)
    raw = read_yaml(path)
    if "base" not in raw and "robot" in raw:
        raise InputError(f"{path}: a scenario file, not a sweep (it has 'robot' and no 'base'): "
                         "run it with robtrack run")  # fmt: skip
    try:
        sweep = SweepFile.model_validate(raw)
    except ValidationError as exc:
        raise InputError(format_validation_error(str(path), exc, SweepFile)) from None
    extra = {".".join(parts): value for parts, value in map(parse_override, overrides)}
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
    base.setdefault("name", base_path.stem)
    variants = sweep.variants or {"base": {}}
    grid_paths = list(sweep.grid)
    seeds = sweep.seed_list
    width = max(3, len(str(max(seeds))))
    runs: list[RunSpec] = []
    for variant, changes in variants.items():
        for combo in itertools.product(*(sweep.grid[p] for p in grid_paths)):
            grid_values = dict(zip(grid_paths, combo, strict=True))
            for seed in seeds:
                parts = [slug(variant)] + [f"{p}={slug(v)}" for p, v in grid_values.items()]
                run_id = "__".join([*parts, f"seed{seed:0{width}d}"])
                tree: dict[str, Any] = copy_tree(base)
                run_where = f"{where} ({run_id})"
                applied = [
                    *sweep.overrides.items(),
                    *changes.items(),
                    *grid_values.items(),
                    ("switching.seed", seed),
                ]
                try:
                    for key, value in applied:
                        apply_override(tree, key.split("."), value, key)
                    tree["name"] = f"{sweep.name}/{run_id}"
                    scenario = scenario_from_dict(tree, run_where)
                except InputError as exc:
                    message = str(exc).removeprefix("--set ")
                    raise InputError(
                        message if message.startswith(where) else f"{run_where}: {message}"
                    ) from None
                runs.append(
                    RunSpec(
                        run_id,
                        variant,
                        grid_values,
                        seed,
                        scenario,
                        scenario_hash(scenario),
                        [f"{key}={json.dumps(value)}" for key, value in applied],
                    )
                )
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
