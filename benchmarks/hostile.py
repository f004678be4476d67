"""A hostile rerun of robtrack's refusals (issue 25), and the CPU time of refusing.

``python benchmarks/hostile.py`` builds a corpus of malformed and hostile inputs (every numeric
leaf of a full case 1 scenario set to NaN, ±∞, a string, a boolean, −1, 0 and 1e300; broken
YAML; robot descriptions with hostile names, absurd physics, links to other files, 10⁴ links,
deep nesting, entities; sweeps with bad seeds), runs ``robtrack validate`` on each in this
process (the console entry point, as a shell would call it), and counts those refused with exit
status 2 and exactly one line on stderr, those accepted (which may be fine: 0 is a valid value
of many fields) and anything else (a crash). It then measures, in child processes, the CPU time
(user + system, from ``resource.getrusage``) of refusing a bad file from the shell, against that
of validating a good one. benchmarks/run.py records :func:`refusal_cpu`.
"""

from __future__ import annotations

import contextlib
import io
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path
from unittest import mock

import yaml

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "configs" / "case1.yaml"
BAD_VALUES = [float("nan"), float("inf"), float("-inf"), "x", True, -1, 0, 1e300]


def _leaves(tree, prefix=()):
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(
        tree, list) else None  # fmt: skip
    if items is None:
        if isinstance(tree, int | float) and not isinstance(tree, bool):
            yield prefix
        return
    for key, value in items:
        yield from _leaves(value, (*prefix, key))


def _with(tree, path, value):
    import copy

    tree = copy.deepcopy(tree)
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return tree


def corpus(folder: Path) -> list[Path]:
    """Files to refuse, written into ``folder``."""
    from robtrack.scenario import load_scenario

    full = yaml.safe_load(load_scenario(CASE1).to_yaml())
    files: list[Path] = []

    def write(name: str, text: str | bytes) -> None:
        path = folder / name
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        files.append(path)

    for i, path in enumerate(_leaves(full)):
        for j, value in enumerate(BAD_VALUES):
            write(f"leaf{i}_{j}.yaml", yaml.safe_dump(_with(full, path, value)))
    for i, text in enumerate(["robot: [\n", "a: &x 1\nb: *x\n", "- 1\n", "a: " + "[" * 5000,
                              "\x00\xff", "name: \"\\x1b[2J\"\nrobot: 3\n"]):  # fmt: skip
        write(f"yaml{i}.yaml", text.encode("utf-8", "surrogateescape"))
    hostile = ["x */ __attribute__((constructor)) static void f(void){} /*", "a\nb", "\x1b[31m"]
    dh = yaml.safe_load((ROOT / "src/robtrack/robots/puma560.yaml").read_text())
    robot = {"model": "serial_chain", "loads": [{"alpha": [0.0] * 18}]}
    scenario = yaml.safe_load((ROOT / "configs/puma560.yaml").read_text())
    variants = {f"name{i}": {"name": name} for i, name in enumerate(hostile)}
    variants |= {"a": {"links": [{**dh["links"][0], "a": 1e300}, *dh["links"][1:]]},
                 "mass": {"links": [{**dh["links"][0], "mass": -1.0}, *dh["links"][1:]]},
                 "inertia": {"links": [{**dh["links"][0], "inertia": {"xx": -1.0}},
                                       *dh["links"][1:]]}}  # fmt: skip
    for label, change in variants.items():
        (folder / f"dh_{label}.yaml").write_text(yaml.safe_dump({**dh, **change}))
        write(f"scenario_dh_{label}.yaml", yaml.safe_dump(
            {**scenario, "robot": {**robot, "description": f"dh_{label}.yaml"}}))  # fmt: skip
    secret = folder / "secret.txt"
    secret.write_text("root:x:0:0:secret\n")
    for suffix in (".urdf", ".yaml"):
        link = folder / f"link{suffix}"
        link.unlink(missing_ok=True)
        link.symlink_to(secret)
        write(f"scenario_link{suffix}.yaml", yaml.safe_dump(
            {**scenario, "robot": {**robot, "description": link.name}}))  # fmt: skip
    links = "".join(f'<link name="l{i}"/>' for i in range(10_001))
    urdfs = {
        "many": f"<robot>{links}</robot>",
        "deep": "<robot>" + "<a>" * 1000 + "</robot>",
        "entity": '<!DOCTYPE r [<!ENTITY e "x">]><robot>&e;</robot>',
        "nan": '<robot><link name="a"><inertial><mass value="nan"/></inertial></link></robot>',
    }
    for label, text in urdfs.items():
        (folder / f"{label}.urdf").write_text(text)
        write(f"scenario_urdf_{label}.yaml", yaml.safe_dump(
            {**scenario, "robot": {**robot, "description": f"{label}.urdf"}}))  # fmt: skip
    for label, seeds in {"negative": [-1], "huge": [2**64], "count": 10**9}.items():
        write(f"sweep_{label}.yaml", yaml.safe_dump({"name": "s", "base": str(CASE1),
                                                     "seeds": seeds}))  # fmt: skip
    return files


def validate_in_process(path: Path) -> tuple[int, str]:
    from robtrack.cli import main

    err = io.StringIO()
    code: object = 0
    with (mock.patch.object(sys, "argv", ["robtrack", "validate", str(path)]),
          contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err)):  # fmt: skip
        try:
            main()
        except SystemExit as exc:
            code = exc.code
    return (code if isinstance(code, int) else 1), err.getvalue()


def rerun() -> dict:
    """Counts of the corpus: refused with exit 2 and one line, accepted, anything else."""
    counts = {"tried": 0, "refused_one_line": 0, "accepted": 0, "other": 0, "leaked": 0}
    with tempfile.TemporaryDirectory() as work:
        for path in corpus(Path(work)):
            code, err = validate_in_process(path)
            counts["tried"] += 1
            if code == 2 and err.count("\n") == 1:
                counts["refused_one_line"] += 1
            elif code == 0:
                counts["accepted"] += 1
            else:
                counts["other"] += 1
                print(f"hostile: {path.name}: exit {code}: {err[:200]!r}", file=sys.stderr)
            counts["leaked"] += "secret" in err
    return counts


def _child_cpu(args: list[str]) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "robtrack", *args], capture_output=True, cwd=ROOT,
                   env={**os.environ, "PYTHONWARNINGS": "ignore"})  # fmt: skip
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def refusal_cpu(repeat: int = 5) -> dict:
    """CPU seconds (median of ``repeat``) of ``robtrack validate`` refusing a file that fails
    the schema, of ``robtrack run`` refusing it, and of validating the good case 1 (which builds
    the system and so imports the simulator), each in a fresh process."""
    import statistics

    with tempfile.TemporaryDirectory() as work:
        bad = Path(work) / "bad.yaml"
        bad.write_text(CASE1.read_text().replace("t_final: 20", "t_final: -20"))
        many = Path(work) / "many.yaml"
        many.write_text(yaml.safe_dump({"name": "many", "base": str(CASE1), "seeds": 100_000}))
        measured = {
            "validate_invalid_cpu_s": [_child_cpu(["validate", str(bad)]) for _ in range(repeat)],
            "run_invalid_cpu_s": [_child_cpu(["run", str(bad)]) for _ in range(repeat)],
            "validate_valid_cpu_s": [_child_cpu(["validate", str(CASE1)]) for _ in range(repeat)],
            "validate_100000_seeds_cpu_s": [_child_cpu(["validate", "-q", str(many)])],
        }
    return {key: statistics.median(values) for key, values in measured.items()}


if __name__ == "__main__":
    print(rerun())
    print(refusal_cpu())
