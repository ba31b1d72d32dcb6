"""Runs of the container ship through the one harness: the reference, the ship's indices
recomputed from the record, the limits in the record, the scenario's refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.errors import ScenarioError
from finroll.plant.son_nomoto.operating import straight_running_speed
from finroll.scenario import list_scenarios, load_scenario, scenario_from_dict
from finroll.simulation.comparison import run_comparison
from finroll.simulation.ship_metrics import FIN_METRICS, NO_FINS
from finroll.simulation.ship_result import ShipSimResult

SHIP_SCENARIOS = [n for n in list_scenarios() if n.startswith("sn-")]


@pytest.fixture(scope="module")
def comparison():
    sc = load_scenario("sn-narrowband").replace(duration=300.0, transient=60.0)
    return run_comparison(sc, ["rrd-lq", "fins-lq"], options={"rrd-lq": {"rho": 0.05}})


def test_a_ship_comparison_runs_against_the_heading_autopilot(comparison) -> None:
    assert comparison.reference_name == "heading-pid"
    assert list(comparison.results()) == ["heading-pid", "rrd-lq", "fins-lq"]
    assert comparison.ok and isinstance(comparison.reference, ShipSimResult)
    kinds = {n: r.actuators for n, r in comparison.results().items()}
    assert kinds == {"heading-pid": "none", "rrd-lq": "rudder", "fins-lq": "fins"}
    assert comparison.reference.inputs == ("rudder", "shaft", "fin")
    assert comparison.runs["rrd-lq"].metrics["roll_reduction_pct"] > 0.0


def test_the_ship_indices_are_the_record_recomputed(comparison) -> None:
    run = comparison.runs["rrd-lq"]
    r, m = run.result, run.metrics
    names = list(r.state_names)
    ss = r.t >= 60.0
    delta = r.states[:, names.index("delta")]
    psi = r.states[:, names.index("psi")]
    u = r.states[:, names.index("u")]
    deg = math.degrees
    assert m["rms_rudder_ss_deg"] == pytest.approx(deg(np.sqrt(np.mean(delta[ss] ** 2))), rel=1e-12)
    assert m["max_rudder_deg"] == pytest.approx(deg(np.abs(delta).max()), rel=1e-12)
    rates = np.diff(delta)[ss[1:]] / r.Ts
    rms = lambda a: deg(np.sqrt(np.mean(a**2)))  # noqa: E731
    assert m["rms_rudder_rate_ss_deg_s"] == pytest.approx(rms(rates), rel=1e-12)
    assert m["rms_heading_error_ss_deg"] == pytest.approx(rms(psi[ss]), rel=1e-9)
    u0 = straight_running_speed(r.truth.data, 70.0)  # the independent straight-running speed
    assert m["speed_loss_pct"] == pytest.approx(100 * (1 - u[ss].mean() / u0), rel=1e-9)
    at = np.abs(r.command("rudder")) >= r.rudder_max * (1 - 1e-6)
    assert m["rudder_time_at_angle_limit_pct"] == pytest.approx(100 * at.mean(), abs=1e-12)
    assert m["rms_roll_ss_deg"] == pytest.approx(deg(np.sqrt(np.mean(r.state("phi")[ss] ** 2))))


def test_the_rudder_limits_hold_in_the_record(comparison) -> None:
    """rho = 0.05 saturates the RRD rudder: the command sits at 20 deg part of the time, the
    angle and rate never pass their limits."""
    r = comparison.runs["rrd-lq"].result
    m = comparison.runs["rrd-lq"].metrics
    assert m["rudder_time_at_angle_limit_pct"] > 1.0
    assert np.abs(r.state("delta")).max() <= r.rudder_max * (1 + 1e-12)
    assert r.rudder_rate_max.max() <= r.rudder_rate_max_limit * (1 + 1e-9)
    assert np.abs(r.command("fin")).max() == 0.0  # rrd-lq holds the fins


def test_the_record_holds_the_seas_loads_at_the_samples(comparison) -> None:
    r = comparison.reference
    # the same sum of cosines on another grid: equal to its rounding
    want = comparison.resolved.loads(r.t).T
    np.testing.assert_allclose(r.loads, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    np.testing.assert_array_equal(r.tau_d, r.loads[:, 1])
    assert np.abs(r.loads[:, [0, 2]]).max() == 0.0  # the narrowband sea is a roll moment only


def test_a_ship_without_fins_has_no_fin_index() -> None:
    sc = load_scenario("sn-narrowband").replace(duration=60.0, transient=0.0)
    sc = sc.replace(plant=type(sc.plant)(preset="son-nomoto-rrd"))
    run = run_comparison(sc, ["rrd-lq"]).runs["rrd-lq"]
    assert run.result.inputs == ("rudder", "shaft")
    for key in FIN_METRICS:
        assert math.isnan(run.metrics[key]) and run.notes[key] == NO_FINS


def test_a_ship_result_round_trips_through_json(comparison) -> None:
    r = comparison.runs["fins-lq"].result
    back = ShipSimResult.from_json(r.to_json())
    np.testing.assert_array_equal(back.states, r.states)
    np.testing.assert_array_equal(back.u, r.u)
    assert back.truth == r.truth and back.state_names == r.state_names
    assert back.actuators == "fins" and back.speed0 == r.speed0


@pytest.mark.parametrize("name", SHIP_SCENARIOS)
def test_every_shipped_ship_scenario_resolves(name) -> None:
    rs = load_scenario(name).resolve()
    assert rs.family == "ship4" and rs.problem.params.has_fins
    assert rs.loads(np.array([0.0, 1.0])).shape == (3, 2)


def test_the_ship_scenarios_are_the_issues_seas() -> None:
    assert set(SHIP_SCENARIOS) == {"sn-narrowband", "sn-swell"} | {
        f"sn-ss{c}-{h}" for c in (5, 6, 7) for h in ("beam", "quartering")
    }


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ({"plant": {"preset": "paper"}, "sea": {"type": "narrowband"}}, "container ship only"),
        ({"noise": {"roll_std_deg": 0.1}}, r"does not support \[noise\]"),
        ({"estimator": {"name": "ekf"}}, "'ekf' does not work on the container ship"),
        ({"controller": {"preview": True}}, "does not support controller.preview"),
        ({"sea": {"type": "regular"}}, "not a sea of the container ship"),
        ({"initial": {"fin0_deg": 1.0}}, "has no fins"),
        ({"plant": {"speed_kn": 40.0}}, "outside"),
    ],
)
def test_a_ship_scenario_refuses_what_it_cannot_run_in_one_line(table, match) -> None:
    data = {"plant": {"preset": "son-nomoto-rrd"}, **table}
    if table.get("plant", {}).get("preset") == "paper":
        data["plant"] = {"preset": "paper-consistent"}
    else:
        data["plant"] = {"preset": "son-nomoto-rrd", **table.get("plant", {})}
    with pytest.raises(ScenarioError, match=match) as info:
        scenario_from_dict(data)
    assert "\n" not in str(info.value)


def test_run_refuses_a_ship_controller_on_the_1dof_plant_in_one_line(capsys) -> None:
    assert main(["run", "--scenario", "paper", "--controller", "rrd-lq"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "4-DOF container ship" in err[0]


def test_a_sweep_reuses_the_reference_run_only_for_the_scenarios_own_reference() -> None:
    """On the ship the reference is heading-pid: a plain heading-pid entry reuses its run, a
    plain passive entry does not (it is its own run, refused on this plant in one line)."""
    from types import SimpleNamespace

    from finroll.sweep.worker import _request

    def run(controller: str, options=(), estimator=None):
        entry = SimpleNamespace(
            label=controller, controller=controller, options=options, estimator=estimator
        )
        return SimpleNamespace(entry=entry)

    assert _request(run("heading-pid"), "heading-pid").is_reference
    assert not _request(run("passive"), "heading-pid").is_reference
    assert not _request(run("heading-pid", (("kp", 1.0),)), "heading-pid").is_reference
    assert _request(run("passive"), "passive").is_reference
