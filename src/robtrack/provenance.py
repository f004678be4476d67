"""What produced an output: content hashes of robtrack's code, the git commit, the host.

:func:`code_hash` covers every module of the installed package, so a resumed sweep or a reused
report run re-executes whenever any code that could change its numbers changed, not only on a
version bump. :func:`kernel_code_hash` covers only the modules with compiled functions (those
that import :mod:`robtrack._jit` or define numba overloads, and ``_jit`` itself), so editing the
plots, the CLI or the report does not recompile the kernel.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Sequence
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def code_hash() -> str:
    """16 hex digits of SHA-256 over robtrack's module paths and sources."""
    digest = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(_PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _compiled_modules() -> list[Path]:
    """The modules whose source numba compiles: ``_jit`` and every module that imports it."""
    found = []
    for path in sorted(_PACKAGE.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        compiled = "from robtrack._jit import" in text or "from numba.extending import" in text
        if path.name in ("_jit.py", "_numba_compat.py") or compiled:
            found.append(path)
    return found


@functools.cache
def kernel_code_hash() -> str:
    """16 hex digits of SHA-256 over the compiled modules' paths and sources."""
    digest = hashlib.sha256()
    for path in _compiled_modules():
        digest.update(path.relative_to(_PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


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
    model_code: str | None = None,
) -> dict:  # fmt: skip
    """What produced a run: the overrides applied to its scenario file, the command line, the
    version and code hashes, the git commit (from a checkout), the time and the host's facts;
    for a serial chain also which code computed its dynamics (``model_code``)."""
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
        **({} if model_code is None else {"model_code": model_code}),
    }
