"""``finroll linearize --preset son-nomoto`` and ``finroll manoeuvre`` (issue 23)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from finroll.cli.main import main


def test_linearize_son_nomoto_mimo_with_poles_and_zeros(capsys):
    assert main(["linearize", "--preset", "son-nomoto"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["states"] == ["u", "v", "r", "x", "y", "psi", "p", "phi", "delta", "n"]
    assert data["inputs"] == ["delta_c", "n_c"]
    assert data["disturbances"] == ["Y_w", "K_w", "N_w"]
    A = np.array(data["A"])
    assert A.shape == (10, 10) and np.array(data["E"]).shape == (10, 3)
    poles = np.array(data["poles"]["real"]) + 1j * np.array(data["poles"]["imag"])
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(np.linalg.eigvals(A)))
    assert data["speed_m_s"] == pytest.approx(7.3296, abs=1e-4)
    assert data["rudder_to_roll_rhp_zero"] == pytest.approx(0.2026, abs=1e-4)
    assert data["roll_natural_frequency_rad_s"] == pytest.approx(0.2178, abs=1e-4)
    assert data["roll_damping_ratio"] == pytest.approx(0.0433, abs=1e-4)
    assert max(data["zeros"]["delta_c"]["phi"]["real"]) == data["rudder_to_roll_rhp_zero"]
    assert data["rudder_roll_limit"]["zero_rad_s"] == data["rudder_to_roll_rhp_zero"]


def test_linearize_son_nomoto_fins_discrete_at_another_rpm(capsys):
    args = ["linearize", "--preset", "son-nomoto-fins", "--rpm", "60", "--discrete"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["inputs"] == ["delta_c", "n_c", "alpha_c"] and data["Ts_s"] == 0.5
    assert data["shaft_rpm"] == pytest.approx(60.0)
    # z-plane: the rudder's RHP zero maps to exp(z Ts) > 1 (0.2026 rad/s at 70 rpm scales with
    # the speed); the fins have no zero on the positive real axis past 1 (their sampling
    # zeros lie on the negative axis)
    rudder = data["zeros"]["delta_c"]["phi"]["real"]
    assert any(1.08 < z < 1.11 for z in rudder)
    assert all(z <= 1.0 for z in data["zeros"]["alpha_c"]["phi"]["real"])


def test_linearize_rpm_errors(capsys):
    assert main(["linearize", "--preset", "paper-consistent", "--rpm", "70"]) == 2
    assert "--rpm" in capsys.readouterr().err
    assert main(["linearize", "--preset", "son-nomoto", "--rpm", "500"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rpm" in err[0] and "160" in err[0]


@pytest.mark.slow
def test_manoeuvre_zigzag_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "z.json", tmp_path / "z.png"
    args = ["manoeuvre", "--kind", "zigzag", "--rudder-deg", "10", "--json", str(out)]
    assert main([*args, "--plot", str(png)]) == 0
    data = json.loads(out.read_text())
    assert data["preset"] == "son-nomoto" and data["complete"] is True
    assert data["first_overshoot_deg"] == pytest.approx(3.4288, abs=1e-3)
    assert data["second_overshoot_deg"] == pytest.approx(4.6496, abs=1e-3)
    assert data["period_s"] == pytest.approx(188.21, abs=0.01)
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--kind", "zigzag", "--rudder-deg", "20"], ["rudder_deg", "10"]),
        (["--kind", "zigzag", "--preset", "paper-consistent"], ["son-nomoto"]),
        (["--kind", "turning-circle", "--rpm", "nan"], ["rpm"]),
        (["--kind", "spin"], ["--kind"]),
        (["--kind", "zigzag", "--switch-deg", "-1"], ["switch_deg"]),
    ],
)
def test_manoeuvre_usage_errors_are_one_line(argv, words, capsys):
    assert main(["manoeuvre", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(w in err[0] for w in words)
    assert "Traceback" not in err[0] and "internal error" not in err[0]


def test_the_check_tool_prints_the_published_comparison(tmp_path, capsys):
    from finroll.studies.son_nomoto_check import main as check

    assert check(["--json", str(tmp_path / "c.json")]) == 0
    text = capsys.readouterr().out
    assert "7.3296 m/s" in text and "| b' | v | delta | -0.002578 |" in text
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["model_at_rpm"]["rhp_zero_rad_s"] == pytest.approx(0.2026, abs=1e-4)
    assert data["published_at_7_m_s"]["rhp_zero_rad_s"] == pytest.approx(0.1855, abs=1e-4)
    assert data["fins"]["authority_heel_deg"] == pytest.approx(0.824, abs=1e-3)
    beam = [w for w in data["wave_rms"] if w["heading_deg"] == 90.0]
    assert all(w["rms_N_N_m"] < 1e-6 * w["rms_K_N_m"] for w in beam)  # no yaw in beam seas
