"""What produced an output: the code's content hash (and, later, more run facts).

The hash covers every module of the installed package, so a resumed sweep or a reused report run
re-executes whenever any code that could change its numbers changed, not only on a version bump.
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
