"""The numba internals robtrack relies on still exist in the installed numba (version guard)."""

from __future__ import annotations

import numba
import numpy as np

from robtrack.compiled import _numba_compat as compat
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
    from robtrack.compiled.kernel import integrate

    # the internals used to read the on-disk index are there (whatever it holds right now)
    signatures = list(compat._cached_signatures(integrate))
    assert isinstance(signatures, list)


def test_the_kernel_cache_key_covers_only_compiled_modules():
    names = {p.name for p in compat_modules()}
    # layout.py holds no compiled code, but eleven compiled modules read its offsets, which
    # numba freezes into machine code: the import closure finds it, a text search did not
    assert {"kernel.py", "closed_loop.py", "paper.py", "dynamics.py", "planar2.py",
            "layout.py", "abi.py"} <= names  # fmt: skip
    assert not {"plots.py", "cli.py", "sections.py", "verdicts.py", "batch.py"} & names
    assert kernel_code_hash() != code_hash()


def compat_modules():
    from robtrack.provenance import _compiled_modules

    return _compiled_modules()


def test_any_byte_of_the_compiled_closure_changes_the_cache_key_and_nothing_else_does(tmp_path):
    """On a scratch copy of the package: a byte appended to each module of the closure changes
    the key (a reordering such as swapping two offsets of layout.py changes bytes too); the same
    edit of a module outside it (plots, CLI, report, sweeps) does not."""
    import shutil

    from robtrack.provenance import _PACKAGE, kernel_code_hash_of

    copy = tmp_path / "robtrack"
    shutil.copytree(_PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    base = kernel_code_hash_of(copy)
    assert base == kernel_code_hash()
    inside = {p.relative_to(_PACKAGE) for p in compat_modules()}
    for path in sorted(copy.rglob("*.py")):
        original = path.read_bytes()
        path.write_bytes(original + b"\n")
        changed = kernel_code_hash_of(copy) != base
        path.write_bytes(original)
        assert changed == (path.relative_to(copy) in inside), path.name
    outside = {p.name for p in copy.rglob("*.py")} - {p.name for p in inside}
    assert {"plots.py", "cli.py", "sections.py", "batch.py", "sweep.py"} <= outside
    # a new module of constants that a compiled module imports joins the closure by itself
    (copy / "offsets_elsewhere.py").write_text("SLOT = 3\n")
    assert kernel_code_hash_of(copy) == base  # imported by nothing compiled yet
    kernel = copy / "compiled" / "kernel.py"
    kernel.write_text(kernel.read_text() + "\nfrom robtrack.offsets_elsewhere import SLOT\n")
    key = kernel_code_hash_of(copy)
    (copy / "offsets_elsewhere.py").write_text("SLOT = 4\n")
    assert kernel_code_hash_of(copy) != key
