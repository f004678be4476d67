"""What produced an output: content hashes of robtrack's code.

:func:`code_hash` covers every module of the installed package, so a resumed sweep or a reused
report run re-executes whenever any code that could change its numbers changed, not only on a
version bump. :func:`kernel_code_hash` covers only the modules with compiled functions (those
that import :mod:`robtrack._jit`, and ``_jit`` itself), so editing the plots, the CLI or the
report does not recompile the kernel.
"""

from __future__ import annotations

import functools
import hashlib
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
        if path.name in ("_jit.py", "_numba_compat.py") or "from robtrack._jit import" in text:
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
