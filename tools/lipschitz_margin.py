"""How a fit of the Lipschitz bound holds on fresh samples, at margin 1 and at its own margin.

For each preset, each fit size and each seed, ``lipschitz_bound`` is fitted at margin 1 and
with the margin it derives (the default), and both are checked on the same 100,000 fresh
samples of the region (100,000 more of its coordinate planes): the largest ratio
``|f~|^2 / z'W'Wz`` (> 1: the bound fails there) and the derived margin. The figures of
``finroll.plant.lipschitz``'s docstring and of issue 19's note come from here.

Usage (with the development install; ``PYTHONPATH`` at another finroll's ``src`` measures
that one; about 4 s per fit on a free core)::

    python tools/lipschitz_margin.py                  # n_fit 2000 and 20000, seeds 0-5
    python tools/lipschitz_margin.py --n-fit 2000 --seeds 3
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from finroll.plant.lipschitz import Region, lipschitz_bound, remainder
from finroll.plant.model import RollModel
from finroll.plant.params import preset


def _worst(W: np.ndarray, z: np.ndarray, r2: np.ndarray) -> float:
    bound = (z**2) @ np.diag(W) ** 2
    keep = r2 > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.max(r2[keep] / bound[keep]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n-fit", type=int, nargs="+", default=[2000, 20000])
    parser.add_argument("--seeds", type=int, default=6, help="seeds 0 .. N-1")
    args = parser.parse_args(argv)
    region = Region()
    rng = np.random.default_rng(12345)
    parts = [region.sample(100_000, rng)]
    if hasattr(region, "sample_subspaces"):  # the coordinate planes, where they are sampled
        parts.append(region.sample_subspaces(100_000, rng))
    z = np.vstack(parts)
    print(f"{'preset':<17} {'n_fit':>6} {'seed':>4}  {'worst at margin 1':>17}  "
          f"{'margin':>7}  {'worst at margin':>15}")  # fmt: skip
    for name in ("paper-printed", "paper-consistent"):
        model = RollModel(preset(name))
        r2 = np.sum(remainder(model, 0.5, z) ** 2, axis=1)
        for n in args.n_fit:
            for seed in range(args.seeds):
                at_one = lipschitz_bound(model, region, n_fit=n, n_verify=16, seed=seed, margin=1.0)
                own = lipschitz_bound(model, region, n_fit=n, n_verify=16, seed=seed)
                first, second = _worst(at_one.W, z, r2), _worst(own.W, z, r2)
                print(f"{name:<17} {n:>6} {seed:>4}  {first:>17.4g}  {own.margin:>7.4f}  "
                      f"{second:>15.4f}", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
