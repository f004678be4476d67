"""Plug-ins: models, controllers, observers and disturbance kinds registered from outside
robtrack, through Python entry points (as pytest and setuptools find theirs).

A package declares, in its ``pyproject.toml``::

    [project.entry-points."robtrack.controllers"]
    pi_velocity = "my_package:CONTROLLER"      # a robtrack.controllers.ControllerSpec

and once it is installed, ``controller.type: pi_velocity`` is a law like the shipped ones: it is
validated, compiled into the kernel's dispatch (rendered from the registries at first import,
:mod:`robtrack.compiled._generated`), swept, tuned and contract-tested. The groups and what each
entry names:

============================  ====================================================
``robtrack.models``           a :class:`robtrack.models.ModelSpec`
``robtrack.controllers``      a :class:`robtrack.controllers.ControllerSpec`
``robtrack.observers``        a :class:`robtrack.observers.ObserverSpec`
``robtrack.disturbances``     a :class:`robtrack.signal_kinds.DisturbanceKind`
============================  ====================================================

The entry's name is the registry key (a scenario's ``robot.model``, ``controller.type``, …); a
name robtrack already has is refused. Ids and kinds are assigned by robtrack, for its own entries
as for the plug-ins' (each gives :data:`AUTO_ID`, the default): in registration order, robtrack's
entries as listed, then the plug-ins' by entry name, so no one picks a number. The object an
entry names is imported while the registry is; it must not import numba (validation of a
scenario stays free of compiled code), so a law or a model points at its compiled module by
name. Plug-ins are installed code, trusted
as robtrack itself is; their source files are part of the kernel's cache key
(:func:`source_files`).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import re
from importlib import metadata
from pathlib import Path
from typing import Any

#: the entry-point groups robtrack reads
GROUPS = ("robtrack.models", "robtrack.controllers", "robtrack.observers",
          "robtrack.disturbances")  # fmt: skip
#: what a plug-in gives as its id or kind: robtrack assigns the number
AUTO_ID = -1


@functools.cache
def _installed() -> metadata.EntryPoints:
    # one scan of the installed distributions per process (each scan costs milliseconds, and
    # four registries ask at every start, on the path that refuses an invalid input too)
    return metadata.entry_points()


def entry_points(group: str) -> list[metadata.EntryPoint]:
    """The installed entry points of ``group``, by name."""
    return sorted(_installed().select(group=group), key=lambda ep: ep.name)


#: what an entry's name may be: it becomes a registry key, a scenario value and a name in the
#: generated dispatch source, so a lower-case identifier (no quote, no space, no dot)
ENTRY_NAME = re.compile(r"[a-z][a-z0-9_]{0,39}")


def load(group: str, registry: dict[str, Any]) -> dict[str, Any]:
    """The objects the entry points of ``group`` name, by entry name (a name the registry has
    already, a name that is not a lower-case identifier, or an entry that fails to load, is an
    error naming the plug-in)."""
    found = {}
    for ep in entry_points(group):
        if not ENTRY_NAME.fullmatch(ep.name):
            # the name itself is not shown: it is what failed the check
            raise RuntimeError(f"a plug-in entry of {group} ({ep.value}): its name must be a "
                               "lower-case identifier (letters, digits, _; ≤ 40)")  # fmt: skip
        if ep.name in registry:
            raise RuntimeError(f"plug-in entry {group}:{ep.name} ({ep.value}): the name is "
                               "taken by robtrack's own registry")  # fmt: skip
        try:
            found[ep.name] = ep.load()
        except Exception as exc:
            raise RuntimeError(f"plug-in entry {group}:{ep.name} ({ep.value}) does not load: "
                               f"{exc.__class__.__name__}: {exc}") from exc  # fmt: skip
    return found


def register(group: str, registry: dict[str, Any], spec_type: type,
             id_field: str | None = None) -> None:  # fmt: skip
    """Add the entries of ``group`` to ``registry``, each checked to be a ``spec_type``, then
    (with ``id_field``) number every entry that gives :data:`AUTO_ID` (:func:`assign_ids`).
    robtrack's own entries are numbered first, so no plug-in can move them; a plug-in must
    leave its id to robtrack (:data:`AUTO_ID`)."""
    if id_field is not None:
        assign_ids(registry, id_field)
    for name, spec in load(group, registry).items():
        if not isinstance(spec, spec_type):
            raise RuntimeError(f"plug-in entry {group}:{name} is not a {spec_type.__name__}")
        if id_field is not None and getattr(spec, id_field) != AUTO_ID:
            raise RuntimeError(f"plug-in entry {group}:{name} gives its own {id_field}: robtrack "
                               f"numbers every entry (leave {id_field} at AUTO_ID)")  # fmt: skip
        registry[name] = spec
    if id_field is not None:
        assign_ids(registry, id_field)


def assign_ids(registry: dict[str, Any], id_field: str, taken: set[int] | None = None) -> None:
    """Give each entry whose ``id_field`` is :data:`AUTO_ID` the next free id, in the
    registry's order (robtrack's entries as listed, then the plug-ins' by name); ``taken``: ids
    used besides the registry's own (updated)."""
    taken = set() if taken is None else taken
    taken |= {getattr(spec, id_field) for spec in registry.values()} - {AUTO_ID}
    candidate = 0
    for name, spec in registry.items():
        if getattr(spec, id_field) != AUTO_ID:
            continue
        while candidate in taken:
            candidate += 1
        registry[name] = dataclasses.replace(spec, **{id_field: candidate})
        taken.add(candidate)


@functools.cache
def source_files() -> tuple[Path, ...]:
    """Every Python file of the packages the installed entry points name (found without
    importing them), for the kernel's cache key."""
    files: set[Path] = set()
    for group in GROUPS:
        for ep in entry_points(group):
            top = ep.value.split(":")[0].split(".")[0]
            try:
                spec = importlib.util.find_spec(top)
            except (ImportError, ValueError):
                continue
            if spec is None:
                continue
            for location in spec.submodule_search_locations or []:
                files.update(Path(location).rglob("*.py"))
            if spec.origin and spec.origin.endswith(".py"):
                files.add(Path(spec.origin))
    return tuple(sorted(files))
