"""Generated modules are a build output: rendered from robtrack's tables at first import into
the cache folder, never committed.

numba compiles and caches functions by their source file, and folds a branch or an offset only
when it is written out, so the compiled pieces that follow a table (the scratch and state
offsets, the model, observer and controller dispatches) are generated source
(:mod:`robtrack.compiled.codegen`). Importing ``robtrack.compiled._state`` (or any of
:data:`GENERATED`) renders
that module's text from the registries as they are in this process, writes it to
``$ROBTRACK_CACHE_DIR/generated/<name>-<SHA-256 of the text>.py`` unless a file of exactly that
text is there, and imports it from there. A forgotten regeneration is therefore impossible:
registering a model or a controller (in robtrack or from a plug-in) changes the rendered text,
hence the file, hence numba's cache entries. The folder is checked like the rest of the cache
(owned by the user, writable by no one else) and a file is used only when its bytes equal the
rendered text. This module imports nothing heavy.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

#: the generated modules and the module:function that renders each one's text
GENERATED: dict[str, str] = {
    "robtrack.compiled._scratch": "robtrack.compiled.codegen:scratch_source",
    "robtrack.compiled._state": "robtrack.compiled.codegen:state_source",
    "robtrack.compiled._model_dispatch": "robtrack.compiled.codegen:model_dispatch_source",
    "robtrack.compiled._observer_dispatch": "robtrack.compiled.codegen:observer_dispatch_source",
    "robtrack.compiled._controller_dispatch": (
        "robtrack.compiled.codegen:controller_dispatch_source"
    ),
}


#: the modules each generated text is rendered from (its renderer's and the registries it reads):
#: what the kernel's cache key must cover in its place (robtrack.provenance)
RENDERED_FROM: dict[str, tuple[str, ...]] = {
    "robtrack.compiled._scratch": ("robtrack.compiled.abi", "robtrack.compiled.codegen"),
    "robtrack.compiled._state": ("robtrack.compiled.abi", "robtrack.compiled.codegen",
                                 "robtrack.controllers", "robtrack.observers"),
    "robtrack.compiled._model_dispatch": ("robtrack.compiled.codegen", "robtrack.models"),
    "robtrack.compiled._observer_dispatch": ("robtrack.compiled.codegen", "robtrack.observers"),
    "robtrack.compiled._controller_dispatch": ("robtrack.compiled.codegen", "robtrack.controllers"),
}  # fmt: skip


def renderer(name: str) -> Callable[[], str]:
    """The function that renders the text of the generated module ``name``."""
    module, function = GENERATED[name].split(":")
    return getattr(importlib.import_module(module), function)


def render(name: str) -> Path:
    """The file of the generated module ``name`` as this process's registries give it, written
    (atomically) if it is not there yet with exactly that text."""
    from robtrack.cache import trusted_folder

    source = renderer(name)()
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    folder = trusted_folder("generated", create=True)
    path = folder / f"{name.rsplit('.', 1)[1].lstrip('_')}-{digest}.py"
    try:
        current = path.read_bytes()
    except OSError:
        current = None
    if current != source.encode():
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".py")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(source.encode())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    return path


class GeneratedModuleFinder(importlib.abc.MetaPathFinder):
    """Finds :data:`GENERATED` modules by rendering them (:func:`render`)."""

    def find_spec(self, fullname: str, path: object = None, target: object = None):
        if fullname not in GENERATED:
            return None
        file = render(fullname)
        loader = importlib.machinery.SourceFileLoader(fullname, str(file))
        return importlib.util.spec_from_file_location(fullname, file, loader=loader)


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, GeneratedModuleFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, GeneratedModuleFinder())
