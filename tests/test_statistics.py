"""Means over seeds with their standard error, and paired differences, against hand sums."""

from __future__ import annotations

import math

import pytest

from finroll.statistics import WIN_SE, mean_se, paired_difference


def test_mean_and_standard_error_by_hand() -> None:
    # 10, 12, 11: mean 11, deviations -1, 1, 0, s^2 = 2 / 2 = 1, SE = 1 / sqrt(3)
    m = mean_se([10.0, 12.0, 11.0])
    assert m.mean == pytest.approx(11.0, rel=1e-15)
    assert m.se == pytest.approx(1.0 / math.sqrt(3.0), rel=1e-15)
    assert m.n == 3
    assert m.text() == "11.00 ± 0.58"
    one = mean_se([4.0])
    assert one.mean == 4.0 and math.isnan(one.se) and one.text() == "4.00"
    assert mean_se([]).n == 0 and mean_se([]).text() == "–"
    with pytest.raises(ValueError, match="finite"):
        mean_se([1.0, math.nan])


def test_paired_standard_error_by_hand_a_tie() -> None:
    # d = (1, 2, -0.5): mean 2.5/3; deviations 1/6, 7/6, -4/3; squares sum 19/6;
    # s^2 = 19/12; SE = sqrt(19/12 / 3) = 0.72648: 2 SE = 1.45 > 0.83, a tie
    a, b = [10.0, 12.0, 11.0], [9.0, 10.0, 11.5]
    d = paired_difference(a, b)
    assert d.mean == pytest.approx(2.5 / 3.0, rel=1e-14)
    assert d.se == pytest.approx(math.sqrt(19.0 / 12.0 / 3.0), rel=1e-14)
    assert d.n == 3 and d.verdict == "tie"
    assert d.text("pl", "mpc") == "+0.83 ± 0.73: tie"


def test_paired_standard_error_by_hand_a_win_the_unpaired_spread_would_hide() -> None:
    # d = (1, 1.5, 1.2): mean 3.7/3; deviations -0.7/3, 0.8/3, -0.1/3; squares sum 1.14/9;
    # s^2 = 0.57/9; SE = sqrt(0.57/27) = 0.14530: 1.23 > 2 SE = 0.29, a wins
    a, b = [10.0, 12.0, 11.0], [9.0, 10.5, 9.8]
    d = paired_difference(a, b)
    assert d.mean == pytest.approx(3.7 / 3.0, rel=1e-14)
    assert d.se == pytest.approx(math.sqrt(0.57 / 27.0), rel=1e-12)
    assert d.verdict == "a" and d.mean > WIN_SE * d.se
    assert paired_difference(b, a).verdict == "b"
    # unpaired, the seed-to-seed spread (SE of each mean 0.58 and 0.44) would call it a tie
    unpaired_se = math.hypot(mean_se(a).se, mean_se(b).se)
    assert d.mean < WIN_SE * unpaired_se


def test_paired_by_seed_mapping_and_degenerate_cases() -> None:
    a = {11: 5.0, 12: 6.0, 13: 7.0, 14: 1.0}
    b = {13: 6.0, 12: 5.5, 11: 4.0}  # seed 14 is only in a: left out
    d = paired_difference(a, b)
    assert d.n == 3 and d.mean == pytest.approx((1.0 + 0.5 + 1.0) / 3.0, rel=1e-14)
    same = paired_difference([1.0, 2.0], [1.0, 2.0])
    assert same.mean == 0.0 and same.se == 0.0 and same.verdict == "tie"
    shift = paired_difference([2.0, 3.0], [1.0, 2.0])  # no spread at all: a win
    assert shift.se == 0.0 and shift.verdict == "a"
    single = paired_difference([2.0], [1.0])
    assert single.verdict == "no verdict" and math.isnan(single.se)
    with pytest.raises(ValueError, match="one per seed"):
        paired_difference([1.0, 2.0], [1.0])
