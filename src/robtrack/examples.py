"""The shipped scenarios and sweeps (package data), named and copied for a user to edit.

After ``pip install robtrack`` the configs live inside the package: :func:`shipped` lists them
(each with its ``description`` or the first sentence of its leading comment),
:func:`copy_examples` copies them into a folder of the user's, keeping their layout (a sweep's
``base: ../case1.yaml`` still resolves), and never overwrites: if any file it would write is
there already, nothing is copied. The copies are the user's files, so no ownership marker is
written. Imports nothing heavy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from robtrack.errors import InputError

#: the package's config folder (the repository's configs/ links here)
CONFIGS = Path(__file__).resolve().parent / "configs"


@dataclass(frozen=True)
class Example:
    """One shipped file: its path under the config folder, whether it is a sweep, and what its
    leading comment says it is."""

    path: str
    sweep: bool
    summary: str


def _summary(text: str, width: int = 110) -> str:
    """The file's top-level ``description:`` if it has one, else the first sentence of its
    leading comment block, at most ``width`` characters."""
    for line in text.splitlines():
        if line.startswith("description:"):
            value = line.split(":", 1)[1].strip().strip('"').strip("'")
            if value:
                return value if len(value) <= width else value[: width - 1].rstrip() + "…"
    words = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("#").strip())
    joined = " ".join(w for w in words if w)
    sentence = joined.split(". ", 1)[0].rstrip(".")
    return sentence if len(sentence) <= width else sentence[: width - 1].rstrip() + "…"


def shipped() -> list[Example]:
    """Every shipped scenario, then every shipped sweep, by path."""
    files = sorted(CONFIGS.glob("*.yaml")) + sorted((CONFIGS / "sweeps").glob("*.yaml"))
    found = []
    for path in files:
        text = path.read_text(encoding="utf-8")
        relative = path.relative_to(CONFIGS).as_posix()
        is_sweep = relative.startswith("sweeps/") or any(
            line.startswith("base:") for line in text.splitlines()
        )
        found.append(Example(relative, is_sweep, _summary(text)))
    return found


def copy_examples(target: str | Path) -> list[Path]:
    """Copy every shipped file into ``target`` (created if absent) with its layout; returns the
    files written. Refuses (:class:`InputError`, nothing written) a target that is a file, or
    that holds any of the files already."""
    from robtrack.io import write_text

    target = Path(target)
    if target.exists() and not target.is_dir():
        raise InputError(f"{target}: not a folder; nothing was copied")
    examples = shipped()
    clashes = [e.path for e in examples if (target / e.path).exists()]
    if clashes:
        raise InputError(f"{target / clashes[0]}: exists ({len(clashes)} of the "
                         f"{len(examples)} files are there); nothing was copied")  # fmt: skip
    written = []
    for example in examples:
        destination = target / example.path
        destination.parent.mkdir(parents=True, exist_ok=True)
        write_text(destination, (CONFIGS / example.path).read_text(encoding="utf-8"))
        written.append(destination)
    return written
