"""The Lipschitz bound W holds on fresh samples of its region, checked independently."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import optimize

from finroll.errors import ParameterError
from finroll.plant.linearize import linearize
from finroll.plant.lipschitz import LipschitzBound, Region, lipschitz_bound, remainder
from finroll.plant.model import RollModel
from finroll.plant.params import preset


@pytest.mark.parametrize("name", ["paper-printed", "paper-consistent"])
def test_bound_holds_on_100k_fresh_samples(name):
    model = RollModel(preset(name))
    region = Region()
    bound = lipschitz_bound(model, region)  # the defaults: 20,000 + 16 fit, 100,000 verify
    assert (bound.n_fit, bound.n_verify, bound.margin, bound.Ts) == (20_016, 100_000, 1.05, 0.5)
    assert bound.holds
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


def test_region_defaults_corners_and_sampler():
    r = Region()
    np.testing.assert_allclose(r.upper, np.radians([20.0, 10.0, 20.0, 20.0]), rtol=1e-15)
    corners = r.corners()
    assert corners.shape == (16, 4) and len({tuple(c) for c in corners}) == 16
    assert np.all(np.abs(corners) == r.upper)
    z = r.sample(40_000, np.random.default_rng(0))
    assert np.all(np.abs(z) <= r.upper)
    # half the points have each coordinate on a face with probability 1/2: 1/4 of all
    # coordinates lie on the faces (binomial std 0.2 %), none of the uniform half does
    on_face = np.abs(z) == r.upper
    assert np.mean(on_face) == pytest.approx(0.25, abs=0.01)
    assert not on_face[20_000:].any()
    assert r.to_dict() == {
        "phi_max_rad": r.phi_max,
        "p_max_rad_s": r.p_max,
        "alpha_m_max_rad": r.alpha_m_max,
        "u_max_rad": r.u_max,
    }
    with pytest.raises(ParameterError, match=r"region\.u_max"):
        Region(u_max=0.0)


def test_margin_scales_the_fit_and_the_verification_is_seed_plus_one():
    model = RollModel(preset("paper-printed"))
    kw = {"n_fit": 2000, "n_verify": 2000, "seed": 3}
    b1 = lipschitz_bound(model, margin=1.0, **kw)
    b2 = lipschitz_bound(model, margin=1.21, **kw)
    np.testing.assert_allclose(np.diag(b2.W), 1.1 * np.diag(b1.W), rtol=1e-6)
    assert b2.w == pytest.approx(1.1 * b1.w, rel=1e-12)
    assert (b1.n_fit, b1.n_verify, b1.margin, b1.Ts) == (2016, 2000, 1.0, 0.5)  # + 16 corners
    # the fit is the documented LP, solved here on the same samples: the least corner bound
    # sum_j w_j^2 z_max,j^2 with every sample's |f~|^2 below its z' W^2 z
    region = b1.region
    z = np.vstack([region.corners(), region.sample(2000, np.random.default_rng(3))])
    r2 = np.sum(remainder(model, 0.5, z) ** 2, axis=1)
    lp = optimize.linprog(region.upper**2, A_ub=-(z**2), b_ub=-r2, bounds=[(0, None)] * 4)
    assert np.sum(np.diag(b1.W) ** 2 * region.upper**2) == pytest.approx(lp.fun, rel=1e-7)
    # the verification, recomputed from fresh samples of seed + 1
    zv = b1.region.sample(2000, np.random.default_rng(4))
    rv2 = np.sum(remainder(model, 0.5, zv) ** 2, axis=1)
    assert b1.worst_ratio_W == pytest.approx(np.max(rv2 / ((zv**2) @ np.diag(b1.W) ** 2)))
    assert b1.worst_ratio_w == pytest.approx(np.max(rv2 / (b1.w**2 * np.sum(zv**2, axis=1))))
    # the margin divides the worst ratios (2000 fitting samples are too few for the bound to
    # hold: it is the 20,000 default that does, above)
    assert b2.worst_ratio_W == pytest.approx(b1.worst_ratio_W / 1.21, rel=1e-6)
    assert b2.worst_ratio_w == pytest.approx(b1.worst_ratio_w / 1.21, rel=1e-9)
    d = b2.to_dict()
    assert d["holds"] is b2.holds is (b2.worst_ratio_W <= 1.0 and b2.worst_ratio_w <= 1.0)
    assert d["W_diag"] == pytest.approx(np.diag(b2.W).tolist())
    assert d["region"] == b2.region.to_dict() and d["margin"] == 1.21


def test_remainder_is_the_map_minus_its_linear_part():
    model = RollModel(preset("paper-consistent"))
    z = np.array([[0.3, 0.1, -0.2, 0.25], [-0.1, -0.05, 0.3, -0.3], [0.0, 0.0, 0.0, 0.0]])
    lin = linearize(model, Ts=0.5)
    F = model.discrete(0.5)
    by_hand = [
        np.asarray(F(zi[:3], zi[3], 0.0)).ravel() - lin.A @ zi[:3] - lin.B[:, 0] * zi[3] for zi in z
    ]
    np.testing.assert_allclose(remainder(model, 0.5, z), by_hand, rtol=1e-12, atol=1e-15)
    assert np.all(remainder(model, 0.5, z)[2] == 0.0)


@pytest.mark.parametrize(
    ("ratio_W", "ratio_w", "holds"), [(1.0, 1.0, True), (1.05, 0.5, False), (0.5, 1.05, False)]
)
def test_holds_means_no_sample_past_either_bound(ratio_W, ratio_w, holds):
    bound = LipschitzBound(
        W=np.eye(4),
        w=1.0,
        region=Region(),
        Ts=0.5,
        margin=1.0,
        n_fit=1,
        n_verify=1,
        worst_ratio_W=ratio_W,
        worst_ratio_w=ratio_w,
    )
    assert bound.holds is holds and bound.to_dict()["holds"] is holds


def test_fin_cost_moves_the_fin_terms_onto_roll_and_roll_rate():
    """rmpc-sat's fit: no weight on alpha_m or u, the bound still holds on the fresh samples,
    and its value at the region's corner cannot be below the cheapest fit's."""
    params = preset("paper-printed")
    cheapest = lipschitz_bound(params, n_fit=20_000, n_verify=20_000)
    fin_free = lipschitz_bound(params, n_fit=20_000, n_verify=20_000, fin_cost=1e4)
    assert fin_free.holds
    assert fin_free.W[2, 2] <= 1e-6 and fin_free.W[3, 3] <= 1e-6
    corner = Region().upper
    assert np.sum((fin_free.W @ corner) ** 2) >= np.sum((cheapest.W @ corner) ** 2) * (1 - 1e-9)
    with pytest.raises(ParameterError, match="fin_cost"):
        lipschitz_bound(params, fin_cost=0.5)
