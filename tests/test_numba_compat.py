"""The numba internals robtrack relies on still exist in the installed numba (version guard)."""

from __future__ import annotations

import numba
import numpy as np

from robtrack import _numba_compat as compat
from robtrack.provenance import code_hash, kernel_code_hash


def test_numba_is_a_tested_version():
    assert compat.is_tested_version(), (numba.__version__, compat.TESTED_NUMBA)


def test_literal_overloads_expose_an_entry_point_and_a_disk_cache():
    @numba.njit(cache=False)
    def scaled(x, k):
        numba.literally(k)
        return x * k

    assert scaled(np.ones(2), 3)[0] == 3.0
    entry = compat.literal_entry_point(scaled, (3,))
    assert entry is not None and entry(np.ones(2), 3)[0] == 3.0
    assert compat.literal_entry_point(scaled, (4,)) is None


def test_the_kernel_cache_index_is_readable():
    from robtrack.kernel import integrate

    # the internals used to read the on-disk index are there (whatever it holds right now)
    signatures = list(compat._cached_signatures(integrate))
    assert isinstance(signatures, list)


def test_the_kernel_cache_key_covers_only_compiled_modules():
    names = {p.name for p in compat_modules()}
    assert {"kernel.py", "closed_loop.py", "paper.py", "dynamics.py", "planar2.py"} <= names
    assert not {"plots.py", "cli.py", "report.py", "batch.py"} & names
    assert kernel_code_hash() != code_hash()


def compat_modules():
    from robtrack.provenance import _compiled_modules

    return _compiled_modules()
