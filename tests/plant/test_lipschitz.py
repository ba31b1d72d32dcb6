"""The Lipschitz bound W holds on fresh samples of its region, checked independently."""

from __future__ import annotations

import numpy as np
import pytest

from finroll.errors import ParameterError
from finroll.plant.linearize import linearize
from finroll.plant.lipschitz import LipschitzBound, Region, lipschitz_bound, remainder
from finroll.plant.model import RollModel
from finroll.plant.params import preset


@pytest.mark.parametrize("name", ["paper-printed", "paper-consistent"])
def test_bound_holds_on_100k_fresh_samples(name):
    model = RollModel(preset(name))
    region = Region()
    bound = lipschitz_bound(model, region)  # defaults: 20,000 + 16 corners + 256 axis points
    assert (bound.n_fit, bound.n_verify, bound.Ts) == (20_272, 100_000, 0.5)
    assert bound.margin >= 1.0 and bound.margin_w >= 1.0  # derived, module docstring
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
    # half the points have each coordinate on a face with probability 1/2, and then a
    # quarter of all points each coordinate at 0 with probability 1/2: 1/4 (1 - 1/8) of
    # all coordinates lie on the faces and 1/8 at 0 (binomial std 0.2 %); the uniform half
    # has no coordinate on a face
    on_face = np.abs(z) == r.upper
    assert np.mean(on_face) == pytest.approx(0.25 * (1 - 0.125), abs=0.01)
    assert np.mean(z == 0.0) == pytest.approx(0.125, abs=0.01)
    assert not on_face[20_000:].any()
    # the calibration sampler: uniform in the box with coordinates at 0, never all of them
    zs = r.sample_subspaces(40_000, np.random.default_rng(1))
    assert np.all(np.abs(zs) < r.upper) and np.all(np.any(zs != 0.0, axis=1))
    assert np.mean(zs == 0.0) == pytest.approx(0.5 - 1 / 64, abs=0.01)  # an all-0 row keeps 1
    axis = r.axis_points()
    assert axis.shape == (256, 4) and np.all(np.count_nonzero(axis, axis=1) == 1)
    assert np.all(np.abs(axis).max(axis=0) == r.upper)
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
    assert (b1.n_fit, b1.n_verify, b1.margin, b1.Ts) == (2272, 2000, 1.0, 0.5)  # axes, corners
    # the fit is the documented LP on the same samples, checked without the scaled solver:
    # every sample is within the bound (to the solver's tolerance), and no weight can be
    # lowered: dropping each v_j by 1 % breaks some sample, so the corner bound is least
    region = b1.region
    z = np.vstack(
        [region.axis_points(), region.corners(), region.sample(2000, np.random.default_rng(3))]
    )
    r2 = np.sum(remainder(model, 0.5, z) ** 2, axis=1)
    v = np.diag(b1.W) ** 2
    assert np.max(r2 / np.maximum((z**2) @ v, 1e-300)) <= 1 + 1e-6
    for j in range(4):
        lower = v.copy()
        lower[j] *= 0.99
        assert np.max(r2 / np.maximum((z**2) @ lower, 1e-300)) > 1.0, j
    # the verification, recomputed from fresh samples of seed + 1
    zv = b1.region.sample(2000, np.random.default_rng(4))
    rv2 = np.sum(remainder(model, 0.5, zv) ** 2, axis=1)
    keep = rv2 > 0
    ratio_W = rv2[keep] / ((zv[keep] ** 2) @ np.diag(b1.W) ** 2)
    assert b1.worst_ratio_W == pytest.approx(np.max(ratio_W))
    assert b1.worst_ratio_w == pytest.approx(
        np.max(rv2[keep] / (b1.w**2 * np.sum(zv[keep] ** 2, axis=1)))
    )
    # the margin divides the worst ratios
    assert b2.worst_ratio_W == pytest.approx(b1.worst_ratio_W / 1.21, rel=1e-6)
    assert b2.worst_ratio_w == pytest.approx(b1.worst_ratio_w / 1.21, rel=1e-9)
    d = b2.to_dict()
    assert d["holds"] is b2.holds is (b2.worst_ratio_W <= 1.0 and b2.worst_ratio_w <= 1.0)
    assert d["W_diag"] == pytest.approx(np.diag(b2.W).tolist())
    assert d["region"] == b2.region.to_dict() and d["margin"] == d["margin_w"] == 1.21


# Issue 19, item 10: the margin is derived, so that a fit of 2000 samples holds its own check ----
@pytest.mark.parametrize("name", ["paper-printed", "paper-consistent"])
def test_a_fit_of_2000_samples_holds_on_120k_fresh_samples_for_every_seed(name):
    model = RollModel(preset(name))
    region = Region()
    # an independent check set: 60,000 of the sampler and 60,000 of the coordinate planes
    rng = np.random.default_rng(12345)
    z = np.vstack([region.sample(60_000, rng), region.sample_subspaces(60_000, rng)])
    lhs = np.sum(remainder(model, 0.5, z) ** 2, axis=1)
    nonzero = lhs > 0
    for seed in range(6):
        bound = lipschitz_bound(model, region, n_fit=2000, n_verify=20_000, seed=seed)
        assert bound.holds, (seed, bound.worst_ratio_W, bound.worst_ratio_w)
        W2 = np.diag(bound.W) ** 2
        assert np.all(lhs[nonzero] <= (z[nonzero] ** 2) @ W2), seed
        assert np.all(lhs <= bound.w**2 * np.sum(z**2, axis=1)), seed
        # a bound derived from its own samples, and not a vacuous one: at margin 1 the same
        # fit fails the check on some seeds (the 2000-sample fit is exact only on its own)
        assert 1.0 <= bound.margin < 4.0 and 1.0 <= bound.margin_w < 4.0


@pytest.mark.parametrize("exponent", [1.0, 2.0, 4.0])
def test_the_endpoint_bound_covers_the_supremum_99_times_in_100(exponent):
    """Simulated coverage on tails P(rho > 1 - t) = t^a (endpoint 1), a <= 4: at a = 4 the
    bound is exact (coverage 0.99), below it conservative; 2000 trials of 2000 samples give
    the frequency to +-0.9 % (4 binomial standard deviations)."""
    from finroll.plant.lipschitz import endpoint_bound

    rng = np.random.default_rng(7)
    trials = 2000
    rho = 1.0 - rng.random((trials, 2000)) ** (1.0 / exponent)
    covered = np.mean([endpoint_bound(r) >= 1.0 for r in rho])
    tol = 4 * np.sqrt(0.99 * 0.01 / trials)
    assert covered >= 0.99 - tol
    if exponent == 4.0:  # exact there: not a bound that covers by being huge
        assert covered <= 0.99 + tol
    assert endpoint_bound(np.ones(15)) == np.inf  # fewer than k = 16 values: no bound


def test_margin_1_shows_why_a_constant_margin_fails_small_fits():
    model = RollModel(preset("paper-printed"))
    worst = [
        lipschitz_bound(model, n_fit=2000, n_verify=20_000, seed=s, margin=1.0).worst_ratio_W
        for s in range(4)
    ]
    assert max(worst) > 1.05  # the former constant margin 1.05 does not cover a 2000 fit


def test_a_nan_weight_never_holds():
    bound = LipschitzBound(
        W=np.diag([np.nan, 1.0, 1.0, 1.0]),
        w=1.0,
        region=Region(),
        Ts=0.5,
        margin=1.0,
        n_fit=1,
        n_verify=1,
        worst_ratio_W=float("nan"),
        worst_ratio_w=0.5,
    )
    assert bound.holds is False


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
    """rmpc-sat's fit: the weights on alpha_m and u only what their axes alone need, the bound
    still holds on the fresh samples, and its value at the region's corner cannot be below the
    cheapest fit's."""
    params = preset("paper-printed")
    cheapest = lipschitz_bound(params, n_fit=20_000, n_verify=20_000)
    fin_free = lipschitz_bound(params, n_fit=20_000, n_verify=20_000, fin_cost=1e4)
    assert fin_free.holds
    corner = Region().upper
    # the fin terms fall to what the fin's axes alone need (the fit's axis points), a
    # negligible share of the bound at the corner, and never above the cheapest fit's
    fin_share = np.sum((np.diag(fin_free.W)[2:] * corner[2:]) ** 2) / np.sum(
        (fin_free.W @ corner) ** 2
    )
    assert fin_share < 1e-3, fin_share
    assert np.all(np.diag(fin_free.W)[2:] <= np.diag(cheapest.W)[2:] * (1 + 1e-9))
    assert np.sum((fin_free.W @ corner) ** 2) >= np.sum((cheapest.W @ corner) ** 2) * (1 - 1e-9)
    with pytest.raises(ParameterError, match="fin_cost"):
        lipschitz_bound(params, fin_cost=0.5)
