"""Building an exported controller with the machine's C compiler, and its C driver's timing.

:func:`build_export` runs the same compilations as the folder's ``Makefile`` (so ``make`` is
not needed): the controller's sources with :data:`CFLAGS_CTRL` (no floating-point
contraction: the CasADi-generated code rounds as the Python controller's compiled functions
do), DAQP's with :data:`CFLAGS_DAQP` (the flags of daqp's own Python extension), then a static
and a shared library and the driver ``finroll_bench``. :func:`run_driver` replays
``replay.csv`` through the C library and parses the driver's line.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from finroll.controllers.mpc.jit import find_compiler
from finroll.errors import FinrollError

__all__ = [
    "CFLAGS_CTRL",
    "CFLAGS_DAQP",
    "DriverTiming",
    "build_export",
    "python_replay",
    "run_driver",
]

#: Flags of the controller's own sources and the CasADi-generated model.
CFLAGS_CTRL = ("-O2", "-ffp-contract=off", "-fPIC", "-std=c99")
#: Flags of DAQP's sources: those its Python extension is built with (``-DPROFILING`` makes
#: DAQP time its solves).
CFLAGS_DAQP = (
    "-O3",
    "-DPROFILING",
    "-fassociative-math",
    "-fno-signed-zeros",
    "-fno-trapping-math",
    "-fPIC",
)
_TIMEOUT_S = 600.0


def _run(cmd: list[str], cwd: Path) -> None:
    try:
        done = subprocess.run(
            cmd, cwd=cwd, capture_output=True, text=True, timeout=_TIMEOUT_S, check=False
        )
    except (OSError, subprocess.SubprocessError) as exc:
        raise FinrollError(f"building {cwd}: {cmd[0]} could not run ({exc})") from None
    if done.returncode != 0:
        lines = [ln for ln in done.stderr.splitlines() if "error" in ln] or done.stderr.splitlines()
        raise FinrollError(f"building {cwd}: {' '.join(cmd[:2])}... failed: {lines[-1:]}")


def ctrl_sources(folder: Path) -> list[str]:
    """The controller's own C files in an exported folder (without DAQP and the driver)."""
    return sorted(p.name for p in folder.glob("finroll_*.c") if p.name != "finroll_bench.c")


def build_export(folder: str | Path, compiler: str | None = None) -> Path:
    """Compile an exported folder into ``folder/build``; the shared library's path.

    Raises
    ------
    FinrollError
        No C compiler, or a compilation failed (one line).
    """
    folder = Path(folder)
    cc = compiler or find_compiler()
    if cc is None:
        raise FinrollError("no C compiler on PATH (gcc, cc or clang) to build the export")
    build = folder / "build"
    build.mkdir(exist_ok=True)
    inc = ["-I.", "-Idaqp/include"]
    objects = []
    for src in ctrl_sources(folder):
        obj = f"build/{src[:-2]}.o"
        _run([cc, *CFLAGS_CTRL, *inc, "-c", src, "-o", obj], folder)
        objects.append(obj)
    for path in sorted((folder / "daqp" / "src").glob("*.c")):
        obj = f"build/daqp_{path.stem}.o"
        _run([cc, *CFLAGS_DAQP, *inc, "-c", f"daqp/src/{path.name}", "-o", obj], folder)
        objects.append(obj)
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    shared = f"build/libfinroll_ctrl{suffix}"
    _run([cc, "-shared", *objects, "-o", shared, "-lm"], folder)
    _run(["ar", "rcs", "build/libfinroll_ctrl.a", *objects], folder)
    driver = [cc, *CFLAGS_CTRL, *inc, "finroll_bench.c", "build/libfinroll_ctrl.a"]
    _run([*driver, "-o", "build/finroll_bench", "-lm"], folder)
    return folder / shared


@dataclass(frozen=True)
class DriverTiming:
    """The C driver's replay of ``replay.csv``: per-step times [s] and the command gap."""

    steps: int
    median: float
    p99: float
    max: float
    max_abs_du: float  # [rad] against the Python controller's commands
    fallbacks: int


def run_driver(folder: str | Path, repeats: int = 5) -> DriverTiming:
    """Run ``build/finroll_bench replay.csv REPEATS`` in an exported, built folder."""
    folder = Path(folder)
    exe = folder.resolve() / "build" / "finroll_bench"  # absolute: it runs inside ``folder``
    if not exe.is_file():
        raise FinrollError(f"{folder}: not built (make -C {folder}, or finroll export --build)")
    try:
        done = subprocess.run(
            [str(exe), "replay.csv", str(repeats)],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.SubprocessError) as exc:
        raise FinrollError(f"{exe}: could not run ({exc})") from None
    words = done.stdout.split()
    if done.returncode != 0 or len(words) < 12:
        raise FinrollError(f"{exe}: failed ({done.stderr.strip() or done.stdout.strip()})")
    v = dict(zip(words[0::2], words[1::2], strict=False))
    return DriverTiming(
        int(v["steps"]),
        1e-6 * float(v["median_us"]),
        1e-6 * float(v["p99_us"]),
        1e-6 * float(v["max_us"]),
        float(v["max_abs_du_rad"]),
        int(v["fallbacks"]),
    )


def python_replay(folder: str | Path, repeats: int = 5) -> tuple[float, float]:
    """The Python controller an export was made from, timed on its ``replay.csv``.

    The same states and last commands the C driver replays, through ``step`` of the
    controller built from ``finroll_export.json`` (controller, options, scenario): returns
    its median step time [s] and its largest difference from the recorded commands [rad].
    """
    import csv
    import json
    import time

    import numpy as np

    from finroll.controllers.base import ControllerBase
    from finroll.controllers.registry import make_controller
    from finroll.scenario import load_scenario

    folder = Path(folder)
    meta = json.loads((folder / "finroll_export.json").read_text(encoding="utf-8"))
    with open(folder / "replay.csv", encoding="utf-8", newline="") as f:
        rows = np.array([[float(v) for v in r] for r in list(csv.reader(f))[1:]])
    problem = load_scenario(meta["scenario"]).control_problem()
    ctrl = make_controller(meta["controller"], problem, **meta["options"])
    assert isinstance(ctrl, ControllerBase)
    times, worst = [], 0.0
    for r in range(repeats):
        ctrl.reset(rows[0, 1:4], rows[0, 0])
        for row in rows:
            ctrl.u_prev = float(row[4])
            start = time.perf_counter()
            u = ctrl.step(row[1:4], float(row[0])).u
            times.append(time.perf_counter() - start)
            if r == 0:
                worst = max(worst, abs(u - float(row[5])))
    return float(np.median(times)), worst
