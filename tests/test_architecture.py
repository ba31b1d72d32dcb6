"""Checks that keep the house as docs/architecture.md describes it.

* no source file over 400 lines (a module with one job fits);
"""

from __future__ import annotations

from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "finroll"
#: The largest module, in lines (docs/architecture.md, "Checks that keep it so").
MAX_LINES = 400


def _modules() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def test_the_source_tree_is_found() -> None:
    assert len(_modules()) > 100  # the check below cannot pass on an empty glob


def test_no_source_file_is_over_400_lines() -> None:
    too_long = {
        str(p.relative_to(SRC)): n
        for p in _modules()
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not too_long, f"over {MAX_LINES} lines (split the module): {too_long}"
