"""Regenerate src/robtrack/_scratch.py from robtrack.segments.SCRATCH (run after editing it)."""

from __future__ import annotations

from pathlib import Path

from robtrack.segments import scratch_source

TARGET = Path(__file__).resolve().parents[1] / "src" / "robtrack" / "_scratch.py"

if __name__ == "__main__":
    TARGET.write_text(scratch_source(), encoding="utf-8")
    print(f"wrote {TARGET}")
