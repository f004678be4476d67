"""YAML files robtrack reads and writes: bounded, without aliases, with YAML 1.2 numbers."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml

from robtrack.errors import InputError

#: the largest scenario or sweep file robtrack reads [bytes]
MAX_FILE_BYTES = 1_000_000
#: the deepest nesting of mappings and lists accepted in a file
MAX_DEPTH = 50


class _NoAliasLoader(yaml.SafeLoader):
    """Safe YAML without anchors and aliases: an alias bomb ("billion laughs") is refused while
    it is parsed, before anything expands."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            line = event.start_mark.line + 1
            raise InputError(f"YAML aliases (*{event.anchor}) are not accepted, at line {line}")
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise InputError(f"nested deeper than {MAX_DEPTH} levels at line {mark.line + 1}")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# YAML 1.1 (PyYAML) reads 1e-4 and 2e9 as strings; YAML 1.2 and every user read them as numbers.
_NoAliasLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


#: libyaml's loader and dumper where PyYAML has them (8× faster than the pure-Python ones, the
#: same text): for the YAML robtrack writes and reads back itself (resolved scenarios, a sweep's
#: runs), which was most of a short sweep run's overhead. A user's file is read by
#: :func:`parse_yaml` (no aliases, bounded nesting, YAML 1.2 numbers).
_OWN_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_OWN_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def load_own_yaml(text: str) -> Any:
    """YAML text that robtrack wrote itself (a resolved scenario) → Python values."""
    return yaml.load(text, Loader=_OWN_LOADER)


def dump_yaml(data: Any, **options: Any) -> str:
    """Python values → YAML text, as ``yaml.safe_dump`` writes it."""
    return yaml.dump(data, Dumper=_OWN_DUMPER, **options)


#: the text of each top-level entry :func:`dump_mapping` has written, by its content's JSON
_ENTRY_TEXT: dict[str, str] = {}
_ENTRY_TEXT_LIMIT = 4096


def dump_mapping(data: dict[str, Any]) -> str:
    """``dump_yaml(data, sort_keys=False, allow_unicode=True)`` of a mapping of JSON values, a
    top-level entry at a time, each entry's text kept by its content: a sweep's runs share all
    their entries but a few (the name, the switching seed), so a run renders only those. Block
    style writes a mapping as its entries one after the other, so the text is the same."""
    if not data:
        return dump_yaml(data, sort_keys=False, allow_unicode=True)
    parts = []
    for key, value in data.items():
        # JSON tells 1 from 1.0 and true from 1, as YAML writes them; NaN and inf as such
        content = json.dumps([key, value])
        text = _ENTRY_TEXT.get(content)
        if text is None:
            text = dump_yaml({key: value}, sort_keys=False, allow_unicode=True)
            if len(_ENTRY_TEXT) >= _ENTRY_TEXT_LIMIT:
                _ENTRY_TEXT.clear()
            _ENTRY_TEXT[content] = text
        parts.append(text)
    return "".join(parts)


def parse_yaml(text: str) -> Any:
    """YAML text → Python values, without aliases and with bounded nesting (InputError)."""
    return yaml.load(text, Loader=_NoAliasLoader)


def read_yaml(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> dict[str, Any]:
    """Read a YAML mapping, with one-line errors naming the file.

    Only regular files of at most ``max_bytes`` (:data:`MAX_FILE_BYTES`) are read (not a FIFO,
    a device or /dev/zero); undecodable text, aliases and pathological nesting are input errors.
    """
    from robtrack.files import read_regular_file

    path = Path(path)
    text = read_regular_file(path, max_bytes)
    try:
        tree = parse_yaml(text)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"{path}: not valid YAML{where}") from None
    except RecursionError:
        raise InputError(f"{path}: nested too deeply") from None
    if not isinstance(tree, dict):
        raise InputError(f"{path}: the top level must be a mapping")
    return tree
