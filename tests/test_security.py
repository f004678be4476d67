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

from robtrack.chain import load_chain, resolve_description
from robtrack.compiled import chain_code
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
    # a truncated one and a missing sidecar: rebuilt. (The damage is a new file under the name,
    # as an attacker would write it: truncating the library this process has mapped would
    # crash the process itself, which no check before loading can prevent.)
    for damage in ("truncate", "sidecar"):
        if damage == "truncate":
            cut = tmp_path / "cut.so"
            cut.write_bytes(good[: len(good) // 3])
            os.replace(cut, target)
        else:
            target.with_suffix(".json").unlink()
        with pytest.warns(RuntimeWarning, match="rebuilding"):
            _, fd = chain_code.compile_source(source)
        os.close(fd)
        assert target.read_bytes() == good


def test_a_cache_folder_others_can_write_is_refused(cache):
    cache.chmod(0o777)
    try:
        with pytest.raises(InputError, match=f"cache folder {cache}: writable by other users"):
            chain_code.library_dir()
        from robtrack.compiled._jit import check_kernel_cache

        with pytest.raises(InputError, match="writable by other users"):
            check_kernel_cache()
    finally:
        cache.chmod(0o700)
    (cache / "chains").mkdir(exist_ok=True)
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


def test_a_huge_compile_timeout_is_refused_in_one_line(monkeypatch):
    monkeypatch.setenv(chain_code.TIMEOUT_ENVIRONMENT, "1e308")  # it overflowed the timers
    with pytest.raises(InputError, match="at most 86400"):
        chain_code.compile_timeout()


def test_a_compiler_that_leaves_a_process_holding_its_output_cannot_hang_robtrack(tmp_path):
    """A driver that exits at once but leaves a background child holding its stdout and
    stderr (which kept robtrack's read of a pipe waiting past the timeout, 300 s seen): the
    call returns when the driver exits, and nothing of the compile's group survives it."""
    import time

    from robtrack.compiled.c_build import _run_bounded

    pid_file = tmp_path / "child.pid"
    fake = tmp_path / "forkcc"
    fake.write_text(f"#!/bin/sh\n(sleep 300; echo late) &\necho $! > {pid_file}\n"
                    "echo driver done\nexit 0\n")  # fmt: skip
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    start = time.monotonic()
    result = _run_bounded([str(fake)], timeout=60.0)
    assert result.returncode == 0 and "driver done" in result.stdout
    assert time.monotonic() - start < 30.0  # far below both the 60 s limit and the sleep
    child = int(pid_file.read_text())
    for _ in range(100):  # SIGKILL is delivered at once; reaping by init may take a moment
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        if _is_zombie(child):
            break
        time.sleep(0.05)
    else:
        pytest.fail("the compiler's background child outlived it")


def _is_zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except OSError:
        return True


def test_killing_robtrack_mid_compile_leaves_no_compiler_and_no_build_folder(cache, tmp_path):
    """SIGKILL of a robtrack compiling: the kernel kills the compiler with it (its death
    signal), and the next compile removes the dead build's folder."""
    import signal
    import textwrap
    import time

    pid_file = tmp_path / "cc.pid"
    fake = tmp_path / "slowcc"
    fake.write_text('#!/bin/sh\nif [ "$1" = "--version" ]; then echo "slowcc 1"; exit 0; fi\n'
                    f"echo $$ > {pid_file}\nexec sleep 300\n")  # fmt: skip
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    script = textwrap.dedent("""
        from robtrack.compiled.c_build import compile_source
        compile_source("int robtrack_probe(void) { return 1; }")
    """)
    env = {**os.environ, "CC": str(fake), "ROBTRACK_CACHE_DIR": str(cache)}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    for _ in range(400):
        if pid_file.exists() and pid_file.read_text().strip():
            break
        time.sleep(0.05)
    compiler = int(pid_file.read_text())
    builds = list((cache / "chains").glob(".build-*"))
    assert builds, "the compile had started"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    for _ in range(100):
        if _is_zombie(compiler) or not Path(f"/proc/{compiler}").exists():
            break
        time.sleep(0.05)
    else:
        pytest.fail("the compiler outlived robtrack")
    from robtrack.compiled import c_build

    c_build._compiler.cache_clear()
    _, fd = c_build.compile_source("int robtrack_probe2(void) { return 2; }")
    os.close(fd)
    assert list((cache / "chains").glob(".build-*")) == []  # the dead build tidied


def test_cc_with_arguments_is_split_as_a_shell_would(cache, monkeypatch):
    monkeypatch.setenv("CC", "gcc -O0")
    command, _ = chain_code._compiler()
    assert command[1:] == ("-O0",) and Path(command[0]).name.startswith("gcc")
    assert chain_code.addresses(PLANAR2) is not None


if sys.platform != "linux":  # pragma: no cover
    pytestmark = pytest.mark.skip("the loader checks are Linux's")


# --- robot descriptions -------------------------------------------------------------------------

URDF_LINK = """  <link name="link{i}"><inertial><origin xyz="0.5 0 0" rpy="0 0 0"/>
    <mass value="{mass}"/>
    <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
"""
URDF_JOINT = """  <joint name="joint{i}" type="revolute">
    <parent link="link{p}"/><child link="link{i}"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="{axis}"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
"""


def urdf(n: int = 2, mass="1", ixx="0.1", axis="0 0 1") -> str:
    """A serial URDF of n revolute joints; the last body gets the given mass, ixx and axis."""
    parts = ['<?xml version="1.0"?>\n<robot name="probe">\n  <link name="link0"/>\n']
    for i in range(1, n + 1):
        last = i == n
        parts.append(URDF_LINK.format(i=i, mass=mass if last else "1", ixx=ixx if last else "0.1"))
        parts.append(URDF_JOINT.format(i=i, p=i - 1, axis=axis if last else "0 0 1"))
    return "".join([*parts, "</robot>\n"])


def test_the_urdf_probe_itself_loads(tmp_path):
    path = tmp_path / "ok.urdf"
    path.write_text(urdf())
    assert load_chain(path).n == 2


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"mass": "nan"}, "line 12: <mass> value: needs finite numbers"),
        ({"mass": "-1"}, "mass"),
        ({"ixx": "-0.5"}, "not positive semi-definite"),
        ({"ixx": "0.5"}, "triangle inequality"),
        ({"axis": "0 0 0"}, "axis"),
        ({"mass": "1e300"}, "mass"),
    ],
)
def test_urdf_bodies_are_held_to_the_rules_of_dh_tables(tmp_path, change, needle):
    path = tmp_path / "bad.urdf"
    path.write_text(urdf(**change))
    with pytest.raises(InputError, match=needle) as info:
        load_chain(path)
    assert str(info.value).startswith(f"{path}: joint 2" if "line" not in needle else str(path))


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("a", 1e300, "links.1.a: .* sane range"),
        ("mass", 1e300, "links.1.mass: .* sane"),
        ("inertia", {"xx": 1e300}, "links.1.inertia.xx: .* sane"),
    ],
)
def test_absurd_dh_magnitudes_are_refused(tmp_path, field, value, needle):
    from robtrack.scenario import read_yaml

    table = read_yaml(resolve_description("puma560"))
    table["links"][1][field] = value
    with pytest.raises(InputError, match=needle):
        from robtrack.chain import chain_from_dh

        chain_from_dh(table, "probe.yaml")


def test_a_huge_urdf_is_refused_at_the_limit_before_pinocchio(tmp_path, monkeypatch):
    import robtrack.chain as chain_module

    def no_pinocchio():
        raise AssertionError("pinocchio was asked to parse a file beyond the limits")

    monkeypatch.setattr(chain_module, "import_pinocchio", no_pinocchio)
    from robtrack.chain import DescriptionLimits

    path = tmp_path / "long.urdf"
    path.write_text(urdf(1_000))
    with pytest.raises(InputError, match="more than 256 <link> and <joint> elements"):
        load_chain(path)
    # the 10,000-link URDF that segfaulted pinocchio: refused by its size, and by its links
    # when the size limit is raised
    path.write_text(urdf(10_000))
    with pytest.raises(InputError, match=r"robot\.description_limits\.bytes"):
        load_chain(path)
    with pytest.raises(InputError, match="more than 256"):
        load_chain(path, DescriptionLimits(bytes=chain_module.CEILING_BYTES))
    deep = tmp_path / "deep.urdf"
    deep.write_text("<robot>" + "<a>" * 100_000 + "</a>" * 100_000 + "</robot>")
    with pytest.raises(InputError, match="nested deeper than 32"):
        load_chain(deep)
    big = tmp_path / "big.urdf"
    big.write_text(urdf() + "<!--" + "x" * 5_000_000 + "-->")
    with pytest.raises(InputError, match="over the limit of 4000000"):
        load_chain(big)
    entity = tmp_path / "entity.urdf"
    entity.write_text('<!DOCTYPE r [<!ENTITY e SYSTEM "file:///etc/passwd">]><robot>&e;</robot>')
    with pytest.raises(InputError, match="DOCTYPE"):
        load_chain(entity)


@pytest.mark.parametrize("limits", ["above the ceilings", "at the ceilings"])
def test_a_scenario_cannot_raise_the_limits_past_a_crash(tmp_path, limits):
    """The 10,000-link URDF kills pinocchio's parser (SIGSEGV) when it gets that far: with the
    limits raised in the scenario, robtrack still refuses it (exit 2, one line), in a process of
    its own so that a signal would show."""
    from tests.test_cli import robtrack_process

    from robtrack.chain import CEILING_BYTES, CEILING_DEPTH, CEILING_LINKS

    (tmp_path / "long.urdf").write_text(urdf(10_000))
    raised = {"bytes": CEILING_BYTES, "links": CEILING_LINKS, "depth": CEILING_DEPTH}
    if limits == "above the ceilings":
        raised = {"bytes": 10**9, "links": 10**6, "depth": 10**4}
    tree = {"robot": {"model": "serial_chain", "description": "long.urdf",
                      "description_limits": raised, "loads": [{"alpha": [0.0] * 6}]},
            "initial": {"q": [0.0, 0.0]},
            "trajectory": {"joints": [{"constant": 0.0}, {"constant": 0.0}]}}  # fmt: skip
    scenario = tmp_path / "s.yaml"
    import yaml

    scenario.write_text(yaml.safe_dump(tree))
    proc = robtrack_process("validate", scenario)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    (line,) = proc.stderr.strip().splitlines()
    needle = "less than or equal" if limits == "above the ceilings" else "more than 2048"
    assert needle in line and str(scenario) in line, line
    with pytest.raises(ValueError, match="ceiling"):
        from robtrack.chain import DescriptionLimits

        DescriptionLimits(links=CEILING_LINKS + 1)


def test_the_limits_can_be_raised_from_the_scenario(tmp_path):
    from robtrack.chain import DescriptionLimits

    path = tmp_path / "two.urdf"
    path.write_text(urdf(2))
    with pytest.raises(InputError, match="more than 3"):
        load_chain(path, DescriptionLimits(links=3))
    assert load_chain(path, DescriptionLimits(links=5)).n == 2


SECRET = "root:x:0:0:secret-first-line:/root:/bin/bash"


@pytest.mark.parametrize("suffix", [".urdf", ".yaml"])
def test_a_link_to_another_file_is_refused_without_quoting_it(tmp_path, suffix):
    from robtrack.scenario import scenario_from_dict

    secret = tmp_path / "passwd"
    secret.write_text(f"{SECRET}\nsecond_key: 1\n")
    (tmp_path / f"x{suffix}").symlink_to(secret)
    tree = {"robot": {"model": "serial_chain", "description": f"x{suffix}",
                      "loads": [{"alpha": [0.0] * 6}]},
            "initial": {"q": [0.0, 0.0]},
            "trajectory": {"joints": [{"constant": 0.0}, {"constant": 0.0}]}}  # fmt: skip
    with pytest.raises(InputError) as info:
        scenario_from_dict(tree, str(tmp_path / "s.yaml"), [], tmp_path)
    assert "secret" not in str(info.value) and "/bin/bash" not in str(info.value)
    assert "not a .urdf or .yaml file" in str(info.value)


def test_a_yaml_that_is_not_a_dh_table_is_not_quoted(tmp_path):
    path = tmp_path / "other.yaml"
    path.write_text("api_token_hunter2: 1\nlinks_elsewhere: 2\n")
    with pytest.raises(InputError, match="not a DH table") as info:
        load_chain(path)
    assert "hunter2" not in str(info.value)


def test_a_newline_in_a_file_name_stays_on_one_line(tmp_path):
    from tests.test_cli import robtrack

    path = tmp_path / "two\nlines.yaml"
    path.write_text("robot: [\n")
    result = robtrack("validate", str(path))
    code, err = result.returncode, result.stderr
    assert code == 2 and err.count("\n") == 1 and "two\\nlines.yaml" in err


# --- sweep outputs --------------------------------------------------------------------------------


def _sharded(tmp_path, name="t", seeds=8):
    import yaml
    from tests.conftest import CONFIGS

    from robtrack.sweep import load_sweep

    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({
        "name": name, "base": str(CONFIGS / "case1.yaml"), "seeds": seeds,
        "overrides": {"simulation.t_final": 0.2, "output.plots": False},
    }))  # fmt: skip
    return load_sweep(path)


def _manifest_lines(out):
    import json

    return [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]


def _write_manifest(out, entries):
    import json

    (out / "manifest.jsonl").write_text("".join(json.dumps(e) + "\n" for e in entries))


def test_a_tampered_manifest_or_a_foreign_shard_is_never_reused(tmp_path):
    from robtrack.batch import run_sweep
    from robtrack.rows import read_csv

    quiet = {"progress": False, "figures": False, "layout": "shards", "workers": 1}
    sweep, runs = _sharded(tmp_path)
    out = tmp_path / "out"
    run_sweep(sweep, runs, out, **quiet)
    truth = {row["run_id"]: row for row in read_csv(out / "summary.csv")}
    entries = _manifest_lines(out)
    shard_entries = [e for e in entries if "shard" in e]
    # 1. two run ids swapped inside one manifest line (hashes and digests travel with them)
    first = shard_entries[0]
    assert len(first["runs"]) >= 2
    first["runs"][0], first["runs"][1] = first["runs"][1], first["runs"][0]
    _write_manifest(out, entries)
    with pytest.warns(RuntimeWarning, match="2 run"):
        again = run_sweep(sweep, runs, out, resume=True, **quiet)
    assert again.executed == 2 and again.reused == len(runs) - 2
    assert {r["run_id"]: r["max_abs_error_final_1"] for r in read_csv(out / "summary.csv")} == {
        k: v["max_abs_error_final_1"] for k, v in truth.items()}  # fmt: skip
    # 2. another sweep's shard dropped in, its digest updated, listed for this sweep's runs
    other_sweep, other_runs = _sharded(tmp_path, name="other")
    other = tmp_path / "other"
    run_sweep(other_sweep, other_runs, other, **quiet)
    foreign = next(e for e in _manifest_lines(other) if "shard" in e)
    (out / "shards" / foreign["shard"]).write_bytes((other / "shards" / foreign["shard"])
                                                    .read_bytes())  # fmt: skip
    entries = _manifest_lines(out)
    mine = next(e for e in reversed(entries) if "shard" in e)
    mine.update(shard=foreign["shard"], sha256=foreign["sha256"])
    _write_manifest(out, entries)
    with pytest.warns(RuntimeWarning, match="does not match"):
        again = run_sweep(sweep, runs, out, resume=True, **quiet)
    assert again.executed == len(mine["runs"])
    assert {r["run_id"]: r["max_abs_error_final_1"] for r in read_csv(out / "summary.csv")} == {
        k: v["max_abs_error_final_1"] for k, v in truth.items()}  # fmt: skip


def test_malformed_manifest_lines_are_skipped_and_counted_never_a_crash(tmp_path):
    from robtrack.batch import run_sweep

    quiet = {"progress": False, "figures": False, "layout": "shards", "workers": 1}
    sweep, runs = _sharded(tmp_path, seeds=1)
    out = tmp_path / "out"
    run_sweep(sweep, runs, out, **quiet)
    with open(out / "manifest.jsonl", "a") as f:
        f.write(
            '[1, 2]\n{"shard": 7}\n{"shard": "shard-0-00001.h5", "sha256": "x", '
            '"runs": [[1, 2]]}\n{"shard": "s", "sha256": "x", "runs": "abc"}\nnull\n'
        )
    with pytest.warns(RuntimeWarning, match="5 malformed line"):
        again = run_sweep(sweep, runs, out, resume=True, **quiet)
    assert (again.executed, again.reused) == (0, len(runs))


def test_two_concurrent_compares_into_one_folder_the_second_exits_2(tmp_path):
    from tests.test_cli import robtrack

    from robtrack.io import writer_lock

    sweep_file = tmp_path / "t.yaml"
    _sharded(tmp_path)
    out = tmp_path / "out"
    for layout in ("folders", "shards"):
        with writer_lock(out):  # another compare (this process stands for it) holds the folder
            result = robtrack("compare", str(sweep_file), "--out", str(out), "--layout", layout,
                              "-q")  # fmt: skip
        assert result.returncode == 2, result.stderr
        assert f"{out}: another robtrack process (pid {os.getpid()}) is writing" in result.stderr
        assert not (out / "summary.csv").exists()


# --- refusing fast: what the invalid-input path imports -------------------------------------------

HEAVY = ("numba", "llvmlite", "cvxpy", "h5py", "matplotlib", "pinocchio", "scipy")

PROBE = """
import sys
from robtrack.cli import main
for argv in ARGVS:
    sys.argv = ["robtrack", *argv]
    try:
        main()
    except SystemExit as exc:
        assert exc.code == 2, (argv, exc.code)
    else:
        raise AssertionError(argv)
print(",".join(sorted(m for m in HEAVY if m in sys.modules)))
"""


def test_invalid_input_is_refused_before_anything_heavy_is_imported(tmp_path):
    """The structural form of "exit 2 within a fraction of a second": the refusal path of every
    command loads neither numba nor the solver, HDF5, plotting or pinocchio (importing numba
    alone costs about a second of CPU; benchmarks/run.py measures the refusal's CPU time)."""
    import json

    import yaml
    from tests.conftest import CONFIGS

    case1 = yaml.safe_load((CONFIGS / "case1.yaml").read_text())
    bad = {
        "syntax.yaml": "robot: [\n",
        "unknown.yaml": yaml.safe_dump({**case1, "robto": 1}),
        "negative.yaml": yaml.safe_dump({**case1, "simulation": {"dt": -1.0}}),
        "seed.yaml": yaml.safe_dump({**case1, "switching": {"seed": -3}}),
        "urdf.yaml": yaml.safe_dump({**case1, "robot": {"model": "serial_chain",
                                     "description": "robot.urdf", "loads": [{"alpha": [0] * 6}]}}),
        "sweep.yaml": yaml.safe_dump({"name": "s", "base": str(CONFIGS / "case1.yaml"),
                                      "seeds": [-1, 2]}),
    }  # fmt: skip
    (tmp_path / "robot.urdf").write_text(urdf(2, mass="nan"))
    for name, text in bad.items():
        (tmp_path / name).write_text(text)
    argvs = [[command, str(tmp_path / name)] for name in bad if name != "sweep.yaml"
             for command in ("validate", "run", "solve-p")]  # fmt: skip
    argvs += [["compare", str(tmp_path / "sweep.yaml")], ["validate", str(tmp_path / "sweep.yaml")]]
    code = f"ARGVS = {json.dumps(argvs)}\nHEAVY = {HEAVY!r}\n{PROBE}"
    probe = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           cwd=tmp_path, timeout=300)  # fmt: skip
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "", f"imported on the refusal path: {probe.stdout}"


def test_validate_builds_a_sweep_per_cell_not_per_seed(tmp_path, monkeypatch):
    """100,000 runs of two scenarios: two validated and built, not 100,000."""
    import yaml
    from tests.conftest import CONFIGS
    from tests.test_cli import robtrack as cli

    from robtrack import simulation, sweep

    built, validated = [], []
    real_build, real_validate = simulation.build_system, sweep.build_run_scenario
    monkeypatch.setattr(simulation, "build_system",
                        lambda sc: built.append(sc) or real_build(sc))  # fmt: skip
    monkeypatch.setattr(sweep, "build_run_scenario",
                        lambda *a: validated.append(a) or real_validate(*a))  # fmt: skip
    path = tmp_path / "many.yaml"
    path.write_text(yaml.safe_dump({"name": "many", "base": str(CONFIGS / "case1.yaml"),
                                    "seeds": 50_000, "variants": {"a": {}, "b": {}}}))  # fmt: skip
    result = cli("validate", "-q", str(path))
    assert result.returncode == 0, result.stderr
    assert "ok (sweep of 100000 runs, 2 distinct scenarios checked)" in result.stdout
    assert len(built) == 2 and len(validated) == 2


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ("switching.seed=-1", "greater than or equal to 0"),
        ("switching.seed=100000000000000000000000000000", "less than 9223372036854775808"),
        ("controller.P=[[1e300,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "beyond the sane range"),
        ("controller.P=[[1e13,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "controller.P: an entry"),
        ("controller.lmi.Q=1e300", "beyond the sane range"),
        ("controller.rho=1e300", "beyond the sane range"),
        ("robot.loads.0.r1=1e300", "loads.0.r1: 1e+300 is beyond the sane range"),
    ],
)
def test_seeds_and_magnitudes_out_of_range_exit_2(override, needle):
    from tests.conftest import CONFIGS
    from tests.test_cli import robtrack as cli

    for command in ("validate", "solve-p"):
        result = cli(command, str(CONFIGS / "case1.yaml"), "--set", override)
        assert result.returncode == 2 and needle in result.stderr, (command, result.stderr)
        assert result.stderr.count("\n") == 1


def test_sweep_seeds_out_of_range_exit_2(tmp_path):
    import yaml
    from tests.conftest import CONFIGS
    from tests.test_cli import robtrack as cli

    for seeds in ([-1, 2], [2**63]):
        path = tmp_path / "s.yaml"
        path.write_text(yaml.safe_dump({"name": "s", "base": str(CONFIGS / "case1.yaml"),
                                        "seeds": seeds}))  # fmt: skip
        for command in ("validate", "compare"):
            result = cli(command, str(path))
            assert result.returncode == 2 and "0 ≤ seed < 2**63" in result.stderr, result.stderr


def test_a_group_writable_umask_does_not_make_robtrack_refuse_its_own_cache(tmp_path):
    """Under umask 002 (common for users with their own group) the folders robtrack creates
    are still private: it makes them 0700 itself, before numba or gcc write there."""
    code = """
import os, stat, sys
os.umask(0o002)
from robtrack.compiled._jit import check_kernel_cache, cache_dir
import robtrack.compiled._state
from robtrack.compiled.chain_code import library_dir
check_kernel_cache()
for folder in (cache_dir().parent, cache_dir(), library_dir(), cache_dir().parent / "generated"):
    mode = stat.S_IMODE(folder.stat().st_mode)
    assert mode == 0o700, (folder, oct(mode))
print("ok")
"""
    env = {**os.environ, "ROBTRACK_CACHE_DIR": str(tmp_path / "fresh" / "cache")}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]
