"""Linearisation: roll mode of the decay test, Jacobians against finite differences and ZOH."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import control
import numpy as np
import pytest
from scipy import signal

from finroll.plant.linearize import linearize
from finroll.plant.model import RollModel
from finroll.plant.params import preset

ZETA_DECAY = math.log(10 / 4.5) / (2 * math.pi)
TS = 0.5


@pytest.fixture(scope="module")
def consistent():
    return RollModel(preset("paper-consistent"))


def test_consistent_roll_mode_is_the_decay_test(consistent):
    lin = linearize(consistent)
    wn, zeta = lin.roll_mode()
    assert 2 * math.pi / wn == pytest.approx(15.0, abs=1e-6)
    assert zeta == pytest.approx(ZETA_DECAY, abs=1e-6)
    # python-control's own damp() on the exported model agrees
    wn_c, zeta_c, poles = control.damp(lin.to_control(), doprint=False)
    roll = np.argmax(np.abs(np.imag(poles)))
    assert 2 * math.pi / wn_c[roll] == pytest.approx(15.0, abs=1e-6)
    assert zeta_c[roll] == pytest.approx(ZETA_DECAY, abs=1e-6)


def test_discrete_export_has_dt_and_names(consistent):
    sys = linearize(consistent, Ts=TS).to_control()
    assert sys.dt == TS
    assert sys.state_labels == ["phi", "p", "alpha_m"]
    assert sys.input_labels == ["alpha_c", "tau_d"]
    assert sys.output_labels == ["phi", "p", "alpha_m", "alpha_e"]
    # discrete poles map to the same roll mode (RK4 with 8 substeps: ~1e-8 relative)
    wn, _, _ = control.damp(sys, doprint=False)
    assert np.max(wn[:2]) == pytest.approx(2 * math.pi / 15, rel=1e-7)


@pytest.mark.parametrize("point", [(0.1, 0.02, 0.05, 0.03, 1e6), (-0.3, -0.05, 0.2, -0.1, 0.0)])
def test_discrete_jacobians_match_central_differences(consistent, point):
    # off the origin, where p|p| is smooth (at p = 0 its central difference is h, not 0)
    F = consistent.discrete(TS)
    z0 = np.array(point, dtype=float)
    lin = linearize(consistent, Ts=TS, x_op=z0[:3], u_op=z0[3], d_op=z0[4])
    steps = np.array([1e-5, 1e-5, 1e-5, 1e-5, 1e4])  # the disturbance is in N m (waves ~1e7)
    jac_fd = np.zeros((3, 5))
    for j, h in enumerate(steps):
        dz = np.zeros(5)
        dz[j] = h
        zp, zm = z0 + dz, z0 - dz
        fp = np.asarray(F(zp[:3], zp[3], zp[4])).ravel()
        fm = np.asarray(F(zm[:3], zm[3], zm[4])).ravel()
        jac_fd[:, j] = (fp - fm) / (2 * h)
    analytic = np.hstack([lin.A, lin.B, lin.E])
    # truncation h^2 |d3F| / 6 ~ 1e-10 and rounding eps |F| / h ~ 2e-11: 1e-9 is ten times both
    np.testing.assert_allclose(jac_fd[:, :4], analytic[:, :4], rtol=0, atol=1e-9)
    np.testing.assert_allclose(jac_fd[:, 4], analytic[:, 4], rtol=1e-7, atol=1e-18)


def test_discrete_jacobians_match_exact_zoh(consistent):
    cont = linearize(consistent)
    disc = linearize(consistent, Ts=TS)
    Ad, BEd, *_ = signal.cont2discrete(
        (cont.A, np.hstack([cont.B, cont.E]), np.eye(3), np.zeros((3, 2))), TS, method="zoh"
    )
    # RK4 is exact to 4th order: the relative error of exp(lambda h) per substep is about
    # (lambda h)^5 / 120, so over M substeps about M (lambda h)^5 / 120 for the fastest pole.
    M = 8
    lam_h = 5.0 * TS / M  # actuator pole 1/T_e = 5 /s
    bound = M * lam_h**5 / 120
    np.testing.assert_allclose(disc.A, Ad, rtol=0, atol=2 * bound * np.abs(Ad).max())
    np.testing.assert_allclose(disc.B, BEd[:, :1], rtol=0, atol=2 * bound * np.abs(BEd[:, 0]).max())
    np.testing.assert_allclose(disc.E, BEd[:, 1:], rtol=0, atol=2 * bound * np.abs(BEd[:, 1]).max())
    assert bound < 3e-4  # and the error is that small in fact


def test_linearize_accepts_params_and_json(consistent):
    lin = linearize(preset("paper-printed"), Ts=TS)
    data = json.loads(lin.to_json())
    assert data["discrete"] is True and data["Ts_s"] == TS
    assert data["roll_natural_period_s"] == pytest.approx(2 * math.pi / lin.roll_mode()[0])
    assert np.allclose(data["A"], lin.A)


def test_operating_point_changes_the_restoring_slope(consistent):
    phi0 = 0.3
    lin = linearize(consistent, x_op=[phi0, 0.0, 0.0])
    p = consistent.params
    slope = p.Delta * (p.c1 + 3 * p.c3 * phi0**2 + 5 * p.c5 * phi0**4) / p.inertia
    assert lin.A[1, 0] == pytest.approx(-slope, rel=1e-12)


def test_discrete_roll_mode_maps_back_to_the_continuous_one(consistent):
    wn_c, zeta_c = linearize(consistent).roll_mode()
    lin = linearize(consistent, Ts=TS)
    wn_d, zeta_d = lin.roll_mode()
    assert wn_d == pytest.approx(wn_c, rel=1e-6) and zeta_d == pytest.approx(zeta_c, rel=1e-5)
    s = lin.continuous_poles()
    np.testing.assert_allclose(np.sort_complex(s), np.sort_complex(np.log(lin.poles()) / TS))
    assert lin.is_discrete and not linearize(consistent).is_discrete
    data = lin.to_dict()
    assert data["roll_damping_ratio"] == pytest.approx(zeta_d, rel=1e-15)
    assert data["roll_natural_frequency_rad_s"] == pytest.approx(wn_d, rel=1e-15)
    assert data["operating_point"] == {"x": [0.0, 0.0, 0.0], "u": [0.0], "d": [0.0]}


def test_alpha_e_output_row_and_substeps(consistent):
    p = consistent.params
    lin = linearize(consistent, x_op=[0.0, 0.01, 0.02])
    # alpha_e = alpha_m - atan(R p / V): d/dp = -(R / V) / (1 + (R p / V)^2), by hand
    q = p.fin_lever * 0.01 / p.speed
    np.testing.assert_allclose(lin.C[3], [0.0, -(p.fin_lever / p.speed) / (1 + q**2), 1.0])
    np.testing.assert_allclose(lin.C[:3], np.eye(3))
    assert lin.D.shape == (4, 1) and not lin.D.any()
    # explicit substeps: one RK4 step differs from the default eight, 8 equals the default
    one = linearize(consistent, Ts=TS, substeps=1).A
    eight = linearize(consistent, Ts=TS, substeps=8).A
    np.testing.assert_array_equal(eight, linearize(consistent, Ts=TS).A)
    assert np.max(np.abs(one - eight)) > 1e-6


# python-control export: the fin input alone, scaled disturbances, JSON round trip ----------------
def test_default_export_keeps_the_wave_moment_in_newtons(consistent):
    lin = linearize(consistent)
    sys = lin.to_control()
    assert sys.input_labels == ["alpha_c", "tau_d"]
    np.testing.assert_array_equal(sys.B, np.hstack([lin.B, lin.E]))
    assert sys.D.shape == (4, 2) and not sys.D.any()


def test_heel_input_dc_gain_is_the_static_heel(consistent):
    """A steady moment M heels the ship by M / (Delta GM): the static balance
    Delta (c1 phi + c3 phi^3 + c5 phi^5) = M, solved here by root finding, with the fins at
    zero (p = 0 and alpha_m = 0 at rest, so alpha_e = 0 and no fin moment)."""
    from scipy.optimize import brentq

    p = consistent.params
    M = 1.0e6  # N m: small enough for the cubic term to be negligible
    phi_static = brentq(lambda x: p.Delta * (p.c1 * x + p.c3 * x**3 + p.c5 * x**5) - M, 0, 0.1)
    heel = M / (p.Delta * p.GM)
    lin = linearize(consistent)
    gain = control.dcgain(lin.to_control("fin+heel"))  # outputs x inputs
    # phi = h - (c3 / c1) h^3 + ...: the linear model is off by |c3 / c1| h^2 relative
    rel = 2 * abs(p.c3 / p.c1) * heel**2
    assert gain[0, 1] * heel == pytest.approx(phi_static, rel=rel)
    assert gain[0, 1] == pytest.approx(1.0, rel=1e-12)
    # the same steady heel through the moment input [N m] and the wave slope [rad]
    moment_gain = control.dcgain(lin.to_control())[0, 1]
    assert moment_gain * M == pytest.approx(phi_static, rel=rel)
    slope_gain = control.dcgain(lin.to_control("fin+wave_slope"))[0, 1]
    r = p.wave_slope_coefficient
    assert slope_gain * heel / r == pytest.approx(phi_static, rel=rel)
    # no steady roll rate and no steady flow angle on the fins
    np.testing.assert_allclose(gain[[1, 3], 1], 0.0, atol=1e-12)


def test_heel_input_peaks_at_one_over_two_zeta(consistent):
    # heel -> phi is wn^2 / (s^2 + 2 zeta wn s + wn^2) (heel does not move the fin): |G(j wn)|
    # is 1 / (2 zeta), with wn and zeta from the parameters, not from the linearisation
    p = consistent.params
    sys = linearize(consistent).to_control("fin+heel")
    gain = [abs(sys(1j * w)[0, 1]) for w in (1e-6 * p.natural_frequency, p.natural_frequency)]
    np.testing.assert_allclose(gain, [1.0, 1 / (2 * p.damping_ratio)], rtol=1e-9)


@pytest.mark.parametrize("Ts", [None, TS])
def test_fin_only_export_works_in_python_control_as_is(consistent, Ts):
    import warnings

    lin = linearize(consistent, Ts=Ts)
    sys = lin.to_control(inputs="fin")
    assert sys.input_labels == ["alpha_c"] and sys.ninputs == 1
    np.testing.assert_array_equal(sys.B, lin.B)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tf = control.ss2tf(sys)
        tf_heel = control.ss2tf(lin.to_control("fin+heel"))
    np.testing.assert_allclose(control.dcgain(tf), control.dcgain(sys), rtol=1e-9, atol=1e-12)
    assert tf_heel.ninputs == 2
    Q, R = np.diag([1.0, 0.1, 0.1]), np.array([[0.01]])
    K, _, closed = (control.dlqr if Ts else control.lqr)(sys, Q, R)
    assert K.shape == (1, 3)
    # state feedback through the measured states (the first three outputs), negative sign
    loop = control.feedback(sys, np.hstack([K, np.zeros((1, 1))]))
    np.testing.assert_allclose(np.sort_complex(loop.poles()), np.sort_complex(closed), rtol=1e-9)
    np.testing.assert_allclose(
        np.sort_complex(loop.poles()), np.sort_complex(np.linalg.eigvals(lin.A - lin.B @ K))
    )


def test_unknown_inputs_choice_names_the_field(consistent):
    with pytest.raises(ValueError, match=r"inputs = 'wave'.*'fin\+heel'"):
        linearize(consistent).to_control(inputs="wave")


_SCALAR_FIELDS = (
    "Ts",
    "params_name",
    "state_names",
    "input_names",
    "disturbance_names",
    "output_names",
    "restoring_stiffness",
    "wave_moment_per_slope",
)


def _same_model(a, b):
    for key in ("A", "B", "E", "C", "D", "x_op", "u_op", "d_op"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    for key in _SCALAR_FIELDS:
        assert getattr(a, key) == getattr(b, key), key


def test_json_round_trip(consistent):
    from finroll.plant.linearize import LinearModel

    lin = linearize(consistent, Ts=TS, x_op=[0.1, 0.02, 0.05], u_op=0.03, d_op=1e6)
    again = LinearModel.from_json(lin.to_json())
    _same_model(again, lin)
    np.testing.assert_array_equal(again.to_control("fin+heel").B, lin.to_control("fin+heel").B)
    _same_model(LinearModel.from_dict(lin.to_dict()), lin)


def test_reads_what_the_cli_writes(tmp_path, consistent):
    from finroll.cli.main import main
    from finroll.plant.linearize import LinearModel

    for argv, Ts in (([], None), (["--discrete", "--Ts", "0.5"], 0.5)):
        out = tmp_path / f"lin{Ts}.json"
        assert main(["linearize", "--preset", "paper-consistent", *argv, "--json", str(out)]) == 0
        for source in (out, str(out)):
            _same_model(LinearModel.from_json(source), linearize(consistent, Ts=Ts))


def test_bad_json_gives_one_line_errors(tmp_path, consistent):
    from finroll.errors import FinrollError
    from finroll.plant.linearize import LinearModel

    good = linearize(consistent).to_dict()
    missing = {k: v for k, v in good.items() if k != "E"}
    with pytest.raises(FinrollError, match="'E' is missing"):
        LinearModel.from_dict(missing)
    with pytest.raises(FinrollError, match=r"B has shape \(1, 3\), expected \(3, 1\)"):
        LinearModel.from_dict({**good, "B": [[0.0, 0.0, 5.0]]})
    with pytest.raises(FinrollError, match="'discrete' and 'Ts_s' disagree"):
        LinearModel.from_dict({**good, "discrete": True})
    with pytest.raises(FinrollError, match="finite"):
        LinearModel.from_dict({**good, "A": [[0.0, 1.0, 0.0], [None, 0.0, 0.0], [0, 0, 1]]})
    with pytest.raises(FinrollError, match="'restoring_stiffness_N_m_rad' = '1e9' must be"):
        LinearModel.from_dict({**good, "restoring_stiffness_N_m_rad": "1e9"})
    with pytest.raises(FinrollError, match="cannot read"):
        LinearModel.from_json(tmp_path / "absent.json")
    # JSON of an older finroll has no restoring stiffness: the fin-only export still works,
    # the scaled one says what is missing
    old = {k: v for k, v in good.items() if not k.endswith("_N_m_rad")}
    lin = LinearModel.from_dict(old)
    assert lin.to_control("fin").ninputs == 1
    with pytest.raises(FinrollError, match="needs restoring_stiffness"):
        lin.to_control("fin+heel")


# Issue 19, item 9: LinearModel.from_json validates everything, in one line ----------------------
def _bad_linear_models(good: dict) -> dict[str, tuple[dict, str]]:
    def with_(**changes):
        return {**good, **changes}

    rows = [[True] * 3] * 3
    return {
        "Ts_s negative": (
            with_(Ts_s=-0.5, discrete=True),
            "'Ts_s' = -0.5 must be a sample time > 0",
        ),
        "Ts_s zero": (with_(Ts_s=0, discrete=True), "'Ts_s' = 0 must be"),
        "Ts_s true": (with_(Ts_s=True, discrete=True), "'Ts_s' = True must be"),
        "Ts_s a string": (with_(Ts_s="0.5", discrete=True), "'Ts_s' = '0.5' must be"),
        "discrete a string": (with_(discrete="yes"), "'discrete' = 'yes' must be true or false"),
        "too few state names": (with_(states=["phi", "p"]), "'states' has 2 names for 3 signals"),
        "repeated names": (
            with_(states=["phi", "phi", "p"]),
            "'states' must be a list of distinct",
        ),
        "a name a number": (with_(inputs=[1]), "'inputs' must be a list of distinct names"),
        "booleans in A": (with_(A=rows), "'A' holds True: expected a 2-D array of finite numbers"),
        "a string in B": (with_(B=[["1"], [0.0], [0.0]]), "'B' holds '1'"),
        "ragged C": (with_(C=[[1.0, 0.0, 0.0], [0.0, 1.0]]), "'C' has rows of different lengths"),
        "A one level deep": (with_(A=[1.0, 2.0, 3.0]), "'A' must be a 2-D array"),
        "A three levels deep": (with_(A=[[[1.0]]]), "'A' holds [1.0]: expected a 2-D array"),
        "an unknown preset": (with_(preset="nope"), "'preset' = 'nope' is not a finroll preset"),
        "a preset a number": (with_(preset=3), "'preset' = 3 is not a finroll preset"),
        "an unknown key": (with_(Ts=0.5), "unknown key 'Ts'"),
        "operating point extra": (
            with_(operating_point={**good["operating_point"], "y": [0.0]}),
            "'operating_point' must be an object of x, u, d",
        ),
        "operating point boolean": (
            with_(operating_point={**good["operating_point"], "u": [True]}),
            "'operating_point.u' holds True",
        ),
    }


@pytest.mark.parametrize("Ts", [None, 0.5])
def test_every_bad_entry_is_one_line_naming_its_key(consistent, Ts):
    from finroll.errors import FinrollError
    from finroll.plant.linearize import LinearModel

    good = linearize(consistent, Ts=Ts).to_dict()
    for case, (data, needle) in _bad_linear_models(good).items():
        if case.startswith("Ts_s") and Ts is None:
            continue
        with pytest.raises(FinrollError) as info:
            LinearModel.from_json(json.dumps(data))
        text = str(info.value)
        assert needle in text and "\n" not in text and len(text) < 400, (case, text)


def test_a_negative_sample_time_no_longer_makes_a_stable_plant_unstable(consistent):
    from finroll.errors import FinrollError
    from finroll.plant.linearize import LinearModel

    good = linearize(consistent, Ts=0.5)
    assert np.all(np.abs(good.poles()) < 1)  # the stable discrete plant
    with pytest.raises(FinrollError, match="Ts_s"):
        LinearModel.from_dict({**good.to_dict(), "Ts_s": -0.5})
    with pytest.raises(FinrollError, match="NaN is not a JSON number"):
        LinearModel.from_json(good.to_json().replace('"Ts_s": 0.5', '"Ts_s": NaN'))


def test_hostile_sources_are_one_line(tmp_path, consistent):
    import subprocess
    import sys

    from finroll.errors import FinrollError
    from finroll.plant.linearize import LinearModel

    text = linearize(consistent, Ts=0.5).to_json(indent=2)  # several lines
    binary = tmp_path / "bin.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    sources = {
        "binary": binary,
        "deep file": deep,
        "deep text": "[" * 100_000 + "]" * 100_000,
        "JSON text as a Path": Path(text),
        "a folder": tmp_path,
        "a NUL in the path": "a\0b.json",
        "bytes": text.encode(),
        "an array": "[1, 2]",
    }
    for case, source in sources.items():
        with pytest.raises(FinrollError) as info:
            LinearModel.from_json(source)
        msg = str(info.value)
        assert "\n" not in msg and len(msg) < 300 and "phi" not in msg, (case, msg)
    fifo = tmp_path / "lin.json"
    os.mkfifo(fifo)
    code = (
        "import sys\nfrom finroll.plant.linearize import LinearModel\n"
        "try:\n    LinearModel.from_json(sys.argv[1])\nexcept ValueError as e:\n    print(e)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0 and "FIFO" in done.stdout, done


def test_a_custom_ship_round_trips_as_custom(consistent):
    from finroll.plant.linearize import LinearModel

    lin = linearize(RollModel(preset("paper-consistent").replace(name="my ship")), Ts=0.5)
    again = LinearModel.from_json(lin.to_json())
    assert again.params_name == "custom"
    np.testing.assert_array_equal(again.A, lin.A)
