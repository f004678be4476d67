"""The one numba decorator every compiled function uses, and where its cache lives.

``cache=True`` keeps the compiled code on disk so only the first run pays the JIT;
``error_model='numpy'`` makes division follow IEEE rules instead of raising, which removes a
branch from every division in the hot loop (the kernel detects non-finite states itself).

numba invalidates a cached function only when *its own* source file changes, not when a function
it calls or a constant it reads from another module does. The cache therefore lives in a folder
named after a hash of the kernel's whole import closure and the compiling libraries' versions
(:func:`robtrack.provenance.kernel_code_hash`), so an edit anywhere the compiled code depends on
(a module of offsets included) or an upgrade recompiles, and an edit of the plots, CLI or report
does not.
``NUMBA_CACHE_DIR`` still wins when the user sets it.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numba as nb
from numba.core.errors import NumbaIRAssumptionWarning

from robtrack.cache import cache_base, create_private, trusted_folder
from robtrack.errors import InputError
from robtrack.provenance import kernel_code_hash


def cache_dir() -> Path:
    """Where the compiled kernel is cached (:func:`cache_base`/numba-<kernel code hash>)."""
    return cache_base() / f"numba-{kernel_code_hash()}"


def check_kernel_cache() -> None:
    """Refuse (InputError) a kernel cache folder another user could write: numba's cache holds
    pickles and machine code it loads. Called before the kernel first runs in a process."""
    if not os.environ.get("NUMBA_CACHE_DIR"):
        # created here, private, before numba makes it with the umask's mode
        trusted_folder(cache_dir().name, create=True)


# numba's "pedantic" IR check warns about loop variables of functions inlined into an inlined
# overload (the model dispatch's fallback projection); the compiled code is right (its traces
# are bit-identical to the code before) and the warning is noise on a user's console
warnings.filterwarnings("ignore", category=NumbaIRAssumptionWarning)

if not os.environ.get("NUMBA_CACHE_DIR"):
    nb.config.CACHE_DIR = str(cache_dir())
    # numba makes its cache folder when the first function is decorated, with the umask's mode
    # (0775 under umask 002), which check_kernel_cache would then refuse: make it private first
    try:
        create_private(cache_dir())
    except InputError:
        pass  # unwritable: numba reports it, and check_kernel_cache names the folder

jit = nb.njit(cache=True, error_model="numpy")
#: for the few non-leaf functions of the hot loop: inlined into their caller by numba itself, so
#: their array arguments cost no reference-count updates per call
inline_jit = nb.njit(cache=True, error_model="numpy", inline="always")
#: for the closed loop's right-hand side, called four times per step and too large for LLVM to
#: inline: compiled without numba's reference counting, it no longer increments and decrements
#: its three array arguments atomically on every call (16 % of case 1's time in perf). It must
#: not allocate: numba refuses to compile an allocation without the runtime
borrowing_jit = nb.njit(cache=True, error_model="numpy", _nrt=False)
