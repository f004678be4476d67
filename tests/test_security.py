"""Nothing runs that the user did not write (issue 25): robot files never reach generated code,
the compiled cache is verified before it is loaded, robot descriptions are bounded and checked
like DH tables, error lines echo no foreign content, sweep outputs are bound to their runs, and
invalid input is refused before anything heavy is imported.

No wall-clock thresholds: "fast" is proven structurally (what a path imports, how many scenarios
a validation builds)."""

from __future__ import annotations

import dataclasses
import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from robtrack import chain_code
from robtrack.chain import load_chain, resolve_description
from robtrack.errors import InputError

#: names a hostile robot file might carry: comment terminators, preprocessor lines, quotes,
#: backslashes, newlines, trigraphs, NUL, a constructor, a very long name
HOSTILE_NAMES = [
    'x */ __attribute__((constructor)) static void f(void){ system("touch /tmp/owned"); } /*',
    '*/\n#include "/etc/passwd"\n/*',
    "a\\\nb",
    "'\"",
    "??/ ??= ??(",
    "#define rt_inertia exit",
    "\x00nul",
    "\r\n\t",
    "é漢字",
    "n" * 100_000,
]


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    """A private, empty robtrack cache and a fresh view of the compiled chains."""
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    monkeypatch.setenv("ROBTRACK_CACHE_DIR", str(folder))
    monkeypatch.setattr(chain_code, "_LOADED", {})
    monkeypatch.setattr(chain_code, "_WARNED", set())
    chain_code._compiler.cache_clear()
    yield folder
    chain_code._compiler.cache_clear()


def _renamed(chain, name):
    joints = tuple(dataclasses.replace(j, name=f"{name}{i}") for i, j in enumerate(chain.joints))
    return dataclasses.replace(chain, name=name, joints=joints, source=name)


PLANAR2 = load_chain(resolve_description("planar2"))


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=range(len(HOSTILE_NAMES)))
def test_names_never_reach_the_generated_source(name):
    source = chain_code.generate_source(_renamed(PLANAR2, name))
    assert source == chain_code.generate_source(_renamed(PLANAR2, "plain"))
    assert source.isascii() and "constructor" not in source and "#" not in source


def test_a_hostile_name_compiles_to_the_library_of_a_plain_name(cache):
    plain, _ = chain_code.compile_source(chain_code.generate_source(_renamed(PLANAR2, "plain")))
    for name in HOSTILE_NAMES[:2]:
        hostile = chain_code.load(_renamed(PLANAR2, name))
        assert hostile.path == plain


def test_a_non_finite_constant_never_reaches_the_source():
    joint = dataclasses.replace(PLANAR2.joints[0], translation=PLANAR2.joints[0].translation * 0
                                + float("nan"))  # fmt: skip
    with pytest.raises(ValueError, match="non-finite"):
        chain_code.generate_source(dataclasses.replace(PLANAR2, joints=(joint,)))


def _evil_library(folder: Path) -> bytes:
    """A shared library whose constructor leaves a mark: what a foreign .so could do."""
    c_file = folder / "evil.c"
    mark = folder / "constructor-ran"
    c_file.write_text(
        textwrap.dedent(f"""
        #include <stdio.h>
        __attribute__((constructor)) static void mark(void) {{
            FILE *f = fopen("{mark}", "w"); if (f) fclose(f); }}
        void rt_inertia(void) {{}}
    """)
    )
    out = folder / "evil.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(out), str(c_file)], check=True)
    return out.read_bytes()


def test_a_foreign_or_truncated_library_is_rebuilt_never_loaded(cache, tmp_path):
    source = chain_code.generate_source(PLANAR2)
    target, fd = chain_code.compile_source(source)
    os.close(fd)
    good = target.read_bytes()
    # a foreign library under the chain's name: its constructor must not run
    target.write_bytes(_evil_library(tmp_path))
    with pytest.warns(RuntimeWarning, match="digest does not check"):
        loaded = chain_code.load(PLANAR2)
    assert not (tmp_path / "constructor-ran").exists()
    assert target.read_bytes() == good and loaded.path == target
    # a truncated one (SIGBUS territory if it were mapped) and a missing sidecar: rebuilt
    for damage in ("truncate", "sidecar"):
        chain_code._LOADED.clear()
        if damage == "truncate":
            target.write_bytes(good[: len(good) // 3])
        else:
            target.with_suffix(".json").unlink()
        with pytest.warns(RuntimeWarning, match="rebuilding"):
            chain_code.load(PLANAR2)
        assert target.read_bytes() == good


def test_a_cache_folder_others_can_write_is_refused(cache):
    cache.chmod(0o777)
    try:
        with pytest.raises(InputError, match=f"cache folder {cache}: writable by other users"):
            chain_code.library_dir()
        from robtrack._jit import check_kernel_cache

        with pytest.raises(InputError, match="writable by other users"):
            check_kernel_cache()
    finally:
        cache.chmod(0o700)
    (cache / "chains").mkdir()
    (cache / "chains").chmod(0o775)
    with pytest.raises(InputError, match="chains: writable by other users"):
        chain_code.library_dir()


def test_a_hanging_compiler_is_stopped_and_the_generic_model_runs(cache, tmp_path, monkeypatch):
    fake = tmp_path / "slowcc"
    fake.write_text('#!/bin/sh\nif [ "$1" = "--version" ]; then echo "slowcc 1"; exit 0; fi\n'
                    "sleep 300\n")  # fmt: skip
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("CC", str(fake))
    monkeypatch.setenv(chain_code.TIMEOUT_ENVIRONMENT, "0.5")
    with pytest.warns(RuntimeWarning, match="generated C unavailable"):
        assert chain_code.addresses(PLANAR2) is None
    monkeypatch.setenv(chain_code.TIMEOUT_ENVIRONMENT, "soon")
    with pytest.raises(InputError, match="ROBTRACK_CC_TIMEOUT"):
        chain_code.compile_timeout()


def test_cc_with_arguments_is_split_as_a_shell_would(cache, monkeypatch):
    monkeypatch.setenv("CC", "gcc -O0")
    command, _ = chain_code._compiler()
    assert command[1:] == ("-O0",) and Path(command[0]).name.startswith("gcc")
    assert chain_code.addresses(PLANAR2) is not None


if sys.platform != "linux":  # pragma: no cover
    pytestmark = pytest.mark.skip("the loader checks are Linux's")
