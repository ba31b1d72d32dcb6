"""Issue 25 item 3: figures a reader can read, and commands that end with a human line.

The zoom window holds the passive run's largest roll; the roll spectrum integrates to the
roll variance (Parseval, the Welch estimate against ``np.var``); ``finroll compare`` ends with
a line of each run's roll reduction and ``finroll run`` prints one line, and JSON only when
asked (``--json -`` keeps stdout strict JSON).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.report.figures import plot_roll_spectrum, plot_time_series, zoom_window
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.simulation.spectrum import mean_frequency, roll_spectrum


@pytest.fixture(scope="module")
def short_ss5():
    return run_comparison(load_scenario("ss5").replace(duration=300.0, transient=60.0), ["pid"])


def test_the_zoom_window_holds_the_largest_passive_roll(short_ss5):
    ref = short_ss5.reference
    t0, t1 = zoom_window(ref, span=120.0)
    assert t1 - t0 == pytest.approx(120.0) and ref.t[0] <= t0 and t1 <= ref.t[-1]
    after = ref.t >= 60.0
    t_peak = ref.t[after][np.argmax(np.abs(ref.x[after, 0]))]
    assert t0 <= t_peak <= t1
    fig = plot_time_series({"passive": ref}, window=(t0, t1))
    line = fig.axes[0].get_lines()[0]
    assert line.get_xdata().min() >= t0 and line.get_xdata().max() <= t1


def test_the_roll_spectrum_integrates_to_the_variance():
    rng = np.random.default_rng(3)
    Ts, n = 0.5, 4096
    t = np.arange(n) * Ts
    x = 0.1 * np.sin(0.42 * t) + 0.02 * rng.standard_normal(n)
    omega, density = roll_spectrum(x, Ts)
    area = np.sum(density) * (omega[1] - omega[0])
    assert area == pytest.approx(np.var(x), rel=0.05)  # Welch's averaging bias, Hann window
    # two tones on bin centres: m1 / m0 is their power-weighted mean frequency
    df = 2 * np.pi / (256 * Ts)
    w1, w2 = 20 * df, 40 * df
    y = np.sin(w1 * t) + 0.5 * np.sin(w2 * t)
    assert mean_frequency(y, Ts) == pytest.approx((w1 + 0.25 * w2) / 1.25, rel=1e-3)


def test_the_spectrum_figure_has_a_curve_per_run(short_ss5):
    fig = plot_roll_spectrum(short_ss5.results())
    assert [ln.get_label() for ln in fig.axes[0].get_lines()] == ["passive", "pid"]


def test_compare_ends_with_a_summary_line(tmp_path, capsys):
    argv = ["compare", "--scenario", "paper", "--controllers", "pid,lqr", "--out", str(tmp_path)]
    assert main(argv) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    data = json.loads((tmp_path / "results.json").read_text())
    rr = {c["controller"]: c["metrics"]["roll_reduction_pct"] for c in data["controllers"]}
    assert last.startswith("finroll compare: paper (200 s): roll reduction ")
    assert f"pid {rr['pid']:.1f} %" in last and f"lqr {rr['lqr']:.1f} %" in last
    assert "at most 26.8 % possible" in last  # the regular-wave bound of the paper's ship
    names = {p.name for p in tmp_path.iterdir()}
    assert {"time_series_zoom.png", "roll_spectrum.png"} <= names


def test_run_prints_a_line_and_json_only_on_request(tmp_path, capsys):
    assert main(["run", "--scenario", "paper", "--controller", "lqr"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith("finroll run: lqr on paper (200 s): RMS roll")
    assert "{" not in out
    assert main(["run", "--scenario", "paper", "--controller", "lqr", "--json", "-"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # stdout is the JSON alone
    assert data["controller"] == "lqr" and "finroll run: lqr" in captured.err
    rr = data["metrics"]["roll_reduction_pct"]
    assert f"roll reduction {rr:.1f} %" in captured.err
