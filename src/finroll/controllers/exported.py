"""``exported:DIR``: a controller exported by ``finroll export``, run from its C library.

The folder's shared library (``build/libfinroll_ctrl.so``, built with ``make -C DIR`` or
``finroll export --build``) is loaded with ctypes; each step hands it the measured state, the
last applied command and (when the export has a preview) the wave moment over the horizon,
and returns its command. The controller refuses a problem other than the one it was exported
for (another ship or sample time), named by ``finroll_export.json``.
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from finroll.cache import content_key
from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.errors import FinrollError

__all__ = ["EXPORTED_PREFIX", "META", "ExportedController", "FinrollInfo", "problem_key"]

#: The controller name prefix of an exported folder: ``exported:DIR``.
EXPORTED_PREFIX = "exported:"
#: The metadata file of an exported folder.
META = "finroll_export.json"


def problem_key(problem: ControlProblem) -> str:
    """What an exported controller was made for: the ship and the sample time (16 hex)."""
    fields = dataclasses.asdict(problem.params)
    return content_key([json.dumps(fields, sort_keys=True, default=repr), repr(problem.Ts)])[:16]


_STATUS = {0: Status.OK, -1: Status.INFEASIBLE, -2: Status.FAILED}


class FinrollInfo(ctypes.Structure):
    """``finroll_info`` of ``finroll_ctrl.h``."""

    _fields_ = [
        ("status", ctypes.c_int),
        ("qp_flag", ctypes.c_int),
        ("iterations", ctypes.c_int),
        ("fallback", ctypes.c_int),
        ("solve_time", ctypes.c_double),
    ]


def _library(folder: Path, meta: dict[str, Any]) -> ctypes.CDLL:
    path = folder / str(meta.get("library", "build/libfinroll_ctrl.so"))
    if not path.is_file():
        raise FinrollError(
            f"exported:{folder}: not built (make -C {folder}, or finroll export ... --build)"
        )
    try:
        lib = ctypes.CDLL(str(path.resolve()))
    except OSError as exc:
        raise FinrollError(f"exported:{folder}: cannot load {path.name} ({exc})") from None
    dbl_p = ctypes.POINTER(ctypes.c_double)
    lib.finroll_new.restype = ctypes.c_void_p
    lib.finroll_free.argtypes = [ctypes.c_void_p]
    lib.finroll_reset.argtypes = [ctypes.c_void_p, dbl_p]
    lib.finroll_step.argtypes = [
        ctypes.c_void_p,
        dbl_p,
        ctypes.c_double,
        dbl_p,
        dbl_p,
        ctypes.POINTER(FinrollInfo),
    ]
    lib.finroll_step.restype = ctypes.c_int
    return lib


class ExportedController(ControllerBase):
    """The C library of an exported controller, as a finroll controller.

    Parameters
    ----------
    problem : ControlProblem
        Must be the problem the folder was exported for (same ship and sample time).
    folder : path
        The exported folder, built.

    Attributes
    ----------
    meta : dict
        ``finroll_export.json``: controller, options, scenario, horizon, preview.
    """

    name = "exported"

    def __init__(self, problem: ControlProblem, folder: str | Path) -> None:
        super().__init__(problem)
        self.folder = Path(folder)
        try:
            self.meta = json.loads((self.folder / META).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise FinrollError(f"exported:{folder}: no readable {META} ({exc})") from None
        if self.meta.get("problem") != problem_key(problem):
            raise FinrollError(
                f"exported:{folder}: exported for the ship and sample time of scenario "
                f"{self.meta.get('scenario')!r}, not for this problem's"
            )
        self.name = f"{EXPORTED_PREFIX}{self.folder}"
        self._lib = lib = _library(self.folder, self.meta)
        self._c = lib.finroll_new()
        if not self._c:
            raise FinrollError(f"exported:{folder}: finroll_new could not set up the QP")
        self.N = int(self.meta["N"])
        self._preview = problem.preview if self.meta.get("preview") else None
        if self.meta.get("preview") and self._preview is None:
            raise FinrollError(f"exported:{folder}: exported with a preview; this problem has none")
        self._x = np.zeros(3)
        self._d = np.zeros(max(self.N, 1))
        self._u = ctypes.c_double()
        self._info = FinrollInfo()
        dbl_p = ctypes.POINTER(ctypes.c_double)
        self._x_p = self._x.ctypes.data_as(dbl_p)
        self._d_p = self._d.ctypes.data_as(dbl_p)

    def __del__(self) -> None:
        lib, c = getattr(self, "_lib", None), getattr(self, "_c", None)
        if lib is not None and c:
            lib.finroll_free(c)
            self._c = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """The C controller's reset (no warm start, no plan)."""
        super().reset(x0, t0)
        self._x[:] = np.asarray(x0, dtype=float).reshape(3)
        self._lib.finroll_reset(self._c, self._x_p)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        self._x[:] = x
        if self._preview is not None:
            d = np.asarray(self._preview(t, self.N), dtype=float).reshape(-1)
            if d.shape != (self.N,) or not np.all(np.isfinite(d)):
                return self.hold(f"preview(t, {self.N}) gave {d.shape} or non-finite values")
            self._d[:] = d
        lib, info = self._lib, self._info
        lib.finroll_step(
            self._c, self._x_p, self.u_prev, self._d_p, ctypes.byref(self._u), ctypes.byref(info)
        )
        u = float(self._u.value)
        status = _STATUS.get(int(info.status), Status.FAILED)
        meta = {"qp_status": str(info.qp_flag), "fallback": bool(info.fallback)}
        if not math.isfinite(u):
            return self.hold("the exported controller returned a non-finite command")
        time, iterations = float(info.solve_time), int(info.iterations)
        return StepResult(u, status, solver_time=time, iterations=iterations, info=meta)
