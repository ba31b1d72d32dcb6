"""Statistics over wave seeds: a mean with its standard error, and paired differences.

Irregular-sea figures are means over a few wave seeds (realisations of the same sea), so each
one carries its standard error over the seeds, ``SE = s / sqrt(n)`` with ``s`` the sample
standard deviation (ddof 1). Two formulations run on the same seeds are compared *paired*:
the difference is taken seed by seed, ``d_i = a_i - b_i``, and its mean is judged against
the standard error of those differences (the wave realisation moves both runs alike, so
pairing removes most of the seed-to-seed spread). A difference is a win only when
``|mean d| > 2 SE(d)`` (about a 95 % two-sided level for a normal mean; with 3 seeds a
Student-t test would ask for 4.3 SE, so 2 SE is a screen, not a proof); otherwise the two are
tied. With one seed there is no standard error and no verdict.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "WIN_SE",
    "MeanSE",
    "PairedDifference",
    "mean_se",
    "paired_difference",
]

#: A paired difference is a win when its mean exceeds this many standard errors.
WIN_SE = 2.0


@dataclass(frozen=True)
class MeanSE:
    """A mean over seeds and its standard error.

    Attributes
    ----------
    mean : float
        NaN for no values.
    se : float
        ``std(values, ddof=1) / sqrt(n)``; NaN for fewer than 2 values.
    n : int
        Number of values.
    """

    mean: float
    se: float
    n: int

    def text(self, digits: int = 2) -> str:
        """``"12.34 ± 0.56"`` (the mean alone without a standard error, ``"–"`` without one)."""
        if not math.isfinite(self.mean):
            return "–"
        if not math.isfinite(self.se):
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} ± {self.se:.{digits}f}"


def _finite(values: Sequence[float]) -> np.ndarray:
    arr = np.asarray([float(v) for v in values], dtype=float)
    if arr.size and not np.all(np.isfinite(arr)):
        raise ValueError(f"a mean over seeds needs finite values, got {arr.tolist()}")
    return arr


def mean_se(values: Sequence[float]) -> MeanSE:
    """The mean of ``values`` and its standard error (sample std, ddof 1, over sqrt(n)).

    Raises
    ------
    ValueError
        For a NaN or infinite value (a run that did not end ok has no figure to average).
    """
    arr = _finite(values)
    n = int(arr.size)
    if n == 0:
        return MeanSE(math.nan, math.nan, 0)
    se = float(np.std(arr, ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    return MeanSE(float(np.mean(arr)), se, n)


@dataclass(frozen=True)
class PairedDifference:
    """``a - b`` paired over seeds, with its standard error and the verdict.

    Attributes
    ----------
    mean, se : float
        Mean of the per-seed differences and its standard error (NaN with one seed).
    n : int
        Number of seeds both have.
    verdict : {"a", "b", "tie", "no verdict"}
        ``"a"`` when ``mean > WIN_SE * se`` (a is larger), ``"b"`` when ``mean < -WIN_SE *
        se``, ``"tie"`` otherwise; ``"no verdict"`` with fewer than two seeds.
    """

    mean: float
    se: float
    n: int
    verdict: str

    def text(self, a: str = "a", b: str = "b", digits: int = 2) -> str:
        """``"+1.23 ± 0.40: a"``, ``"-0.10 ± 0.30: tie"`` (the winner's name after the colon)."""
        if self.n == 0:
            return "–"
        head = f"{self.mean:+.{digits}f}"
        if math.isfinite(self.se):
            head += f" ± {self.se:.{digits}f}"
        who = {"a": a, "b": b}.get(self.verdict, self.verdict)
        return f"{head}: {who}"


def paired_difference(
    a: Mapping[Any, float] | Sequence[float], b: Mapping[Any, float] | Sequence[float]
) -> PairedDifference:
    """``a - b`` paired seed by seed (mappings: over the seeds both have; sequences: by index).

    ``se = std(d, ddof=1) / sqrt(n)``; a win needs ``|mean| > WIN_SE * se`` (a difference
    with zero spread wins when it is not zero). See the module docstring.

    Raises
    ------
    ValueError
        For sequences of different lengths, or a NaN or infinite value.
    """
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        seeds = [s for s in a if s in b]
        d = _finite([a[s] for s in seeds]) - _finite([b[s] for s in seeds])
    elif not isinstance(a, Mapping) and not isinstance(b, Mapping):
        if len(a) != len(b):
            raise ValueError(f"paired values need one per seed on both sides: {len(a)} != {len(b)}")
        d = _finite(a) - _finite(b)
    else:
        raise TypeError("pair two mappings seed -> value, or two sequences")
    stats = mean_se(d.tolist())
    if stats.n < 2:
        return PairedDifference(stats.mean, stats.se, stats.n, "no verdict")
    if stats.mean > WIN_SE * stats.se:
        verdict = "a"
    elif stats.mean < -WIN_SE * stats.se:
        verdict = "b"
    else:
        verdict = "tie"
    return PairedDifference(stats.mean, stats.se, stats.n, verdict)
