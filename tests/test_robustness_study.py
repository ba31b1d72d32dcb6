"""The "what does robustness cost" table: its statistics, readings, targets and the tool."""

from __future__ import annotations

import json

import pytest

from finroll.cli.main import main
from finroll.studies import robustness as rb


def _row(u: int, rr: float, fin: float, ae: float, status: str = "ok") -> dict:
    return {
        "uncertainty": u,
        "status": status,
        "roll_reduction_pct": rr,
        "rms_fin_deg": fin,
        "max_alpha_e_deg": ae,
        "time_at_angle_limit_pct": 10.0 * u,
        "step_wall_ms_p50": 1.0 + u,
    }


def test_point_statistics_over_the_plants() -> None:
    rows = [_row(0, 20.0, 8.0, 30.0), _row(1, 12.0, 9.0, 36.5), _row(2, 16.0, 7.0, 37.0)]
    s = rb.point_stats(rows, stall_deg=35.5)
    assert s["nominal_rms_fin_deg"] == 8.0 and s["nominal_roll_reduction_pct"] == 20.0
    assert s["worst_roll_reduction_pct"] == 12.0 and s["mean_roll_reduction_pct"] == 16.0
    assert s["stall_violations"] == 2 and s["stall_worst_excess_deg"] == pytest.approx(1.5)
    assert s["time_at_fin_limit_pct"] == pytest.approx(10.0) and s["step_ms_p50"] == 2.0
    failed = rb.point_stats([_row(0, 20.0, 8.0, 30.0), _row(1, 0, 0, 0, "capsized")], 35.5)
    assert failed["failed"] == 1 and failed["worst_roll_reduction_pct"] == 20.0


def test_the_knob_of_equal_fin_is_interpolated_in_its_logarithm() -> None:
    pts = [(100.0, 4.0), (10.0, 8.0), (1.0, 12.0)]  # rising effort: rho falling
    assert rb.knob_at_fin(pts, 10.0) == pytest.approx(10.0**0.5)  # halfway in log rho
    assert rb.knob_at_fin(pts, 8.0) == pytest.approx(10.0)
    assert rb.knob_at_fin(pts, 14.0) is None  # no extrapolation
    assert rb.knob_at_fin([(1.0, float("nan")), (0.1, 9.0), (0.01, 11.0)], 10.0) == pytest.approx(
        10.0**-1.5
    )


def _reading(worst: float, violations: int = 0) -> dict:
    return {
        "value": 1.0,
        "failed": 0,
        "worst_roll_reduction_pct": worst,
        "stall_violations": violations,
    }


def test_the_targets_compare_with_mpc_qp_at_equal_fin() -> None:
    def entry(worst: float, violations: int = 0) -> dict:
        return {"equal_fin": _reading(worst), "best": _reading(worst + 1.0, violations)}

    table = {"mpc-qp": entry(20.0), "mpc-tube": entry(18.5), "rmpc-sat": entry(17.0, 2)}
    got = {t["target"]: t for t in rb.targets(table)}
    tube = got["mpc-tube: worst case at equal RMS fin >= 0.9 x mpc-qp's"]
    assert tube["passed"] and tube["value"] == pytest.approx(0.925)
    assert not got["rmpc-sat: worst case at equal RMS fin >= 0.9 x mpc-qp's"]["passed"]
    assert not got["rmpc-sat: no stall violation on any plant (both readings)"]["passed"]
    assert got["mpc-tube: no stall violation on any plant (both readings)"]["passed"]
    assert "mpc-multistage" not in " ".join(got)  # absent controllers are not judged


def test_the_tool_runs_a_small_study_and_writes_strict_json(tmp_path, capsys) -> None:
    out = tmp_path / "rb"
    args = ["--out", str(out), "--controllers", "pid,mpc-qp", "--points", "3", "--samples", "2"]
    code = main(["robustness", *args, "--duration", "40", "--workers", "0", "--no-progress"])
    assert code == 0
    data = json.loads((out / "robustness.json").read_text())
    assert set(data["controllers"]) == {"pid", "mpc-qp"}
    for entry in data["controllers"].values():
        best = entry["best"]
        assert best["plants"] == 2 and best["failed"] == 0
        eq = entry["equal_fin"]
        if eq is not None:  # an interpolated knob value inside the grid, on every plant
            assert eq["plants"] == 2 and best["value"] != eq["value"]
    grid = rb.knob_for("mpc-qp").grid(True, 3)
    assert min(grid) < data["controllers"]["mpc-qp"]["equal_fin"]["value"] < max(grid)
    text = capsys.readouterr().out
    assert "At equal nominal RMS fin angle, 10 deg" in text
    assert (out / "robustness.md").read_text() == text
    # resumable: a second call reuses every stored run
    assert main(["robustness", *args, "--duration", "40", "--workers", "0", "--no-progress"]) == 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--points", "1"], "--points"),
        (["--duration", "nan"], "--duration"),
        (["--controllers", "passive"], "no effort knob"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, message) -> None:
    code = main(["robustness", "--out", str(tmp_path / "x"), "--no-progress", *argv])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
