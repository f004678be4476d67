"""Extending robtrack from outside: an installed package registers a law (with a state and a
setting of its own) through the ``robtrack.controllers`` entry point, and it is validated, run,
swept and contract-tested like a shipped law, without a line of robtrack changed (issue 26).

The example package is tests/plugins (``pip install ./tests/plugins`` installs it for real).
Here it is installed as pip would leave it, without pip: its package folder and a
``.dist-info`` folder holding its entry points on the path of the processes started.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from tests.conftest import CONFIGS, ROOT

PLUGIN = ROOT / "tests" / "plugins"


def install(site: Path, entry_points: str, name: str = "robtrack_example_plugin") -> dict:
    """A site folder with a distribution's metadata and entry points, and the environment of a
    process that sees it (and the example package) on its path."""
    info = site / f"{name}-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text(entry_points)
    path = os.pathsep.join([str(site), str(PLUGIN), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path}


def robtrack(env: dict, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "robtrack", *map(str, args)], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=900)  # fmt: skip


@pytest.mark.slow
def test_a_plugin_law_validates_runs_sweeps_and_passes_the_contracts(tmp_path):
    env = install(tmp_path / "site", "[robtrack.controllers]\n"
                  "pi_velocity = robtrack_example_plugin:CONTROLLER\n")  # fmt: skip
    scenario = tmp_path / "pi.yaml"
    tree = yaml.safe_load((CONFIGS / "case1.yaml").read_text())
    tree["controller"] = {"type": "pi_velocity", "kp": 12.0, "kv": 12.0, "ki": 2.0}
    tree["simulation"] = {"t_final": 2.0}
    tree["output"] = {"plots": False}
    scenario.write_text(yaml.safe_dump(tree))
    checked = robtrack(env, "validate", scenario, cwd=tmp_path)
    assert checked.returncode == 0 and "ok (scenario)" in checked.stdout, checked.stderr
    # its own setting is a scenario key, checked like any other
    bad = robtrack(env, "validate", scenario, "--set", "controller.ki=-1", cwd=tmp_path)
    assert bad.returncode == 2 and "controller.ki" in bad.stderr, bad.stderr
    ran = robtrack(env, "run", scenario, "--out", tmp_path / "run", cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    # its numba law, translated, ran as generated C, and the provenance names the library
    import json

    provenance = json.loads((tmp_path / "run" / "summary.json").read_text())["provenance"]
    assert provenance["kernel_backend"] == "c", provenance["kernel"]
    assert re.fullmatch(r"kernels/[0-9a-f]{32}\.so", provenance["kernel_artefact"])
    import h5py

    with h5py.File(tmp_path / "run" / "trace.h5") as f:  # its state is in the trace
        assert [s.decode() for s in f["controller_state_name"][...]] == [
            "e_integral_1",
            "e_integral_2",
        ]
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({"name": "pi", "base": str(scenario), "seeds": 2,
                                     "grid": {"controller.ki": [1.0, 3.0]}}))  # fmt: skip
    swept = robtrack(env, "compare", sweep, "--out", tmp_path / "sweep", "--workers", "1", "-q",
                     cwd=tmp_path)  # fmt: skip
    assert swept.returncode == 0 and "ok 4," in swept.stdout, swept.stderr
    # robtrack's own contract tests take the plug-in's law, with its independent statement
    contracts = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         str(ROOT / "tests" / "test_contracts.py"), "-k", "pi_velocity or registered_controller"],
        env=env, cwd=ROOT, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert contracts.returncode == 0, contracts.stdout[-3000:]
    # numba's and the C translation's, each held to the numpy statement
    assert "4 passed" in contracts.stdout, contracts.stdout[-500:]


def test_a_plugin_disturbance_kind_and_the_registration_rules(tmp_path):
    """A disturbance kind from a plug-in is a scenario's kind; a plug-in may not take a shipped
    name, and an entry that is not a spec is refused, naming it."""
    module = tmp_path / "mods" / "cosine_plugin.py"
    module.parent.mkdir()
    module.write_text(
        "import math\nfrom robtrack.signal_kinds import SMOOTH_TERM, DisturbanceKind\n"
        "COSINE = DisturbanceKind(SMOOTH_TERM, ('amplitude', 'frequency'),\n"
        "    lambda t: (0.0, t.amplitude, 0.0, t.frequency, t.phase + math.pi / 2))\n"
        "NOT_A_SPEC = 3\n"
    )
    code = (
        "import sys\nfrom robtrack.scenario import load_scenario\n"
        f"sc = load_scenario({str(CONFIGS / 'case1.yaml')!r}, ['disturbance=[{{kind: cosine, "
        "amplitude: 0.5, frequency: 3.0}]'])\n"
        "from robtrack.signal_kinds import disturbance_row\n"
        "print(disturbance_row(sc.disturbance[0])[2], 'numba' in sys.modules)\n"
    )
    env = install(tmp_path / "site", "[robtrack.disturbances]\ncosine = cosine_plugin:COSINE\n",
                  "cosine_plugin")  # fmt: skip
    env["PYTHONPATH"] = os.pathsep.join([str(module.parent), env["PYTHONPATH"]])
    ok = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                        timeout=120)  # fmt: skip
    assert ok.returncode == 0 and ok.stdout.split() == ["0.5", "False"], ok.stderr
    for entry, needle in (
        ("sine = cosine_plugin:COSINE", "taken by robtrack's own registry"),
        ("odd = cosine_plugin:NOT_A_SPEC", "is not a DisturbanceKind"),
        # a quote in a name would reach the generated dispatch source: refused, not shown
        ('co"sine = cosine_plugin:COSINE', "must be a lower-case identifier"),
    ):
        env = install(tmp_path / f"site-{entry[:3]}", f"[robtrack.disturbances]\n{entry}\n",
                      "cosine_plugin")  # fmt: skip
        env["PYTHONPATH"] = os.pathsep.join([str(module.parent), env["PYTHONPATH"]])
        bad = subprocess.run([sys.executable, "-c", "import robtrack.signal_kinds"], env=env,
                             capture_output=True, text=True, timeout=120)  # fmt: skip
        assert bad.returncode != 0 and needle in bad.stderr, bad.stderr[-500:]


def test_a_plugin_cannot_claim_a_shipped_laws_id(tmp_path):
    """A plug-in law that gives its own kind (a shipped law's) is refused; robtrack's own laws
    keep their numbers whatever is installed."""
    from robtrack.controllers import CONTROLLERS

    module = tmp_path / "mods" / "claiming_plugin.py"
    module.parent.mkdir()
    module.write_text("import dataclasses\nfrom robtrack_example_plugin import CONTROLLER\n"
                      "CLAIMS = dataclasses.replace(CONTROLLER, kind=0)\n")  # fmt: skip
    env = install(tmp_path / "site", "[robtrack.controllers]\nclaimer = claiming_plugin:CLAIMS\n",
                  "claiming_plugin")  # fmt: skip
    env["PYTHONPATH"] = os.pathsep.join([str(module.parent), env["PYTHONPATH"]])
    bad = subprocess.run([sys.executable, "-c", "import robtrack.controllers"], env=env,
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert bad.returncode != 0 and "gives its own kind" in bad.stderr, bad.stderr[-500:]
    env = install(tmp_path / "site2", "[robtrack.controllers]\n"
                  "pi_velocity = robtrack_example_plugin:CONTROLLER\n")  # fmt: skip
    code = ("from robtrack.controllers import CONTROLLERS\n"
            "print({k: s.kind for k, s in CONTROLLERS.items() if k != 'pi_velocity'})")  # fmt: skip
    ok = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                        timeout=120)  # fmt: skip
    assert ok.returncode == 0, ok.stderr[-500:]
    assert ok.stdout.strip() == str({k: s.kind for k, s in CONTROLLERS.items()
                                     if k != "pi_velocity"})  # fmt: skip


def test_installed_plugins_are_part_of_the_kernel_cache_key(tmp_path):
    code = "from robtrack.provenance import kernel_code_hash; print(kernel_code_hash())"
    plain = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           timeout=120).stdout  # fmt: skip
    env = install(tmp_path / "site", "[robtrack.controllers]\n"
                  "pi_velocity = robtrack_example_plugin:CONTROLLER\n")  # fmt: skip
    plugged = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, timeout=120).stdout  # fmt: skip
    assert plain.strip() and plugged.strip() and plain != plugged


def test_the_plugin_section_of_docs_extending_is_the_example_package():
    """The page's plug-in snippets are the example's own lines (the example is what runs)."""
    import re

    page = (ROOT / "docs" / "extending.md").read_text(encoding="utf-8")
    section = page[page.index("## From outside robtrack") : page.index("## Inside robtrack")]
    package = (PLUGIN / "robtrack_example_plugin" / "__init__.py").read_text(encoding="utf-8")
    toml = (PLUGIN / "pyproject.toml").read_text(encoding="utf-8")
    code = re.findall(r"```(?:python|toml)\n(.*?)```", section, flags=re.S)
    assert len(code) == 2
    for line in "\n".join(code).splitlines():
        text = line.split("  #")[0].rstrip()
        if text and not text.lstrip().startswith("#"):
            assert text.strip() in package or text.strip() in toml, text
