"""``finroll at-sea --plant son-nomoto``: the container ship's at-sea, robustness and sizing.

Issue 23, item 8: the ship's scenarios work in ``at-sea``. One tiny campaign through the CLI
(1 seed, 60 s, 2 truth ships) checks the layout against independent figures: the Bales (1983)
Hs of the sea states, the shipped headings, the deck edge at half the Son & Nomoto breadth,
the reference's zero roll reduction against itself, NORDFORSK on the mean RMS roll.
"""

from __future__ import annotations

import json

import pytest

from finroll.cli.main import main


@pytest.fixture(scope="module")
def ship_studies(tmp_path_factory):
    out = tmp_path_factory.mktemp("ship-at-sea") / "report"
    args = ["at-sea", "--plant", "son-nomoto", "--controllers", "rrd-lq,fins-lq"]
    args += ["--seeds", "1", "--duration", "60", "--samples", "2", "--workers", "0"]
    assert main([*args, "--no-progress", "--out", str(out)]) == 0
    return out, json.loads((out / "studies.json").read_text())


def test_ship_at_sea_runs_the_shipped_seas_against_heading_pid(ship_studies):
    out, tables = ship_studies
    settings = tables["settings"]
    assert settings["plant"] == "ship4" and settings["reference"] == "heading-pid"
    assert settings["roll_wn_rad_s"] == pytest.approx(0.2179, abs=5e-4)  # docs/son-nomoto.md
    entries = tables["at-sea"]
    bales_hs = {5: 3.25, 6: 5.0, 7: 7.5}  # Bales (1983) North Atlantic mean Hs [m]
    keys = {(e["sea_state"], e["heading_deg"], e["controller"]) for e in entries}
    assert keys == {
        (s, h, c)
        for s in bales_hs
        for h in (90.0, 45.0)
        for c in ("heading-pid", "rrd-lq", "fins-lq")
    }
    for e in entries:
        assert e["Hs_m"] == pytest.approx(bales_hs[e["sea_state"]])
        assert e["failed"] == 0 and e["runs"] == 1
        assert e["nordforsk_pass"] == (e["rms_roll_ss_deg_mean"] <= 6.0)
        for col in ("rms_heading_error_ss_deg", "rms_rudder_ss_deg", "msi_pct", "speed_loss_pct"):
            assert e[f"{col}_mean"] >= 0, (col, e)
        if e["controller"] == "heading-pid":  # the reference, on its own waves
            assert e["roll_reduction_pct_mean"] == 0.0
            assert e["rms_fin_deg_mean"] == 0.0  # its fins are held
    assert all(p["reference"] == "heading-pid" for p in tables["at-sea-paired"])
    assert {p["heading_deg"] for p in tables["at-sea-paired"]} == {90.0, 45.0}
    rows = _rows(out / "at-sea")
    assert rows and all(r["msi_point_m"] == pytest.approx(25.4 / 2) for r in rows)  # B / 2
    report = (out / "report.md").read_text()
    assert "roll reduction vs heading-pid [%]" in report and "| quartering |" in report
    assert (out / "at_sea_rms_beam.png").is_file() and (out / "at_sea_rms_quartering.png").is_file()


def test_ship_robustness_and_sizing_carry_over(ship_studies):
    out, tables = ship_studies
    rob = {e["controller"]: e for e in tables["robustness"]}
    assert set(rob) == {"heading-pid", "rrd-lq", "fins-lq"}
    assert all(e["runs"] == 2 and e["bounded"] for e in rob.values())
    samples = tables["robustness-samples"]
    assert {r["GM_rel"] for r in samples if int(r["uncertainty"]) == 0} == {0.0}  # nominal first
    assert any(abs(r["GM_rel"]) > 0 for r in samples)
    assert all(abs(r["GM_rel"]) <= 0.2 for r in samples)
    sizing = tables["sizing"]
    assert sorted({e["fin_scale"] for e in sizing}) == [1.0, 2.0, 4.0, 8.0]
    roll = {(e["controller"], e["fin_scale"]): e["rms_roll_ss_deg_mean"] for e in sizing}
    # fins held at zero (heading-pid and rrd-lq command none) still damp the roll by their
    # flow angle, a damping proportional to their area: the same waves roll the ship less
    # with eight times the area. (The fin controllers are not asserted: at their default
    # weights they sit on the fins' 20 deg/s rate limit in this sea, and a bigger
    # rate-limited fin can roll the ship more, docs/son-nomoto.md.)
    for name in ("heading-pid", "rrd-lq"):
        assert roll[name, 8.0] < roll[name, 2.0] < roll[name, 1.0], name
    assert "sized 2.30 m^2" in (out / "report.md").read_text()


def test_ship_sizing_scales_the_sized_fin_area_of_model_and_truth():
    """The sizing campaigns scale the preset's sized area (2.30 m^2) in model and truth."""
    from finroll.plant.son_nomoto.fins import sized_fin_area
    from finroll.plant.son_nomoto.params import ship_preset
    from finroll.studies.at_sea_ship import ship_sizing_configs

    sized = sized_fin_area(ship_preset("son-nomoto"))  # computed here from the sizing rule
    assert sized == pytest.approx(2.30, abs=0.005)
    for k, cfg in ship_sizing_configs(["rrd-lq"], seeds=1, duration=60.0).items():
        resolved = cfg.base.resolve()
        assert resolved.truth.fin_area == pytest.approx(k * sized, rel=1e-12)
        assert resolved.problem.params.fin_area == pytest.approx(k * sized, rel=1e-12)


def _rows(folder):
    from finroll.sweep import read_results

    return read_results(folder)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (
            ["--plant", "son-nomoto", "--controllers", "lqr"],
            "--controllers: 'lqr' is a controller of --plant roll, not of --plant son-nomoto",
        ),
        (
            ["--controllers", "rrd-lq"],
            "--controllers: 'rrd-lq' is a controller of --plant son-nomoto, not of --plant roll",
        ),
        (["--plant", "ship"], "argument --plant: invalid choice: 'ship'"),
    ],
)
def test_ship_at_sea_usage_errors_are_one_line_before_any_run(tmp_path, capsys, argv, needle):
    out = tmp_path / "o"
    assert main(["at-sea", *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("plant", ["roll", "son-nomoto"])
def test_without_controllers_at_sea_runs_the_plants_own(tmp_path, monkeypatch, plant):
    """The default entries are the registered controllers of the chosen plant and that
    plant's estimated variants: the other plant's controllers cannot run there."""
    import finroll.studies.cost
    from finroll.controllers.registry import names_for
    from finroll.errors import FinrollError
    from finroll.studies.at_sea import ESTIMATED_VARIANTS, PLANTS, SHIP_ESTIMATED_VARIANTS
    from finroll.variants import parse_variant

    seen: list[str] = []

    def stop(variants, *args, **kwargs):
        seen.extend(v.name for v in variants)
        raise FinrollError("stopped before the probe")

    monkeypatch.setattr(finroll.studies.cost, "studies_cost", stop)
    out = tmp_path / "o"
    assert main(["at-sea", "--plant", plant, "--out", str(out), "--no-progress"]) == 2
    family = PLANTS[plant]
    listed = ESTIMATED_VARIANTS if family == "roll" else SHIP_ESTIMATED_VARIANTS
    estimated = [parse_variant(v).name for v in listed]
    assert seen == [*names_for(family), *estimated]
