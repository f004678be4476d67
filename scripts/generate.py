"""Regenerate robtrack's generated modules from their tables (see robtrack.codegen).

Each module is written as soon as its text is known, in dependency order, so that a module
being regenerated never needs one that is stale or missing.
"""

from __future__ import annotations

from robtrack.codegen import generated_modules

if __name__ == "__main__":
    for path, source in generated_modules().items():
        path.write_text(source(), encoding="utf-8")
        print(f"wrote {path}")
