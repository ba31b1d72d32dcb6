"""Numerical warnings of a run, recorded where they arise and reported with its outcome.

A stiff or diverging plant makes numpy and SciPy warn (``RuntimeWarning: invalid value
encountered in cast`` from a Riccati solver, ``divide by zero encountered in log`` from a pole
of a non-finite model). Printed to stderr, such lines land beside finroll's one-line
messages and say nothing of which run they came from. :class:`NumericalWarnings` records
the ``RuntimeWarning`` raised inside its block instead; the runner adds them to the run's
error (a build that failed) or to its notes (``"numerical warnings"``), so they are
reported with the run they belong to, in ``finroll run``'s JSON and in a sweep row's
``notes``. Warnings of other categories are passed on as they would have been.

``warnings.catch_warnings`` changes the process's warning state: one block at a time per
process (the runner is not used from several threads at once; a Dask worker with several
threads may file a warning under a neighbouring run).
"""

from __future__ import annotations

import os
import warnings
from types import TracebackType

__all__ = ["NumericalWarnings"]

#: Distinct warnings quoted in full; the rest are counted.
_SHOWN = 3


class NumericalWarnings:
    """``with NumericalWarnings() as seen:`` records the RuntimeWarnings of the block.

    ``seen.text()`` is ``""`` without any, else one line: each distinct warning with the
    file and line it came from.
    """

    def __init__(self) -> None:
        self.messages: list[str] = []
        self._catcher: warnings.catch_warnings | None = None
        self._caught: list[warnings.WarningMessage] = []

    def __enter__(self) -> NumericalWarnings:
        self._catcher = warnings.catch_warnings(record=True)
        caught = self._catcher.__enter__()  # the list the block's warnings go to
        self._caught = caught if caught is not None else []
        warnings.simplefilter("default", RuntimeWarning)  # once per place: bounded memory
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        assert self._catcher is not None
        self._catcher.__exit__(kind, exc, tb)
        for w in self._caught:
            if issubclass(w.category, RuntimeWarning):
                where = f"{os.path.basename(w.filename)}:{w.lineno}"
                text = " ".join(f"{w.category.__name__}: {w.message} ({where})".split())
                if text not in self.messages:
                    self.messages.append(text)
            else:  # not numerical: shown as it would have been
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    def text(self) -> str:
        """The distinct warnings in one line (``""`` when there were none)."""
        shown = "; ".join(self.messages[:_SHOWN])
        more = len(self.messages) - _SHOWN
        return shown + (f"; and {more} more" if more > 0 else "")

    def suffix(self) -> str:
        """``" (numerical warnings: ...)"`` for an error message, ``""`` without any."""
        return f" (numerical warnings: {self.text()})" if self.messages else ""

    def add_to(self, notes: dict[str, str]) -> None:
        """Add ``"numerical warnings"`` to a run's notes, when there were any."""
        if self.messages:
            notes["numerical warnings"] = self.text()
