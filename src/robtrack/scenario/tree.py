"""The whole scenario: its model, ``--set`` overrides on the raw tree, validation with one-line
errors, and loading from a file."""

from __future__ import annotations

import types
import typing
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Annotated, Any, Union

import yaml
from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    model_validator,
)

from robtrack.errors import InputError
from robtrack.scenario.control import Actuator, Control, Controller, Observer, Sensing
from robtrack.scenario.fields import (
    MAX_SWITCHES,
    Strict,
    _check_magnitude,
    _check_square_or_diag,
    _check_weight,
)
from robtrack.scenario.robot import Robot
from robtrack.scenario.signals import DisturbanceTerm, Initial, Switching, Trajectory
from robtrack.scenario.simulation import Output, Simulation
from robtrack.yaml_files import dump_mapping, parse_yaml, read_yaml


class Scenario(Strict):
    """One simulation of the switched arm under one controller."""

    name: str = "scenario"
    description: str = ""
    robot: Robot
    initial: Initial
    trajectory: Trajectory
    disturbance: list[DisturbanceTerm] = Field(default_factory=list)
    switching: Switching = Switching()
    observer: Observer = Observer()
    # a factory, not an instance: building one runs the registry check, which imports the kernel
    controller: Controller = Field(default_factory=Controller)
    sensing: Sensing = Sensing()
    control: Control = Control()
    actuator: Actuator = Actuator()
    simulation: Simulation = Simulation()
    output: Output = Output()

    @model_validator(mode="after")
    def _check_sizes(self) -> Scenario:
        n = self.robot.joints
        n_loads = len(self.robot.loads)

        def check_len(where: str, values: Sequence[Any] | None) -> None:
            if values is not None and len(values) != n:
                raise ValueError(f"{where}: needs {n} values (one per joint), got {len(values)}")

        check_len("initial.q", self.initial.q)
        check_len("initial.dq", self.initial.dq)
        check_len("trajectory.joints", self.trajectory.joints)
        for name in ("kp", "kv"):
            _check_square_or_diag(f"controller.{name}", getattr(self.controller, name), n)
        if self.controller.M0 != "identity":
            _check_square_or_diag("controller.M0", self.controller.M0, n)
        if not isinstance(self.controller.P, str):
            _check_square_or_diag("controller.P", self.controller.P, 2 * n, square_only=True)
        for name, size in (("Q", 2 * n), ("H", 2 * n)):
            _check_weight(f"controller.lmi.{name}", getattr(self.controller.lmi, name), size)
        # the LMI solver and the Cholesky checks of P overflow long before 1e300: every matrix
        # the solver or the law reads has entries of a sane size
        for field in ("kp", "kv", "M0", "P", "lmi.Q", "lmi.H"):
            owner = self.controller.lmi if field.startswith("lmi.") else self.controller
            _check_magnitude(f"controller.{field}", getattr(owner, field.removeprefix("lmi.")))
        self._check_per_parameter(n)
        for i, term in enumerate(self.disturbance):
            if term.joints != "all":
                bad = [j for j in term.joints if not 1 <= j <= n]
                if bad:
                    raise ValueError(f"disturbance.{i}.joints: joint {bad[0]} outside 1..{n}")
        sw = self.switching
        loads = [*(sw.loads or []), sw.initial_load]
        if self.controller.nominal_load != "switched":
            loads.append(self.controller.nominal_load)
        bad_loads = [k for k in loads if not 1 <= k <= n_loads]
        if bad_loads:
            raise ValueError(
                f"switching/controller.nominal_load: load {bad_loads[0]} outside 1..{n_loads} "
                "(robot.loads)"
            )
        return self

    def _check_per_parameter(self, n: int) -> None:
        """A per-parameter list has one value per column of [Y, f(q̇)]: m + 3n, whichever law
        declares it (a key of a law that does not run is checked too: the same file may run
        with another ``controller.type``)."""
        from robtrack.controllers import CONTROLLERS

        keys = {key for spec in CONTROLLERS.values()
                for key, setting in spec.settings.items() if setting.per_parameter}  # fmt: skip
        for key in sorted(keys):
            value = getattr(self.controller, key)
            if isinstance(value, list):
                m = self.robot.n_theta
                if len(value) != m + 3 * n:
                    raise ValueError(f"controller.{key}: needs m + 3n = {m} + {3 * n} values "
                                     f"(θ, then 3 friction coefficients per joint), got "
                                     f"{len(value)}")  # fmt: skip

    @model_validator(mode="after")
    def _check_sensing(self) -> Scenario:
        n = self.robot.joints
        sim = self.simulation
        for where, value in (("sensing.bias", self.sensing.bias),
                             ("actuator.torque_limit", self.actuator.torque_limit),
                             ("actuator.rate_limit", self.actuator.rate_limit)):  # fmt: skip
            if isinstance(value, list) and len(value) != n:
                raise ValueError(f"{where}: needs one value or {n} (one per joint), got "
                                 f"{len(value)}")  # fmt: skip
        period = self.control.period
        if period is None:
            for where, needs in (("control.delay", self.control.delay),
                                 ("actuator.rate_limit", self.actuator.rate_limit)):  # fmt: skip
                if needs:
                    raise ValueError(f"{where}: needs sampled control (set control.period)")
            return self
        ratio = period / sim.dt
        if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1:
            raise ValueError(
                f"control.period: {period:g} s is not a multiple of simulation.dt = {sim.dt:g} s "
                "(the plant's RK4 step; robtrack does not round it)"
            )
        if period > sim.t_final:
            raise ValueError(f"control.period: {period:g} s is longer than the run "
                             f"(simulation.t_final = {sim.t_final:g} s)")  # fmt: skip
        if self.control.delay * period >= sim.t_final:
            raise ValueError(
                f"control.delay: {self.control.delay} samples of {period:g} s "
                f"= {self.control.delay * period:g} s is not shorter than the run "
                f"(simulation.t_final = {sim.t_final:g} s)"
            )
        return self

    @model_validator(mode="after")
    def _check_budget(self) -> Scenario:
        sim = self.simulation
        n = self.robot.joints
        samples = sim.t_final / sim.record_dt + 2
        # time, σ, the state, q_d, τ, ω and (for the summary) q̇_d: float64 per sample; the
        # state's size with m ≤ 11n
        # rigid-body parameters (a serial chain's 10 per link and its armature)
        from robtrack.chain import PARAMETERS_PER_JOINT
        from robtrack.compiled.state_layout import state_size

        m = PARAMETERS_PER_JOINT * n
        state = state_size(n, m, self.observer.type, self.controller.type)
        # and the delayed commands the actuator holds (control.delay + 1 per joint)
        megabytes = (samples * (state + 4 * n + 2) + (self.control.delay + 1) * n) * 8 / 1e6
        if megabytes > sim.max_memory_mb:
            raise ValueError(
                f"simulation: the trace of {samples:.4g} samples would need {megabytes:.4g} MB, "
                f"over the budget max_memory_mb = {sim.max_memory_mb:g} "
                "(raise simulation.record_dt, "
                "or simulation.max_memory_mb to run it)"
            )
        sw = self.switching
        if sw.type == "random" and sim.t_final / sw.mean_dwell > MAX_SWITCHES:
            raise ValueError(
                f"switching.mean_dwell: t_final / mean_dwell = {sim.t_final / sw.mean_dwell:.4g} "
                f"expected switches, over the budget of {MAX_SWITCHES:g}"
            )
        if sw.type == "schedule" and len(sw.times or []) > MAX_SWITCHES:
            raise ValueError(f"switching.times: more than {MAX_SWITCHES:g} switches")
        return self

    def to_yaml(self) -> str:
        """The resolved scenario as YAML text (defaults filled in, overrides applied)."""
        return dump_mapping(self.model_dump(mode="json"))


# --- loading and overrides -------------------------------------------------------------------


def parse_override(text: str) -> tuple[list[str], Any]:
    """'a.b.c=value' → (['a', 'b', 'c'], YAML-parsed value)."""
    if "=" not in text:
        raise InputError(f"--set {text}: expected KEY=VALUE")
    key, raw = text.split("=", 1)
    parts = [p for p in key.strip().split(".")]
    if not key.strip() or any(not p for p in parts):
        raise InputError(f"--set {text}: empty key")
    try:
        value = parse_yaml(raw) if raw.strip() else None
    except InputError as exc:
        raise InputError(f"--set {key}: {exc}") from None
    except yaml.YAMLError as exc:
        raise InputError(
            f"--set {key}: value is not valid YAML ({exc.__class__.__name__})"
        ) from None
    return parts, value


def _unwrap(annotation: Any) -> list[Any]:
    """The alternatives of a (possibly Optional/Union/Annotated) annotation."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _unwrap(typing.get_args(annotation)[0])
    if origin is Union or origin is types.UnionType:
        out: list[Any] = []
        for arg in typing.get_args(annotation):
            out.extend(_unwrap(arg))
        return out
    return [annotation]


def _step(annotations: list[Any], part: str) -> tuple[list[Any], list[str]]:
    """The annotations one path component down, and the field names that were possible."""
    found: list[Any] = []
    names: list[str] = []
    for ann in annotations:
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            names.extend(ann.model_fields)
            if part in ann.model_fields:
                found.extend(_unwrap(ann.model_fields[part].annotation))
            elif ann.model_config.get("extra") == "allow":
                found.append(Any)
        elif typing.get_origin(ann) is list and part.lstrip("-").isdigit():
            found.extend(_unwrap(typing.get_args(ann)[0]))
    return found, names


def suggestion(model: type[BaseModel], parts: Sequence[Any]) -> str:
    """' (did you mean 'x'?)' for a misspelled last component of a field path, or ''."""
    import difflib

    annotations: list[Any] = [model]
    for part in parts[:-1]:
        annotations, _ = _step(annotations, str(part))
    _, names = _step(annotations, str(parts[-1]))
    close = difflib.get_close_matches(str(parts[-1]), names, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_path(model: type[BaseModel], parts: list[str], key: str) -> None:
    """Raise InputError unless ``parts`` names a field (or list item) of the schema."""
    annotations: list[Any] = [model]
    for depth, part in enumerate(parts):
        where = ".".join(parts[: depth + 1])
        annotations, _ = _step(annotations, part)
        if not annotations:
            hint = suggestion(model, parts[: depth + 1])
            raise InputError(f"--set {key}: unknown field {where!r}{hint}")


def apply_override(tree: dict[str, Any], parts: list[str], value: Any, key: str) -> None:
    """Set ``tree[parts[0]][parts[1]]… = value`` in the raw tree, creating mappings as needed."""
    _check_path(Scenario, parts, key)
    node: Any = tree
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            index = int(part)
            if not -len(node) <= index < len(node):
                raise InputError(
                    f"--set {key}: index {index} out of range at {'.'.join(parts[:depth])}"
                )
            node = node[index]
        else:
            if not isinstance(node.get(part), dict | list):
                node[part] = {}
            node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        index = int(last)
        if not -len(node) <= index < len(node):
            raise InputError(f"--set {key}: index {index} out of range")
        node[index] = value
    else:
        node[last] = value


def _union_member(part: Any) -> bool:
    """A location part that names a member of a union type (``float``, ``list[float]``, …)
    rather than a field: left out of messages."""
    return isinstance(part, str) and (part in {"float", "int", "str", "bool"} or "[" in part
                                      or part.startswith("function-"))  # fmt: skip


def format_validation_error(
    source: str, exc: ValidationError, model: type[BaseModel] | None = None
) -> str:
    """One line: 'FILE: field.path: what is wrong' (plus how many more errors there are); an
    unknown field of ``model`` (default: Scenario) gets the closest known name as a hint."""
    errors = exc.errors()
    first = errors[0]
    loc = ".".join(str(p) for p in first["loc"] if not _union_member(p))
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        hint = suggestion(model or Scenario, list(first["loc"])) if first["loc"] else ""
        msg = f"unknown field{hint or ' (misspelled?)'}"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {loc + ': ' if loc else ''}{msg}{more}"


def scenario_from_dict(
    tree: dict[str, Any], source: str = "<scenario>", overrides: Iterable[str] = (),
    base_dir: Path | None = None,
) -> Scenario:  # fmt: skip
    """Validate a raw scenario tree (after applying ``--set`` overrides); a relative
    ``robot.description`` file is taken from ``base_dir`` (the scenario file's folder)."""
    if not isinstance(tree, dict):
        raise InputError(f"{source}: the top level must be a mapping")
    tree = copy_tree(tree)
    for text in overrides:
        parts, value = parse_override(text)
        apply_override(tree, parts, value, text.split("=", 1)[0])
    _resolve_description(tree, base_dir)
    try:
        return Scenario.model_validate(tree)
    except ValidationError as exc:
        message = format_validation_error(source, exc)
        # an error at a path some --set wrote is that --set's, not the file's
        loc = [str(p) for p in exc.errors()[0]["loc"] if not _union_member(p)]
        for text in overrides:
            key = text.split("=", 1)[0].strip()
            if (loc and ".".join(loc).startswith(key)) or key.startswith(".".join(loc) + "."):
                detail = message.split(": ", 2)[-1] if message.count(": ") >= 2 else message
                message = f"{source}: --set {text}: {detail}"
                break
        raise InputError(message) from None


def load_scenario(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Load, override and validate a scenario file; its name defaults to the file's stem."""
    tree = read_yaml(path)
    if "base" in tree and "robot" not in tree:
        raise InputError(f"{path}: a sweep file, not a scenario (it has 'base' and no 'robot'): "
                         "run it with robtrack compare")  # fmt: skip
    tree.setdefault("name", Path(path).stem)
    return scenario_from_dict(tree, str(path), overrides, Path(path).resolve().parent)


def _resolve_description(tree: dict[str, Any], base_dir: Path | None) -> None:
    """Make a relative ``robot.description`` file path absolute from ``base_dir`` (a shipped
    robot's name stays as it is), so that the resolved scenario names the file it used."""
    robot = tree.get("robot")
    if base_dir is None or not isinstance(robot, dict):
        return
    description = robot.get("description")
    suffixes = (".urdf", ".yaml", ".yml")
    if not isinstance(description, str) or Path(description).suffix not in suffixes:
        return
    path = Path(description).expanduser()
    if not path.is_absolute():
        # absolute, links not followed: robtrack.chain.resolve_description checks where a link
        # points before anything is read
        robot["description"] = str((base_dir / path).absolute())


def copy_tree(tree: Any) -> Any:
    """A copy of a raw scenario tree (nested dicts and lists), sharing only its leaves."""
    if isinstance(tree, dict):
        return {k: copy_tree(v) for k, v in tree.items()}
    if isinstance(tree, list):
        return [copy_tree(v) for v in tree]
    return tree


def overrides_from_file(path: str | Path) -> list[str]:
    """A YAML mapping of dotted keys to values (``robtrack tune``'s tuned.yaml) as ``--set``
    texts, in the file's order."""
    import json

    tree = read_yaml(path)
    texts = []
    for key, value in tree.items():
        if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
            raise InputError(f"{path}: a --set-file maps dotted keys (controller.kp) to values")
        texts.append(f"{key}={json.dumps(value)}")
    return texts
