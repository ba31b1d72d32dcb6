"""Write ``constraints.txt``: the exact versions of every package the tests last passed with.

Run it in the virtual environment where the README's test command has just passed::

    python tools/freeze_constraints.py

and commit the file. A user reproduces that environment with
``python -m pip install -c constraints.txt -e ".[dev,docs,gym,peers,data,interactive]"``;
without ``-c`` pip takes the newest releases that ``pyproject.toml`` allows, which the suite
must pass too.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parent.parent / "constraints.txt"


def main() -> None:
    """Freeze the running interpreter's packages (finroll itself excluded) into ``OUT``."""
    frozen = subprocess.run(
        [sys.executable, "-m", "pip", "freeze", "--exclude-editable"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    pins = [line for line in frozen.splitlines() if line and not line.startswith("finroll")]
    header = [
        "# The versions the test suite last passed with (all extras), for pip's -c option:",
        '#   python -m pip install -c constraints.txt -e ".[dev,docs,gym,peers,data,interactive]"',
        "# Written by `python tools/freeze_constraints.py` on Python "
        f"{platform.python_version()} ({platform.system()} {platform.machine()}).",
    ]
    OUT.write_text("\n".join(header + pins) + "\n", encoding="utf-8")
    print(f"wrote {OUT.name}: {len(pins)} pinned packages")


if __name__ == "__main__":
    main()
