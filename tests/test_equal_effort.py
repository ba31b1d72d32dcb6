"""Equal-effort tables: a tune JSON read and checked, fronts read off at the same RMS fin."""

from __future__ import annotations

import json
import re

import pytest

from finroll.cli.main import main
from finroll.errors import FinrollError
from finroll.report.document import Document
from finroll.report.equal_effort import add_equal_effort_section, equal_effort_rows, load_fronts


def _point(fin: float, rr: float) -> dict:
    return {
        "params": {"rho": 1.0},
        "roll_reduction_pct": rr,
        "rms_fin_deg": fin,
        "rms_fin_rate_deg_s": 1.0,
        "time_at_angle_limit_pct": 0.0,
        "stall_fraction": 0.0,
    }


DATA = {
    "scenario": "paper",
    "authority_bound_pct": 20.0,
    "controllers": {
        "a": {"front": [_point(2, 4), _point(8, 16), _point(12, 18)], "best": _point(12, 18)},
        "b": {"front": [_point(6, 3), _point(7, 5)], "best": _point(7, 5)},
    },
}


def test_rows_interpolate_at_5_and_10_deg_and_share_the_bound():
    rows = equal_effort_rows(json.loads(json.dumps(DATA)))
    a, b = rows
    assert a[0] == "a" and a[1] == pytest.approx(10.0) and a[2] == pytest.approx(17.0)
    assert a[3:] == [18, 12, pytest.approx(90.0)]  # best 18 % of a 20 % bound
    assert b[1] is None and b[2] is None  # its front starts at 6 deg, ends at 7: no number
    assert b[5] == pytest.approx(25.0)


def test_section_and_no_share_without_a_bound():
    doc = Document("t")
    add_equal_effort_section(doc, {**DATA, "authority_bound_pct": None}, "x.json")
    text = doc.to_markdown()
    assert "## Equal fin effort" in text and "regular wave only" in text
    assert equal_effort_rows({**DATA, "authority_bound_pct": None})[0][5] is None


def test_load_fronts_checks_the_layout(tmp_path):
    good = tmp_path / "good.json"
    good.write_text(json.dumps(DATA))
    assert load_fronts(good)["controllers"]["a"]["front"][1]["rms_fin_deg"] == 8
    for text, needle in [
        ("{", "not valid JSON"),
        ("{}", "expected a finroll tune JSON"),
        (json.dumps({**DATA, "controllers": {"a": {"front": 3}}}), "controllers.a.front"),
        (
            json.dumps({**DATA, "controllers": {"a": {"front": [{"params": {}}]}}}),
            "front[0]: missing",
        ),
    ]:
        bad = tmp_path / "bad.json"
        bad.write_text(text)
        with pytest.raises(FinrollError, match=re.escape(needle)):
            load_fronts(bad)
    with pytest.raises(FinrollError, match="cannot read"):
        load_fronts(tmp_path / "missing.json")


def test_compare_refuses_a_bad_fronts_file_before_running(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    args = ["compare", "--scenario", "paper", "--controllers", "pid", "--out", str(tmp_path / "o")]
    assert main([*args, "--fronts", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--fronts" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


# Issue 19, item 2: every malformed tune JSON is refused in one line, before any run ---------------
def _with(path: tuple, value) -> dict:
    data = json.loads(json.dumps(DATA))
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


MALFORMED = {
    "controllers as a list": (_with(("controllers",), [1, 2]), "controllers: expected an object"),
    "a point that is a number": (
        _with(("controllers", "a", "front", 1), 7),
        "controllers.a.front[1]: expected an object",
    ),
    "best as a list": (_with(("controllers", "a", "best"), [1]), "controllers.a.best: expected"),
    "authority_bound_pct a string": (
        _with(("authority_bound_pct",), "20"),
        "authority_bound_pct = '20'",
    ),
    "a metric a string": (
        _with(("controllers", "b", "front", 0, "rms_fin_deg"), "6"),
        "controllers.b.front[0].rms_fin_deg = '6': expected a number",
    ),
    "a metric true": (
        _with(("controllers", "b", "front", 0, "rms_fin_deg"), True),
        "front[0].rms_fin_deg = True",
    ),
    "a front metric null": (
        _with(("controllers", "b", "front", 0, "roll_reduction_pct"), None),
        "front[0].roll_reduction_pct = None: expected a number in",
    ),
    "an unsorted front": (
        _with(("controllers", "a", "front"), [_point(8, 16), _point(2, 4)]),
        "controllers.a.front: points not sorted by rms_fin_deg",
    ),
    "a roll reduction above 100 %": (
        _with(("controllers", "a", "best", "roll_reduction_pct"), 1100.0),
        "best.roll_reduction_pct = 1100.0",
    ),
    "a negative RMS fin": (
        _with(("controllers", "a", "front", 0, "rms_fin_deg"), -2.0),
        "rms_fin_deg = -2.0",
    ),
    "params a number": (_with(("controllers", "a", "front", 0, "params"), 3), "params: expected"),
    "scenario a number": (_with(("scenario",), 5), "scenario = 5"),
    "no controllers": (_with(("controllers",), {}), "controllers: expected an object"),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_a_malformed_tune_json_is_one_line_naming_the_entry(tmp_path, case):
    data, needle = MALFORMED[case]
    path = tmp_path / "tune.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FinrollError, match=re.escape(needle)) as info:
        load_fronts(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "text",
    ["[" * 100_000 + "]" * 100_000, '{"scenario": NaN}', "\ufeff{}", "1e999"],
    ids=["deep nesting", "NaN", "BOM", "a number"],
)
def test_deep_or_non_standard_json_is_one_line(tmp_path, text):
    path = tmp_path / "tune.json"
    path.write_text(text)
    with pytest.raises(FinrollError) as info:
        load_fronts(path)
    assert "\n" not in str(info.value) and str(info.value).startswith("--fronts")


def test_a_fifo_or_a_device_is_refused_at_once(tmp_path):
    import os
    import subprocess
    import sys

    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    code = (
        "import sys\nfrom finroll.report.equal_effort import load_fronts\n"
        "for p in sys.argv[1:]:\n"
        "    try:\n        load_fronts(p)\n    except ValueError as e:\n        print(e)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(fifo), "/dev/zero", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,  # reading the FIFO would wait for a writer forever, /dev/zero never ends
    )
    lines = done.stdout.splitlines()
    assert done.returncode == 0 and len(lines) == 3, done
    assert "FIFO" in lines[0] and "character device" in lines[1] and "a folder" in lines[2]


@pytest.mark.parametrize(
    "case", ["best as a list", "authority_bound_pct a string", "a metric a string"]
)
def test_at_sea_and_compare_refuse_it_before_any_simulation(tmp_path, capsys, monkeypatch, case):
    import finroll.simulation.comparison
    import finroll.studies.at_sea

    def no_run(*args, **kwargs):
        raise AssertionError("simulated before the fronts file was checked")

    monkeypatch.setattr(finroll.simulation.comparison, "run_comparison", no_run)
    monkeypatch.setattr(finroll.studies.at_sea, "run_studies", no_run)
    bad = tmp_path / "tune.json"
    bad.write_text(json.dumps(MALFORMED[case][0]))
    out = str(tmp_path / "o")
    for argv in (
        ["compare", "--scenario", "paper", "--controllers", "pid", "--out", out],
        ["at-sea", "--controllers", "pid", "--seeds", "1", "--out", out],
    ):
        assert main([*argv, "--fronts", str(bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--fronts" in err[0] and "internal error" not in err[0], err
    assert not (tmp_path / "o").exists()
