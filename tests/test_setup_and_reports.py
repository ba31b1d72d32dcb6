"""Set-up, command line and the at-sea report's record lengths (issue 16 items 3 and 5).

The record-length formula of :mod:`finroll.studies.record` is checked against an
independent Monte Carlo: many records of a lightly damped oscillator driven by white noise,
whose RMS spread must match ``1 / sqrt(4 zeta wn T)``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from finroll import __version__
from finroll.cli.main import main
from finroll.studies.record import periods_needed, record_needed_s, rms_relative_se

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_exactly_the_readme_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = re.findall(r"```bash\n(.*?)\n```", readme, re.S)
    test_command = next(c for c in commands if "pytest" in c)
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    # the data extra is installed, so the importorskip tests run in CI
    assert ci == test_command and re.search(r'"\.\[[a-z,]*\bdata\b[a-z,]*\]"', ci)
    assert "python -m venv .venv" in readme


def test_quick_start_names_the_preset_it_compares_on_and_no_sys():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    quick = readme.split("## Quick start", 1)[1].split("## ", 1)[0]
    assert not re.search(r"^\s*sys\s*=", quick, re.M)
    from finroll.scenario import load_scenario

    printed = load_scenario("paper").plant.preset
    assert f'"paper" scenario runs on the {printed} preset' in quick.replace("\n# ", " ")


def test_version_and_help_with_defaults(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"finroll {__version__}"
    assert main(["linearize", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--preset {paper-printed,paper-consistent,paper-consistent-fins4," in text
    assert "(default: paper-consistent)" in text and "(default: 0.5)" in text
    assert main(["at-sea", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 5)" in text and "(default: 1800.0)" in text
    assert "(default: None)" not in text  # no default shown where there is none


def test_at_sea_announces_runs_and_cost_before_running(tmp_path, capsys):
    flags = {"--controllers": "pid", "--seeds": "2", "--duration": "40", "--samples": "2"}
    args = [a for kv in flags.items() for a in kv]
    more = ["--studies", "at-sea,robustness", "--workers", "0", "--no-progress"]
    code = main(["at-sea", "--out", str(tmp_path / "r"), *args, *more])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    # 4 sea states x 2 seeds x 1 controller; 2 truth plants x 1 controller
    assert out[0].startswith("finroll at-sea: 10 runs (at-sea 8, robustness 2) of 40 s")
    # issue 25: start-up and the report are counted, so a short study is not "0 s"
    found = re.search(r"estimated (\d+) s on 1 worker, of which (\d+) s start-up", out[0])
    assert found and int(found[1]) >= int(found[2]) >= 1
    report = (tmp_path / "r" / "report.md").read_text()
    assert "| 2 seeds × 30 s |" in report and "| 2 plants × 30 s |" in report
    assert report.count("Warning: these records are too short") == 2


def _rms_spread(zeta: float, wn: float, record_s: float, n: int, rng) -> float:
    """Relative std of the RMS over n records of a white-noise-driven roll mode."""
    dt = 0.25
    sys_c = signal.lti([1.0], [1.0, 2 * zeta * wn, wn**2])
    num, den, _ = signal.cont2discrete((sys_c.num, sys_c.den), dt, method="bilinear")
    warm = int(20 / (zeta * wn) / dt)  # forget the start: 20 decay times
    steps = int(record_s / dt)
    noise = rng.standard_normal((n, warm + steps))
    x = signal.lfilter(np.ravel(num), den, noise, axis=1)[:, warm:]
    rms = np.sqrt(np.mean(x**2, axis=1))
    return float(rms.std(ddof=1) / rms.mean())


@pytest.mark.parametrize(("zeta", "record_s"), [(0.127, 1680.0), (0.05, 600.0)])
def test_rms_standard_error_matches_a_monte_carlo(zeta, record_s):
    wn = 0.419
    got = _rms_spread(zeta, wn, record_s, 400, np.random.default_rng(7))
    want = rms_relative_se(record_s, wn, zeta)
    # 400 records: the spread itself is known to about 1/sqrt(2 * 400) = 3.5 %; allow 4 sigma
    assert got == pytest.approx(want, rel=0.15)
    assert rms_relative_se(record_s, wn, zeta, records=4) == pytest.approx(want / 2)


def test_record_needed_is_the_inverse():
    wn, zeta = 0.419, 0.127
    need = record_needed_s(wn, zeta, 0.05)
    assert rms_relative_se(need, wn, zeta) == pytest.approx(0.05, rel=1e-12)
    assert need == pytest.approx(periods_needed(zeta, 0.05) * 2 * math.pi / wn)


def test_sweep_summary_plot_draws_into_given_axes():
    from matplotlib.figure import Figure

    from finroll.sweep.summary import plot_summary, summarize

    rows = [
        {
            "controller": c,
            "Hs_m": hs,
            "Tp_s": 9.0,
            "heading_deg": 90.0,
            "speed_kn": 18.0,
            "seed": k,
            "status": "ok",
            "rms_roll_ss_deg": 1.0 + hs + k,
            "roll_reduction_pct": 10.0,
        }
        for c in ("passive", "pid")
        for hs in (2.0, 5.0)
        for k in (1, 2)
    ]
    axes = Figure().subplots(1, 2)
    assert list(plot_summary(summarize(rows), axes=axes)) == list(axes)
    means = sorted(float(y) for y in axes[0].lines[0].get_ydata())
    assert means == [4.5, 7.5]  # mean of 1 + Hs + seed over seeds 1, 2
