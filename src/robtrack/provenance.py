"""What produced an output: content hashes of robtrack's code, the git commit, the host.

:func:`code_hash` covers every module of the installed package, so a resumed sweep or a reused
report run re-executes whenever any code that could change its numbers changed, not only on a
version bump. :func:`kernel_code_hash` covers exactly what the compiled kernel depends on,
derived from the import graph (the modules that compile code and everything they import at
import time: numba freezes imported constants into machine code), plus the versions of Python,
numba, llvmlite and numpy; editing the plots, the CLI or the report does not recompile.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def code_hash() -> str:
    """16 hex digits of SHA-256 over robtrack's module paths and sources, its C included (the
    generated kernel's statements, :mod:`robtrack.compiled.c_kernel`)."""
    digest = hashlib.sha256()
    for path in sorted([*_PACKAGE.rglob("*.py"), *_PACKAGE.rglob("*.c")]):
        digest.update(path.relative_to(_PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _module_name(path: Path, package: Path) -> str:
    """``robtrack.a.b`` for ``<package>/a/b.py`` (a package's ``__init__.py``: its own name)."""
    parts = ["robtrack", *path.relative_to(package).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _module_level_imports(tree: ast.Module, name: str, is_package: bool) -> set[str]:
    """The modules a module's import-time code names (function bodies skipped: compiled code
    reads module globals only; class bodies and ``if``/``try`` blocks at the top included)."""
    found: set[str] = set()
    stack: list[ast.AST] = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the module's package
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
        stack.extend(ast.iter_child_nodes(node))
    return found


def _edges(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The robtrack modules ``name`` imports at import time, with the parent packages an import
    runs and its own."""
    from robtrack.compiled._generated import RENDERED_FROM

    names = set(_imports_of(path.read_bytes(), name, path.name == "__init__.py"))
    edges: set[str] = set()
    for imported in list(names):
        # a generated module has no file here: its text follows from its renderer and the
        # registries it reads (robtrack.compiled._generated), which stand in for it
        if imported in RENDERED_FROM:
            names |= {"robtrack.compiled._generated", *RENDERED_FROM[imported]}
    for imported in names:
        parts = imported.split(".")
        for k in range(1, len(parts) + 1):  # importing a.b.c runs a and a.b first
            prefix = ".".join(parts[:k])
            if prefix in modules and prefix != name:
                edges.add(prefix)
    parts = name.split(".")
    edges.update(".".join(parts[:k]) for k in range(1, len(parts)))  # its own parents
    return edges


@functools.lru_cache(maxsize=1024)
def _imports_of(source: bytes, name: str, is_package: bool) -> frozenset[str]:
    """:func:`_module_level_imports` of a module's source (cached by its bytes: the graph is
    rebuilt for every key, and most files have not changed)."""
    return frozenset(_module_level_imports(ast.parse(source), name, is_package))


def _compiles(path: Path) -> bool:
    """Whether a module holds code numba compiles: it imports numba or robtrack's decorators."""
    source = path.read_bytes()
    if b"numba" not in source and b"_jit" not in source:
        return False  # such an import names one of the two: no need to parse the module
    names = _imports_of(source, "", False)
    return any(n == "numba" or n.startswith("numba.") or n.startswith("robtrack.compiled._jit")
               for n in names)  # fmt: skip


def _compiled_modules(package: Path = _PACKAGE) -> list[Path]:
    """The modules the compiled kernel depends on, derived mechanically: every module that
    compiles code (imports numba or :mod:`robtrack.compiled._jit`), and the transitive closure of
    what each imports at import time (constants numba freezes into machine code, the decorators,
    the registries and the layouts the dispatch is generated from), parent packages included.
    Only the modules of the closure are parsed (a worker or a CLI call computes the key at
    start: parsing the report, the plots and the CLI as well cost half a second)."""
    modules = {_module_name(p, package): p for p in sorted(package.rglob("*.py"))}
    pending = [name for name, path in modules.items() if _compiles(path)]
    closure: set[str] = set()
    while pending:
        name = pending.pop()
        if name not in closure:
            closure.add(name)
            pending.extend(_edges(name, modules[name], modules) - closure)
    return sorted(modules[name] for name in closure)


@functools.cache
def _library_versions() -> list[str]:
    """The versions of what compiles the kernel (Python, numba, llvmlite), read without
    importing them."""
    import platform
    from importlib import metadata

    versions = [f"python {platform.python_version()} {platform.machine()}"]
    for distribution in ("numba", "llvmlite", "numpy"):
        try:
            versions.append(f"{distribution} {metadata.version(distribution)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{distribution} missing")
    return versions


def kernel_code_hash_of(package: Path) -> str:
    """16 hex digits of SHA-256 over the compiled closure's paths and sources
    (:func:`_compiled_modules`) and the compiling libraries' versions."""
    digest = hashlib.sha256()
    for path in _compiled_modules(package):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    for version in _library_versions():
        digest.update(version.encode() + b"\0")
    return digest.hexdigest()[:16]


def plugin_code_hash() -> str:
    """16 hex digits of SHA-256 over the installed plug-ins' entry points and the sources of
    the packages they name (:mod:`robtrack.plugins`): the kernel calls their compiled code, so
    a changed plug-in recompiles it. Empty without plug-ins."""
    from robtrack import plugins

    entries = [f"{group} {ep.name} {ep.value}" for group in plugins.GROUPS
               for ep in plugins.entry_points(group)]  # fmt: skip
    if not entries:
        return ""
    digest = hashlib.sha256("\n".join(entries).encode())
    for path in plugins.source_files():
        digest.update(str(path).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


#: the cache subfolder where :func:`kernel_code_hash_of` robtrack is remembered
KEY_FOLDER = "kernel-keys"


def _remembered_kernel_code_hash() -> str:
    """:func:`kernel_code_hash_of` robtrack, remembered in robtrack's cache by what determines
    it: :func:`code_hash` (every module's source: the import graph and the closure's sources
    follow from them) and the compiling libraries' versions. Parsing the closure costs 0.4 s,
    paid by every CLI call and every sweep worker at start; reading the remembered value a few
    milliseconds. The folder is robtrack's trusted cache (as the compiled code it names); a
    remembered text that is not 16 hex digits is ignored and written again."""
    import os
    import re

    from robtrack.cache import trusted_folder
    from robtrack.errors import InputError

    key = hashlib.sha256("\0".join([code_hash(), *_library_versions()]).encode()).hexdigest()
    path = None
    try:
        path = trusted_folder(KEY_FOLDER, create=True) / f"{key[:32]}.txt"
        remembered = path.read_text(encoding="ascii") if path.is_file() else ""
        if re.fullmatch("[0-9a-f]{16}", remembered):
            return remembered
    except (OSError, UnicodeDecodeError, InputError):
        path = None  # an unusable cache: compute it every time, as before
    value = kernel_code_hash_of(_PACKAGE)
    if path is not None:
        temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        try:
            temporary.write_text(value, encoding="ascii")
            os.replace(temporary, path)
        except OSError:
            temporary.unlink(missing_ok=True)
    return value


@functools.cache
def kernel_code_hash() -> str:
    """The numba cache key of this installation: :func:`kernel_code_hash_of` robtrack
    (remembered in the cache by its inputs, :func:`_remembered_kernel_code_hash`), with the
    installed plug-ins' code (:func:`plugin_code_hash`) when there are any."""
    own, plugged = _remembered_kernel_code_hash(), plugin_code_hash()
    if not plugged:
        return own
    return hashlib.sha256(f"{own} {plugged}".encode()).hexdigest()[:16]


#: the repository a source checkout of robtrack lives in (absent for an installed wheel)
_REPOSITORY = _PACKAGE.parents[1]


@functools.cache
def git_state() -> dict[str, object]:
    """The commit and whether tracked files differ from it, when robtrack runs from a checkout."""
    import subprocess

    if not (_REPOSITORY / ".git").exists():
        return {"git_commit": None, "git_dirty": None}
    try:
        commit = subprocess.run(["git", "-C", str(_REPOSITORY), "rev-parse", "HEAD"],
                                capture_output=True, text=True, timeout=5, check=True)  # fmt: skip
        status = subprocess.run(
            ["git", "-C", str(_REPOSITORY), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=True,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return {"git_commit": None, "git_dirty": None}
    return {"git_commit": commit.stdout.strip(), "git_dirty": bool(status.stdout.strip())}


@functools.cache
def host_facts() -> dict[str, str]:
    """The interpreter, platform and the versions of the libraries that shape the numbers."""
    import platform
    from importlib import metadata

    facts = {"python": platform.python_version(), "platform": f"{platform.system()} "
             f"{platform.machine()}"}  # fmt: skip
    for name in ("numpy", "numba", "llvmlite", "scipy", "cvxpy", "clarabel", "h5py"):
        try:
            facts[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            facts[name] = "absent"
    return facts


def run_provenance(
    overrides: Sequence[str] = (), command: Sequence[str] | None = None,
    model_code: str | None = None, kernel: dict[str, str] | None = None,
) -> dict:  # fmt: skip
    """What produced a run: the overrides applied to its scenario file, the command line, the
    version and code hashes, the git commit (from a checkout), the time and the host's facts;
    which code integrated it (``kernel``, ``kernel_backend``, ``kernel_artefact``:
    :func:`robtrack.compiled.c_kernel.provenance`) and, for a serial chain, which code computed its
    dynamics (``model_code``)."""
    from datetime import UTC, datetime

    from robtrack import __version__

    return {
        "overrides": list(overrides),
        "command": list(command) if command is not None else None,
        "robtrack_version": __version__,
        "code_hash": code_hash(),
        "kernel_code_hash": kernel_code_hash(),
        **git_state(),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "host": host_facts(),
        **(kernel or {}),
        **({} if model_code is None else {"model_code": model_code}),
    }


def description_digest(scenario: Any) -> str | None:
    """SHA-256 of the robot a ``serial_chain`` scenario's description gives (its numbers, see
    :meth:`robtrack.chain.Chain.digest`); None for the hand-written models."""
    from robtrack.models import MODELS

    return scenario.robot.chain.digest() if MODELS[scenario.robot.model].described else None
