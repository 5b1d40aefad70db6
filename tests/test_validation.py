"""The shared input checks: one rule per kind of value, one message format."""

from dataclasses import dataclass

import numpy as np
import pytest

from ergoloc.validation import (
    InvalidValue,
    check_array,
    check_bounded,
    check_box,
    check_choice,
    check_flag,
    check_generator,
    check_integer,
    check_interval,
    check_noise_rates,
    check_non_negative,
    check_number,
    check_positive,
    check_positive_array,
    check_probabilities,
    check_rate,
    check_settings,
    check_text,
    check_weights,
)


def test_valid_values_come_back_in_their_working_type():
    assert check_positive("dt", 0.1) == 0.1
    assert isinstance(check_positive("n", 3), float)
    assert check_non_negative("margin", 0) == 0.0
    assert check_number("t0", np.float64(-2.5)) == -2.5
    assert check_interval("alpha", 1.0, 0.0, 1.0, closed="right") == 1.0
    assert check_rate("fp", 0.0) == 0.0
    assert check_noise_rates(0.1, 0.2) == (0.1, 0.2)
    assert check_integer("seed", np.int64(4)) == 4
    assert check_choice("mode", "overlap", ("overlap", "collision")) == "overlap"
    assert check_flag("optimize", False) is False
    rng = np.random.default_rng(0)
    assert check_generator("rng", rng) is rng
    np.testing.assert_array_equal(check_array("x", [1, 2], (2,)), [1.0, 2.0])
    np.testing.assert_array_equal(check_array("p", np.zeros((4, 2)), (None, 2)), np.zeros((4, 2)))
    np.testing.assert_array_equal(check_positive_array("u_max", [1, 2]), [1.0, 2.0])
    lo, hi = check_box([0, 0], [1, 2])
    np.testing.assert_array_equal(hi, [1.0, 2.0])
    assert lo.dtype == float


@pytest.mark.parametrize("check, message", [
    (lambda: check_positive("dt", 0.0), r"^dt: must be > 0, got 0\.0$"),
    (lambda: check_positive("dt", np.nan), r"^dt: must be > 0, got nan$"),
    (lambda: check_positive("dt", "1"), r"^dt: must be > 0, got '1'$"),
    (lambda: check_positive("dt", True), r"^dt: must be > 0, got True$"),
    (lambda: check_positive("dt", np.inf), r"^dt: must be > 0, got inf$"),
    (lambda: check_positive("resume_timeout", 0.0, allow_inf=True),
     r"^resume_timeout: must be > 0 \(inf allowed\), got 0\.0$"),
    (lambda: check_positive("resume_timeout", np.nan, allow_inf=True),
     r"^resume_timeout: must be > 0 \(inf allowed\), got nan$"),
    (lambda: check_non_negative("margin", -1), r"^margin: must be >= 0, got -1$"),
    (lambda: check_number("t0", np.inf), r"^t0: must be finite, got inf$"),
    (lambda: check_interval("a", 1.0, 0.0, 1.0, closed="neither"),
     r"^a: must be in \(0, 1\), got 1\.0$"),
    (lambda: check_rate("false_positive", 1.0), r"^false_positive: must be in \[0, 1\), got"),
    (lambda: check_noise_rates(0.5, 0.5),
     r"^false_positive: must be < 1 - false_negative = 0\.5 .*, got 0\.5$"),
    (lambda: check_noise_rates(0.0, 1.0), r"^false_negative: must be in \[0, 1\)"),
    (lambda: check_integer("n", 2.0, 1), r"^n: must be an integer >= 1, got 2\.0$"),
    (lambda: check_integer("n", 0, 1), r"^n: must be an integer >= 1, got 0$"),
    (lambda: check_choice("mode", "sonar", ("overlap", "collision")),
     r"^mode: must be one of overlap, collision, got 'sonar'$"),
    (lambda: check_flag("optimize", "yes"), r"^optimize: must be true or false, got 'yes'$"),
    (lambda: check_flag("optimize", 1), r"^optimize: must be true or false, got 1$"),
    (lambda: check_generator("rng", 3), r"^rng: must be a numpy.random.Generator, got int$"),
    (lambda: check_text("cmd_topic", ""), r"^cmd_topic: must be a non-empty string, got ''$"),
    (lambda: check_text("cmd_topic", 3), r"^cmd_topic: must be a non-empty string, got 3$"),
    (lambda: check_array("x", [1, 2, 3], (2,)), r"^x: must have shape \(2,\), got shape \(3,\)$"),
    (lambda: check_array("x", [1, np.nan]), r"^x: must be finite, got \[1\.0, nan\]$"),
    (lambda: check_array("x", "a"), r"^x: must be a numeric array"),
    (lambda: check_positive_array("u_max", [1, 0]), r"^u_max: every entry must be > 0"),
    (lambda: check_box([0, 1], [1, 1]), r"^upper: must be > lower on every axis"),
    (lambda: check_box([0, 0], [1], names="bounds"), r"^bounds: must have as many"),
    (lambda: check_box([0, 0], [1, 1], names=("lo", "hi"), dim=3), r"^lo: must have shape \(3,\)"),
])
def test_bad_values_name_the_field_and_the_rule(check, message):
    with pytest.raises(ValueError, match=message):
        check()


def test_an_infinite_bound_is_allowed_only_when_asked():
    assert check_positive("resume_timeout", np.inf, allow_inf=True) == np.inf
    assert check_positive("resume_timeout", 2, allow_inf=True) == 2.0


def test_weights_must_be_non_negative_with_a_positive_sum():
    np.testing.assert_array_equal(check_weights("w", [0, 2], 2), [0.0, 2.0])
    for bad in ([0, 0], [1, -1], [1, np.nan]):
        with pytest.raises(ValueError, match="^w: must be"):
            check_weights("w", bad, 2)
    with pytest.raises(ValueError, match=r"^w: must have shape \(3,\)"):
        check_weights("w", [1, 1], 3)


def test_bounded_values_allow_rounding_but_not_more():
    np.testing.assert_array_equal(check_bounded("u", [1.0 + 1e-12, -2.0], [1.0, 2.0], "u_max"),
                                  [1.0 + 1e-12, -2.0])
    with pytest.raises(ValueError, match=r"^u: must satisfy \|u_i\| <= u_max = 1\.0, got "
                                         r"\[1\.001, 0\.0\]$"):
        check_bounded("u", [1.001, 0.0], 1.0, "u_max")
    with pytest.raises(ValueError, match=r"^u: must have shape \(2,\)"):
        check_bounded("u", [0.0], 1.0, "u_max", (2,))


@dataclass(frozen=True)
class Settings:
    gain: float = 1.0

    def __post_init__(self):
        check_positive("gain", self.gain)


def test_settings_come_from_none_a_mapping_or_an_instance():
    assert check_settings("drive", None, Settings) == Settings()
    assert check_settings("drive", {"gain": 2.0}, Settings) == Settings(2.0)
    given = Settings(3.0)
    assert check_settings("drive", given, Settings) is given
    with pytest.raises(ValueError, match=r"^drive: unknown setting \("):
        check_settings("drive", {"gian": 2.0}, Settings)
    with pytest.raises(ValueError, match="^gain: must be > 0"):
        check_settings("drive", {"gain": 0.0}, Settings)
    with pytest.raises(ValueError, match="^drive: must be a Settings or a mapping, got int$"):
        check_settings("drive", 3, Settings)


def test_an_error_carries_its_field_and_rule_apart_from_the_message():
    with pytest.raises(InvalidValue) as info:
        check_positive("moves[1].at", -2.0)
    err = info.value
    assert isinstance(err, ValueError)
    assert (err.field, err.rule) == ("moves[1].at", "must be > 0, got -2.0")
    assert str(err) == "moves[1].at: must be > 0, got -2.0"


def test_probabilities_any_shape_unless_one_is_asked_for():
    np.testing.assert_array_equal(check_probabilities("p", [[0.0, 1.0]]), [[0.0, 1.0]])
    with pytest.raises(InvalidValue, match=r"^p: must be a 1-D array, got shape \(1, 2\)$"):
        check_probabilities("p", [[0.0, 1.0]], 1)
    for bad in (1.5, -0.1, np.nan):
        with pytest.raises(InvalidValue, match=r"^gamma: probabilities must lie in \[0, 1\]$"):
            check_probabilities("gamma", [0.5, bad])
