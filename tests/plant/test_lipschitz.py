"""The Lipschitz bound W holds on fresh samples of its region, checked independently."""

from __future__ import annotations

import numpy as np
import pytest

from finroll.errors import ParameterError
from finroll.plant.linearize import linearize
from finroll.plant.lipschitz import Region, lipschitz_bound
from finroll.plant.model import RollModel
from finroll.plant.params import preset


@pytest.mark.parametrize("name", ["paper-printed", "paper-consistent"])
def test_bound_holds_on_100k_fresh_samples(name):
    model = RollModel(preset(name))
    region = Region()
    bound = lipschitz_bound(model, region, n_fit=20_000, n_verify=1_000)
    # independent check: our own 100,000 samples, our own remainder from F, A and B
    rng = np.random.default_rng(12345)
    z = rng.uniform(-1, 1, size=(100_000, 4)) * region.upper
    lin = linearize(model, Ts=0.5)
    F = model.discrete(0.5).map(z.shape[0])
    x_next = np.asarray(F(z[:, :3].T, z[:, 3:].T, np.zeros((1, z.shape[0])))).T
    f_tilde = x_next - z[:, :3] @ lin.A.T - z[:, 3:] @ lin.B.T
    lhs = np.sum(f_tilde**2, axis=1)
    W2 = np.diag(bound.W) ** 2
    assert np.all(lhs <= (z**2) @ W2)
    assert np.all(lhs <= bound.w**2 * np.sum(z**2, axis=1))
    # and the bound is not vacuous: the worst sample uses more than half of it
    assert np.max(lhs / ((z**2) @ W2)) > 0.5


def test_remainder_vanishes_for_a_linear_plant():
    lin_plant = preset("paper-consistent", c3=0.0, c5=0.0, kpp=0.0, lift_slope=1e-9)
    bound = lipschitz_bound(lin_plant, Region(phi_max=0.1), n_fit=2000, n_verify=2000)
    assert bound.w < 1e-9


def test_region_is_validated():
    with pytest.raises(ParameterError, match=r"region\.p_max"):
        Region(p_max=-1.0)
    with pytest.raises(ParameterError, match="margin"):
        lipschitz_bound(preset("paper-printed"), margin=0.5, n_fit=10, n_verify=10)
