"""``finroll export``: a controller as a self-contained C library.

The folder holds the C API (``finroll_ctrl.h``), the controller (``finroll_ctrl.c``, from a
template, with its fixed data in ``finroll_data.h`` and, for ``nmpc-rti``, the CasADi-generated
model functions in ``finroll_model.c``), DAQP's C sources (``daqp/``, MIT, from the sdist of
the installed daqp: :mod:`.daqp_sources`), a C driver (``finroll_bench.c``) with the states of
the Python controller's closed loop on the scenario (``replay.csv``) to replay them, a
``Makefile`` and a ``CMakeLists.txt``, and ``finroll_export.json`` (what was exported, for
``--controller exported:DIR``). Build with ``make -C DIR`` (or :func:`.build.build_export`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import jinja2
import numpy as np

from finroll import __version__
from finroll.controllers.base import ControlProblem
from finroll.controllers.exported import META, problem_key
from finroll.errors import FinrollError
from finroll.export.build import CFLAGS_CTRL, CFLAGS_DAQP
from finroll.export.c_text import c_array, c_double
from finroll.export.daqp_sources import daqp_sources, daqp_version
from finroll.folders import write_folder
from finroll.scenario import Scenario, load_scenario
from finroll.simulation.harness import simulate

__all__ = ["EXPORTABLE", "export_controller"]

#: The controllers ``finroll export`` writes as C.
EXPORTABLE = ("mpc-qp", "nmpc-rti")
_TEMPLATES = Path(__file__).parent / "templates"


def _mpc_qp(problem: ControlProblem, options: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """The Python ``mpc-qp`` and the template values of its constant condensed QP."""
    from finroll.controllers.mpc.linear import LinearMPC

    if options.get("solver", "daqp") != "daqp":
        raise FinrollError("finroll export: mpc-qp is exported with solver = daqp only")
    ctrl = LinearMPC(problem, **options)
    cq, mpc = ctrl.condensed, ctrl.mpc
    assert cq is not None
    iu = mpc.iu - mpc.n_x
    data = [
        c_array("H0", cq.H),
        c_array("A0", cq.C),
        c_array("F0", cq.f0),
        c_array("FX", cq.F_x),
        c_array("FD", cq.F_d),
        c_array("GX", cq.G_x),
        c_array("GD", cq.G_d),
        c_array("LO0", cq.lo),
        c_array("HI0", cq.hi),
        c_array("LV", cq.lv),
        c_array("UV", cq.uv),
        c_array("D_U", cq.d_v[iu]),
    ]
    consts = {
        "SAT": mpc.limits.alpha_sat,
        "DU": mpc.du,
        "DU_S": float(cq._du_s),
    }
    return ctrl, {"data": data, "consts": consts, "warm": mpc.warm_start}


def _replay(controller: Any, sc: Scenario, preview: bool) -> str:
    """The Python controller's own closed loop as CSV: t, x, u_prev, u (and d with a preview)."""
    run = simulate(controller, sc)
    if run.error is not None or run.n_steps == 0:
        raise FinrollError(f"finroll export: the Python closed loop failed: {run.error}")
    x, t, u = run.x_measured, run.t[:-1], run.u
    controller.reset(x[0], t[0])
    u_prev = np.concatenate([[controller.u_prev], u[:-1]])
    N = controller.mpc.N
    head = ["t", "phi", "p", "alpha_m", "u_prev", "u"]
    head += [f"d{k}" for k in range(N)] if preview else []
    rows = [",".join(head)]
    for k in range(run.n_steps):
        vals = [t[k], *x[k], u_prev[k], u[k]]
        if preview:
            vals += list(controller.mpc.wave_moment(float(t[k])))
        rows.append(",".join(repr(float(v)) for v in vals))
    return "\n".join(rows) + "\n"


def export_controller(
    controller: str,
    scenario: str | Scenario,
    out: str | Path,
    options: dict[str, Any] | None = None,
    *,
    daqp_sdist: str | Path | None = None,
) -> dict[str, Any]:
    """Write the C library of ``controller`` on ``scenario``'s problem into ``out``.

    Parameters
    ----------
    controller : {"mpc-qp", "nmpc-rti"}
    scenario : str or Scenario
        Gives the ship, the sample time and the closed loop that ``replay.csv`` records.
    out : path
        The folder (made, or an earlier export replaced whole).
    options : dict, optional
        The controller's options (as for the Python controller).
    daqp_sdist : path, optional
        A daqp sdist to take DAQP's C sources from (default: the cache, or pip).

    Returns
    -------
    dict
        The metadata written to ``finroll_export.json``.
    """
    if controller not in EXPORTABLE:
        raise FinrollError(f"finroll export: --controller must be one of {', '.join(EXPORTABLE)}")
    sc = load_scenario(scenario)
    options = dict(options or {})  # the scenario's weight set comes with its problem
    problem = sc.control_problem()
    sources = daqp_sources(daqp_sdist)  # first: it may need the network, and fail in one line
    if controller == "mpc-qp":
        ctrl, values = _mpc_qp(problem, options)
        extra: dict[str, bytes] = {}
    else:
        from finroll.export.rti import rti_export

        ctrl, values, extra = rti_export(problem, options)
    mpc = ctrl.mpc
    preview = mpc.preview is not None
    if mpc.wave_source is not None:
        raise FinrollError("finroll export: wave_estimate is not exported (use preview)")
    meta = {
        "controller": controller,
        "options": {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in options.items()},
        "scenario": sc.name,
        "problem": problem_key(problem),
        "Ts": problem.Ts,
        "N": mpc.N,
        "preview": preview,
        "finroll": __version__,
        "daqp": daqp_version(),
        "library": "build/libfinroll_ctrl.so",
    }
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(_TEMPLATES),
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,  # C source, not HTML
    )
    opts = ", ".join(f"{k}={v}" for k, v in meta["options"].items())
    common = {
        "controller": controller,
        "version": __version__,
        "scenario": sc.name,
        "N": mpc.N,
        "Ts": problem.Ts,
        "Ts_c": c_double(problem.Ts),
        "preview": preview,
        "kind": controller,
        "options_text": f" ({opts})" if opts else "",
        "cflags_ctrl": " ".join(CFLAGS_CTRL),
        "cflags_daqp": " ".join(CFLAGS_DAQP),
        "ctrl_sources": " ".join(["finroll_ctrl.c", *(n for n in extra if n.endswith(".c"))]),
        **values,
    }
    consts = "".join(f"#define {k} ({c_double(v)})\n" for k, v in values["consts"].items())
    consts += "".join(f"#define {k} {v}\n" for k, v in values.get("ints", {}).items())
    data_h = (
        "/* finroll_data.h: the fixed data of the exported controller (generated). */\n"
        "#ifndef FINROLL_DATA_H\n#define FINROLL_DATA_H\n"
        f"{consts}#define WARM_START {1 if values['warm'] else 0}\n\n"
        + "\n".join(values["data"])
        + "#endif\n"
    )
    files = {
        "finroll_ctrl.h": env.get_template("finroll_ctrl.h.j2").render(**common).encode(),
        "finroll_ctrl.c": env.get_template("finroll_ctrl.c.j2").render(**common).encode(),
        "finroll_data.h": data_h.encode(),
        **extra,
        "finroll_bench.c": (_TEMPLATES / "finroll_bench.c").read_bytes(),
        "Makefile": env.get_template("Makefile.j2").render(**common).encode(),
        "CMakeLists.txt": env.get_template("CMakeLists.txt.j2").render(**common).encode(),
        "replay.csv": _replay(ctrl, sc, preview).encode(),
        META: (json.dumps(meta, indent=1) + "\n").encode(),
    }
    out = Path(out)
    write_folder(out, files, keep=("daqp", "build"))
    shutil.rmtree(out / "build", ignore_errors=True)  # built from the earlier sources: stale
    target = out / "daqp"
    shutil.rmtree(target, ignore_errors=True)
    for part in ("src", "include"):
        shutil.copytree(sources / part, target / part)
    shutil.copy2(sources / "LICENSE", target / "LICENSE")
    return meta
