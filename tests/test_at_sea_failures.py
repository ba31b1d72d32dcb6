"""``finroll at-sea`` with a controller that fails: its runs are recorded as failed, carry
no numbers, and do not poison the others; the report and its JSON say so (issue 11)."""

from __future__ import annotations

import json

import pytest

from finroll.cli.main import main
from finroll.controllers.base import StepResult
from finroll.controllers.registry import REGISTRY, ControllerSpec


class Exploding:
    """Fins at zero for 5 s, then an exception."""

    name = "exploding"

    def __init__(self, problem, **options):
        self.Ts = problem.Ts

    def reset(self, x0, t0=0.0):
        pass

    def step(self, x, t):
        if t >= 5.0:
            raise RuntimeError("actuator model exploded")
        return StepResult(0.0)


def test_at_sea_records_a_failing_controller_and_keeps_the_others(tmp_path, monkeypatch):
    spec = ControllerSpec("exploding", f"{__name__}:Exploding", "raises after 5 s")
    monkeypatch.setitem(REGISTRY, "exploding", spec)
    out = tmp_path / "sea"
    args = [
        "at-sea",
        "--out",
        str(out),
        "--controllers",
        "passive,exploding",
        "--studies",
        "at-sea",
        "--seeds",
        "2",
        "--duration",
        "60",
        "--workers",
        "0",
        "--no-progress",
    ]
    assert main(args) == 1  # runs that did not end ok make the command fail

    def no_constants(name):
        raise AssertionError(f"{name} in studies.json is not JSON")

    tables = json.loads((out / "studies.json").read_text(), parse_constant=no_constants)
    entries = {(e["sea_state"], e["controller"]): e for e in tables["at-sea"]}
    assert len(entries) == 8  # 4 sea states x 2 controllers
    for (_, name), e in entries.items():
        if name == "exploding":
            assert (e["runs"], e["failed"]) == (2, 2)
            assert e["rms_roll_ss_deg_mean"] is None and e["roll_reduction_pct_mean"] is None
            assert e["nordforsk_pass"] is False  # no number: no pass
        else:  # the passive runs of the same tasks are whole
            assert (e["runs"], e["failed"]) == (2, 0) and e["rms_roll_ss_deg_mean"] > 0
            assert e["roll_reduction_pct_mean"] == 0.0
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if "| exploding |" in line]
    assert len(rows) == 4 and all(line.rstrip().endswith("| fail | 2 |") for line in rows)
    # the campaign folder stayed through the report swap, and a rerun resumes it
    assert (out / "at-sea" / "runs").is_dir()
    assert main(args) == 1
    assert json.loads((out / "studies.json").read_text(), parse_constant=no_constants) == tables


def test_at_sea_refuses_a_report_folder_it_could_not_replace_before_running(
    tmp_path, monkeypatch, capsys
):
    """The report replaces OUT as a whole, so OUT must be its own: checked before any run."""
    import finroll.studies.at_sea as studies

    monkeypatch.setattr(studies, "run_campaign", lambda *a, **k: pytest.fail("ran"))
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("keep")
    args = ["at-sea", "--controllers", "passive", "--workers", "0", "--no-progress"]
    assert main([*args, "--out", str(mine)]) == 2
    assert "thesis.tex, not part of a finroll report" in capsys.readouterr().err
    monkeypatch.chdir(mine)
    assert main([*args, "--out", "."]) == 2
    assert "is the current folder" in capsys.readouterr().err
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]


# Issue 19, item 3 (at-sea): the run cap is checked before the cost probe, naming at-sea's flags
@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--seeds", "100000000"], "--seeds: the at-sea study has 400,000,000 runs (4 sea states"),
        (["--workers", "-1"], "--workers: must be >= 0"),
        (["--seeds", "0"], "--seeds: must be"),
        (["--samples", "-3", "--studies", "robustness"], "--samples: must be"),
    ],
)
def test_at_sea_refuses_before_it_simulates_anything(tmp_path, capsys, monkeypatch, argv, needle):
    import finroll.studies.cost

    def probed(*args, **kwargs):
        raise AssertionError("the cost probe simulated before the arguments were checked")

    monkeypatch.setattr(finroll.studies.cost, "probe_cost", probed)
    out = tmp_path / "o"
    code = main(["at-sea", "--controllers", "pid", "--out", str(out), "--no-progress", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err
    assert "--max-runs" not in err[0] and not out.exists()
