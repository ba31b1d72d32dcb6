"""Issue 25 item 10: ``run_comparison(..., progress=True)`` shows tqdm.auto bars (a widget
in Jupyter), one per run, each counting that run's simulated steps to its end."""

from __future__ import annotations

from typing import ClassVar

import tqdm.auto

from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison


class Recorder:
    made: ClassVar[list[Recorder]] = []

    def __init__(self, total, desc, unit, leave):
        self.total, self.desc, self.unit, self.n, self.closed = total, desc, unit, 0, False
        Recorder.made.append(self)

    def update(self, k):
        self.n += k

    def close(self):
        self.closed = True


def test_progress_true_draws_a_tqdm_auto_bar_per_run(monkeypatch):
    monkeypatch.setattr(tqdm.auto, "tqdm", Recorder)
    Recorder.made = []
    sc = load_scenario("paper").replace(duration=20.0, transient=5.0)
    cmp = run_comparison(sc, ["pid", "lqr"], progress=True)
    bars = {b.desc: b for b in Recorder.made}
    assert list(bars) == ["passive", "pid", "lqr"]
    for name, b in bars.items():
        steps = cmp.results()[name].n_steps
        assert b.total == steps == 40 and b.n == steps and b.closed and b.unit == "step"
    Recorder.made = []
    run_comparison(sc, ["pid"], progress=False)
    assert Recorder.made == []
