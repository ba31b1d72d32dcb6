"""Controller variants: the syntax is read, printed back equal, and every bad part is named."""

from __future__ import annotations

import pytest

from finroll.variant_runs import check_variant, check_variants
from finroll.variants import (
    Variant,
    VariantError,
    apply_settings,
    format_variant,
    format_variants,
    parse_variant,
    parse_variants,
)


def test_an_entry_is_a_controller_its_options_its_estimator_and_a_label() -> None:
    v = parse_variant("mpc-qp+kf=mpc-qp[wave_estimate=true;estimator=kalman;rho=0.1]")
    assert v == Variant("mpc-qp", (("rho", 0.1), ("wave_estimate", True)), "kalman", "mpc-qp+kf")
    assert v.name == "mpc-qp+kf"
    assert v.settings == {"estimator": "kalman", "rho": 0.1, "wave_estimate": True}
    plain = parse_variant("lqr")
    assert plain == Variant("lqr") and plain.name == "lqr" and format_variant(plain) == "lqr"
    # without a label, the run is labelled by the entry as printed (settings in a fixed order)
    unlabelled = parse_variant("phase-lead[roll_sat_deg=0.5;omega=sea]")
    assert unlabelled.name == "phase-lead[omega=sea;roll_sat_deg=0.5]"
    assert format_variant(unlabelled) == unlabelled.name


@pytest.mark.parametrize(
    "text",
    [
        "mpc-qp",
        "mpc-qp[N=30]",
        "mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true]",
        "pl-nat=phase-lead[omega=natural]",
        "phase-lead[omega=0.52]",
        "x=mpc-qp[weights={Q = [1, 0.1, 0.1], R = 0.01}]",
        'pkg.mod:Ctrl[text="a, b; c]"]',
        "lqr[estimator=kalman;wave_estimate=true]",
        "pid[gain_scale=1e-06]",
    ],
)
def test_printing_reads_back_equal(text: str) -> None:
    v = parse_variant(text)
    assert parse_variant(format_variant(v)) == v
    assert format_variant(parse_variant(format_variant(v))) == format_variant(v)


def test_a_list_splits_at_commas_outside_brackets_and_quotes() -> None:
    vs = parse_variants('lqr, a=mpc-qp[weights={Q = [1, 0, 0], R = 1}], b=pid[text="x,y"]')
    assert [v.name for v in vs] == ["lqr", "a", "b"]
    assert vs[1].options_dict["weights"] == {"Q": [1, 0, 0], "R": 1}
    assert vs[2].options_dict["text"] == "x,y"
    assert parse_variants(format_variants(vs)) == vs
    # values: TOML first, a bare word as text
    v = parse_variant("p=phase-lead[omega=sea;lead_deg=40;u_max=0.3;flag=false]")
    assert v.options_dict == {"omega": "sea", "lead_deg": 40, "u_max": 0.3, "flag": False}


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("", "give at least one controller"),
        ("mpc-qp[N=3", "not closed"),
        ("mpc-qp[N=3]]", "unmatched ']'"),
        ("mpc-qp]", "unmatched ']' at character 7"),
        ("mpc-qp[N=3]x", "must end the entry with ']'"),
        ("mpc-qp[]", "empty []"),
        ("mpc-qp[N]", "setting 'N' is not KEY=VALUE"),
        ("mpc-qp[N=]", "--controllers 'mpc-qp[N=]': N: no value after '='"),
        ("mpc-qp[N=3;N=4]", "N is set twice"),
        ("mpc-qp[2x=3]", "'2x' is not an option name"),
        ("mpc-qp[omega=a b]", "omega: 'a b' is neither a TOML value"),
        ("mpc-qp[estimator=3]", "give an estimator name"),
        ('mpc-qp[s="open]', "unclosed quote"),
        ("a b=mpc-qp", "label 'a b' contains ' '"),
        ("=mpc-qp", "empty label"),
        ("x=", "no controller name"),
        ("x" * 61 + "=lqr", "longer than 60 characters"),
        ("lqr,lqr", "two entries are labelled 'lqr'"),
        ("a=lqr,a=pid", "two entries are labelled 'a'"),
    ],
)
def test_a_bad_entry_is_one_line_naming_its_bad_part(text: str, says: str) -> None:
    with pytest.raises(VariantError) as info:
        parse_variants(text)
    message = str(info.value)
    assert says in message and "\n" not in message
    assert message.startswith("--controllers")


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("mpcqp", "unknown controller 'mpcqp'; did you mean 'mpc-qp'"),
        ("mpc-qp[NN=3]", "unknown option of controller 'mpc-qp' 'NN'; did you mean 'N'?"),
        ("mpc-qp[N=0]", "N = 0 samples is not allowed: must be an integer >= 1"),
        ("mpc-qp[estimator=kalmann]", "unknown estimator 'kalmann'; did you mean 'kalman'?"),
        ("pl=phase-lead[omega=peak]", "omega = 'peak' is not allowed"),
        ("lqr[wave_estimate=yes]", "wave_estimate"),
    ],
)
def test_every_name_and_value_is_checked_before_anything_runs(text: str, says: str) -> None:
    with pytest.raises(VariantError) as info:
        check_variants(parse_variants(text))
    assert says in str(info.value) and "\n" not in str(info.value)
    assert repr(format_variant(parse_variant(text))) in str(info.value)  # the entry is quoted


def test_good_entries_pass_the_check() -> None:
    for text in (
        "mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true;N=30]",
        "lqr+kf=lqr[estimator=kalman;wave_estimate=true]",
        "pl=phase-lead[omega=sea]",
    ):
        v = parse_variant(text)
        assert check_variant(v) is v


def test_set_changes_one_option_of_one_label() -> None:
    vs = parse_variants("mpc-qp,kf=mpc-qp[estimator=kalman],lqr")
    out = apply_settings(vs, ["mpc-qp.N=30", "kf.wave_estimate=true", "lqr.estimator=kalman"])
    assert out[0] == Variant("mpc-qp", (("N", 30),), None, "mpc-qp")
    assert out[1] == Variant("mpc-qp", (("wave_estimate", True),), "kalman", "kf")
    assert out[2].estimator == "kalman" and out[2].name == "lqr"
    assert [v.name for v in out] == ["mpc-qp", "kf", "lqr"]  # the labels stay
    for bad, says in (
        ("N=30", "expected LABEL.OPTION=VALUE"),
        ("mpc.N=30", "no controller labelled 'mpc' in this run (mpc-qp, kf, lqr)"),
        ("mpc-qp.N", "expected LABEL.OPTION=VALUE"),
        ("mpc-qp.2=1", "'2' is not an option name"),
        ("mpc-qp.estimator=1", "give an estimator name"),
    ):
        with pytest.raises(VariantError, match=None) as info:
            apply_settings(vs, [bad])
        assert says in str(info.value), (bad, str(info.value))
    with pytest.raises(VariantError, match="N = 0"):
        check_variants(apply_settings(vs, ["mpc-qp.N=0"]))
