"""Progress bars on stderr (tqdm), each labelled with what it runs, silent off a terminal.

One helper for every long job: the sweep's runs (:mod:`finroll.sweep.progress`, so each
campaign of ``finroll at-sea`` under its own name), the steps of each controller of
``finroll run`` and ``finroll compare``, the stages of ``finroll reproduce``. When stderr is
not a terminal (a log file, a pipe, CI) nothing is drawn: the command's own summary on stdout
says what was done.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TextIO

from tqdm import tqdm

__all__ = ["StageBar", "bar", "is_terminal", "notebook_reporter", "step_reporter"]


def is_terminal(stream: TextIO | None = None) -> bool:
    """True when ``stream`` (default stderr) is an interactive terminal."""
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def bar(
    total: int,
    label: str,
    *,
    unit: str = "run",
    initial: int = 0,
    enabled: bool = True,
    stream: TextIO | None = None,
) -> tqdm:
    """A tqdm bar ``label: 3/10 run [..., ETA]``, disabled unless ``stream`` is a terminal.

    Parameters
    ----------
    total : int
        Units of work in the job.
    label : str
        What the bar counts (a campaign, a controller, a study): its description.
    unit : str
        The unit counted ("run", "step", "stage").
    initial : int
        Units already done (a resumed campaign); the rate counts only the new ones.
    enabled : bool
        False: a disabled bar (``update`` and ``close`` do nothing).
    stream : file, optional
        Default ``sys.stderr``.
    """
    stream = sys.stderr if stream is None else stream
    return tqdm(
        total=total,
        initial=initial,
        desc=label,
        unit=unit,
        file=stream,
        disable=not (enabled and is_terminal(stream)),
        dynamic_ncols=True,
        smoothing=0.1,
        leave=True,
    )


# No monitor thread: a bar is refreshed by its own updates, and a thread still running while
# the interpreter shuts down next to CasADi's and pyarrow's native threads can abort the exit.
tqdm.monitor_interval = 0


def step_reporter(stream: TextIO | None = None) -> Callable[[str, int, int], None]:
    """``progress(label, done, total)`` for :func:`~finroll.simulation.comparison.run_comparison`:
    one bar of simulated steps per controller, labelled with its name, closed when done."""
    bars: dict[str, tqdm] = {}

    def show(label: str, done: int, total: int) -> None:
        b = bars.get(label)
        if b is None:
            b = bars[label] = bar(total, label, unit="step", stream=stream)
        b.update(done - b.n)
        if done >= total:
            b.close()

    return show


def notebook_reporter() -> Callable[[str, int, int], None]:
    """:func:`step_reporter` for notebooks: ``tqdm.auto`` bars (a widget in Jupyter, text in
    a terminal or a log), drawn wherever the output goes; what ``run_comparison(...,
    progress=True)`` uses."""
    from tqdm.auto import tqdm as auto_tqdm

    bars: dict[str, Any] = {}

    def show(label: str, done: int, total: int) -> None:
        b = bars.get(label)
        if b is None:
            b = bars[label] = auto_tqdm(total=total, desc=label, unit="step", leave=True)
        b.update(done - b.n)
        if done >= total:
            b.close()

    return show


class StageBar:
    """A bar of named stages: ``say(text)`` closes the stage before and starts ``text``.

    Use as a context manager; leaving it counts the last stage done.
    """

    def __init__(self, total: int, label: str, stream: TextIO | None = None) -> None:
        self._bar = bar(total, label, unit="stage", stream=stream)
        self._started = False

    def __call__(self, text: str) -> None:
        if self._started:
            self._bar.update()
        self._started = True
        self._bar.set_postfix_str(text)

    def __enter__(self) -> StageBar:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._started and exc[0] is None:
            self._bar.update()
        self._bar.close()
