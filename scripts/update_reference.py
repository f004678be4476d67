"""Regenerate results/reference/*.json, the regression values CI compares against.

Run after a deliberate change of the numbers (and say why in the commit):
    .venv/bin/python scripts/update_reference.py
"""

from __future__ import annotations

import json
from pathlib import Path

import robtrack

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("max_abs_error_final", "rms_error", "peak_torque", "final_estimate", "switches", "steps")


def main() -> None:
    for name in ("case1", "case2"):
        scenario = robtrack.load_scenario(ROOT / "configs" / f"{name}.yaml")
        res = robtrack.simulate(scenario)
        summary = robtrack.summarize(res)
        ref = {k: summary[k] for k in KEYS}
        ref["robtrack_version"] = robtrack.__version__
        path = ROOT / "results" / "reference" / f"{name}.json"
        path.write_text(json.dumps(ref, indent=2) + "\n")
        print(f"{path.relative_to(ROOT)}: {ref}")


if __name__ == "__main__":
    main()
