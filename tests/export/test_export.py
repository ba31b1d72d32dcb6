"""``finroll export``: the C library of a controller, built here and run by the harness.

The reference is the Python controller itself: the exported C must give its closed loop on
``paper`` within 1e-8 rad (the issue's bound: rounding of the same arithmetic in another
order, amplified by the closed loop), and replay its commands in the C driver.
"""

from __future__ import annotations

import io
import tarfile
from pathlib import Path

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.controllers.mpc.jit import find_compiler
from finroll.controllers.registry import make_controller
from finroll.errors import FinrollError
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on PATH")


def _sources_or_skip() -> None:
    from finroll.export.daqp_sources import daqp_sources

    try:
        daqp_sources()
    except FinrollError as exc:  # offline and not cached: the export cannot be tested here
        pytest.skip(f"DAQP's C sources are not obtainable here: {exc}")


@pytest.fixture(scope="module")
def exported_mpc_qp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from finroll.export.build import build_export
    from finroll.export.writer import export_controller

    _sources_or_skip()
    out = tmp_path_factory.mktemp("export") / "mpc-qp"
    export_controller("mpc-qp", "paper", out)
    build_export(out)
    return out


def test_exported_mpc_qp_closed_loop_equals_the_python_one(exported_mpc_qp: Path) -> None:
    sc = load_scenario("paper")
    problem = sc.control_problem()
    options = {"weights": "paper"}  # the paper scenario's weights, as the export took them
    python = simulate(make_controller("mpc-qp", problem, **options), sc)
    c = simulate(make_controller(f"exported:{exported_mpc_qp}", problem), sc)
    assert python.n_steps == c.n_steps == sc.n_steps
    assert np.abs(python.x - c.x).max() <= 1e-8  # [rad, rad/s]; measured 2e-16
    assert set(c.status) == {"ok"}


def test_the_c_driver_replays_the_python_commands(
    exported_mpc_qp: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from finroll.export.build import run_driver

    monkeypatch.chdir(exported_mpc_qp.parent)  # a relative folder, as `--out DIR` gives it
    timing = run_driver(Path(exported_mpc_qp.name), repeats=1)
    assert timing.steps == 400 and timing.fallbacks == 0
    assert timing.max_abs_du <= 1e-10  # [rad]; measured 6e-17
    assert 0.0 < timing.median <= timing.p99 <= timing.max


def test_an_export_refuses_another_ship_and_an_unbuilt_folder(
    exported_mpc_qp: Path, tmp_path: Path
) -> None:
    other = load_scenario("ss6").control_problem()  # the paper-consistent ship
    with pytest.raises(FinrollError, match="exported for the ship and sample time"):
        make_controller(f"exported:{exported_mpc_qp}", other)
    unbuilt = tmp_path / "unbuilt"
    unbuilt.mkdir()
    for f in exported_mpc_qp.iterdir():
        if f.is_file():
            (unbuilt / f.name).write_bytes(f.read_bytes())
    with pytest.raises(FinrollError, match="not built"):
        make_controller(f"exported:{unbuilt}", load_scenario("paper").control_problem())


def test_export_usage_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = str(tmp_path / "x")
    assert main(["export", "--controller", "lqr", "--scenario", "paper", "--out", out]) == 2
    assert main(["export", "--controller", "mpc-qp", "--scenario", "nope", "--out", out]) == 2
    bad = tmp_path / "bad.tar.gz"
    with tarfile.open(bad, "w:gz") as tar:
        info = tarfile.TarInfo("daqp-0/README")
        info.size = 2
        tar.addfile(info, io.BytesIO(b"hi"))
    args = ["export", "--controller", "mpc-qp", "--scenario", "paper", "--out", out]
    assert main([*args, "--daqp-sdist", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "no src/api.c" in err[-1]
    with pytest.raises(FinrollError, match="solver = daqp only"):
        from finroll.export.writer import export_controller

        export_controller("mpc-qp", "paper", out, {"solver": "osqp"})


@pytest.fixture(scope="module")
def exported_rti(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from finroll.export.build import build_export
    from finroll.export.writer import export_controller

    _sources_or_skip()
    out = tmp_path_factory.mktemp("export") / "nmpc-rti"
    export_controller("nmpc-rti", "paper", out)
    build_export(out)
    return out


def test_exported_rti_closed_loop_equals_the_python_one(exported_rti: Path) -> None:
    """nmpc-rti is exported with solver = daqp: its Python twin runs the same compiled
    condensing function and the same DAQP, so the closed loops agree to rounding."""
    from finroll.export.build import run_driver

    sc = load_scenario("paper")
    problem = sc.control_problem()
    python = simulate(make_controller("nmpc-rti", problem, weights="paper", solver="daqp"), sc)
    c = simulate(make_controller(f"exported:{exported_rti}", problem), sc)
    assert python.n_steps == c.n_steps == sc.n_steps
    assert np.abs(python.x - c.x).max() <= 1e-8  # [rad, rad/s]
    timing = run_driver(exported_rti, repeats=1)
    assert timing.max_abs_du <= 1e-10 and timing.fallbacks == 0  # measured 2.2e-16 rad
