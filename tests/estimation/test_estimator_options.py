"""Each estimator's options (issue 19 item 11): the ``[estimator]`` table is checked against
the named estimator's options class when the scenario is read; ``ideal`` under ``[sensors]``
says that it does not read them."""

from __future__ import annotations

from importlib.resources import files

import pytest

from finroll.cli.main import main
from finroll.errors import ScenarioError
from finroll.estimation.options import EKFOptions, EstimatorOptions, KalmanOptions
from finroll.estimation.registry import ESTIMATORS, estimator_choice
from finroll.scenario import load_scenario, scenario_from_dict

SENSORS = "\n[sensors]\ndelay_samples = 20\n"


def test_each_estimator_has_its_own_options_class() -> None:
    assert ESTIMATORS["ideal"].options is EstimatorOptions and not EstimatorOptions.names()
    assert ESTIMATORS["kalman"].options is KalmanOptions
    assert ESTIMATORS["ekf"].options is EKFOptions
    assert set(EKFOptions.names()) == {*KalmanOptions.names(), "substeps"}
    for entry in ESTIMATORS.values():
        for info in entry.options.describe():
            assert info.doc.endswith(".") and info.allowed, (entry.name, info.name)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            {"name": "ideal", "order": 6},
            r"^estimator\.order = 6 is not allowed: .*'ideal' takes no",
        ),
        ({"name": "kalman", "ordr": 6}, r"^estimator\.ordr: .*did you mean 'order'"),
        (
            {"name": "kalman", "order": 5},
            r"^estimator\.order = 5 is not allowed: must be 2, 4 or 6",
        ),
        ({"name": "kalman", "order": 8}, r"^estimator\.order = 8 is not allowed: .*<= 6"),
        ({"name": "kalman", "zeta": 0.0}, r"^estimator\.zeta = 0\.0 is not allowed"),
        (
            {"name": "kalman", "substeps": 4},
            r"^estimator\.substeps: .*option of estimator 'kalman'",
        ),
        ({"name": "kalmn"}, r"^estimator\.name: unknown estimator 'kalmn'; did you mean 'kalman'"),
        ({"name": "ekf", "wave_model": "sine"}, r"^estimator\.wave_model = 'sine' is not allowed"),
    ],
)
def test_a_bad_estimator_table_is_one_line_naming_the_key(table, message) -> None:
    with pytest.raises(ScenarioError, match=message) as info:
        scenario_from_dict({"estimator": table})
    assert "\n" not in str(info.value)


def test_a_bad_estimator_table_is_a_usage_error_before_anything_runs(tmp_path, capsys) -> None:
    path = tmp_path / "ideal6.toml"
    path.write_text('duration_s = 5.0\n[estimator]\nname = "ideal"\norder = 6\n')
    assert main(["run", "--scenario", str(path), "--controller", "passive"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "estimator.order = 6" in err[0] and "takes no options" in err[0]


def test_the_options_are_kept_as_written_and_the_defaults_filled_in() -> None:
    sc = scenario_from_dict({"estimator": {"name": "ekf", "order": 4, "substeps": 4}})
    options = sc.resolve().estimator.options
    assert isinstance(options, EKFOptions)
    assert (options.order, options.substeps, options.wave_model) == (4, 4, "auto")
    # the file's view: the default order is not written back (sweep keys stay what they were)
    assert sc.to_dict()["estimator"] == {"name": "ekf", "substeps": 4}
    assert scenario_from_dict(sc.to_dict()) == sc
    assert sc.replace(order=6).resolve().estimator.options.order == 6


def test_estimator_name_keeps_the_options_the_new_estimator_takes() -> None:
    sc = scenario_from_dict(
        {"estimator": {"name": "ekf", "substeps": 4, "wave_model": "resonator"}}
    )
    kalman = sc.with_estimator("kalman").resolve().estimator
    assert kalman.name == "kalman"
    assert kalman.options.to_dict() == KalmanOptions(wave_model="resonator").to_dict()
    assert sc.with_estimator("ideal").resolve().estimator.name == "ideal"
    with pytest.raises(ScenarioError, match="takes no options"):
        sc.replace(estimator_name="ideal")  # naming it in the table keeps every option
    assert estimator_choice("kalman").with_name("ekf").options.to_dict() == EKFOptions().to_dict()


def test_ideal_under_sensors_says_the_sensors_are_recorded_not_read(tmp_path, capsys) -> None:
    """Documented behaviour: ``ideal`` is the perfect-information yardstick, so a 20-sample
    sensor delay changes nothing; the resolved scenario, the CLI and the report say so."""
    text = (files("finroll") / "scenarios" / "paper.toml").read_text()
    text = text.replace("duration_s = 200.0", "duration_s = 5.0")
    path = tmp_path / "delayed.toml"
    path.write_text(text.replace("transient_s = 60.0", "transient_s = 0.0") + SENSORS)
    sc = load_scenario(path)
    assert sc.sensors is not None and sc.sensors.delay_samples == 20
    assert sc.estimator.estimator_name == "ideal"
    rs = sc.resolve()
    assert not rs.sensors_read and "not used" in rs.notes()[0]
    assert sc.with_estimator("kalman").resolve().notes() == []
    assert load_scenario("paper").resolve().notes() == []  # no [sensors]: nothing to say
    assert main(["run", "--scenario", str(path), "--controller", "passive"]) == 0
    err = capsys.readouterr().err
    assert "finroll run: note: estimator 'ideal' reads the true state" in err
    assert main(["run", "--scenario", str(path), "--controller", "passive",
                 "--estimator", "kalman"]) == 0  # fmt: skip
    assert "note:" not in capsys.readouterr().err
