"""The one scalar check: booleans, NaN, infinity, types and ranges, with the message it gives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nnsmc_pin.controllers.sensitivity import FiniteDifferenceSensitivity
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.integrators import FixedStepRK4
from nnsmc_pin.plant.measurement import MeasurementModel
from nnsmc_pin.schema import Invalid, integer, number
from nnsmc_pin.validation import check_scalar


@pytest.mark.parametrize(
    ("value", "options", "fragments"),
    [
        (True, {"positive": True}, ["x must be a number > 0", "got True", "boolean"]),
        (np.True_, {"minimum": 0.0}, ["x must be a number >= 0", "boolean"]),
        (False, {"integer": True, "minimum": 0}, ["x must be an integer >= 0", "boolean"]),
        (2.0, {"integer": True, "minimum": 1}, ["x must be an integer >= 1", "got 2.0", "int"]),
        ("3", {}, ["x must be a number", "got '3'", "not a str"]),
        (math.nan, {"finite": False, "positive": True}, ["x must be a number > 0, not NaN", "nan"]),
        (math.inf, {}, ["x must be a finite number", "got inf"]),
        (0.0, {"positive": True, "unit": "s"}, ["x must be > 0 [s]", "got 0.0", "Choose a value > 0"]),
        (3, {"integer": True, "minimum": 0, "below": 3}, ["x must be an integer in [0, 3)", "got 3"]),
        (11, {"integer": True, "minimum": 1, "maximum": 10}, [">= 1 and <= 10", "got 11"]),
        (0.0, {"nonzero": True}, ["x must be other than 0"]),
        (math.nan, {"positive": True, "unit": "s"}, ["x must be a finite number > 0 [s]", "got nan"]),
        (0, {"integer": True, "minimum": 1, "alternative": "or None"}, [">= 1, or None, got 0"]),
        (
            -1.0,
            {"minimum": 0.0, "hint": "Give it in [kg]."},
            ["got -1.0. Choose a value >= 0. Give it in [kg]."],
        ),
        (0.0, {"positive": True, "unit": "m", "what": "a length > 0"}, ["x must be a length > 0 [m]"]),
    ],
)
def test_check_scalar_refuses_with_the_value_and_a_hint(value, options, fragments):
    with pytest.raises(ConfigurationError) as info:
        check_scalar(value, "x", **options)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, message


@pytest.mark.parametrize(
    ("value", "options", "expected"),
    [
        (2, {"positive": True}, 2.0),
        (np.float32(0.5), {"minimum": 0.0}, 0.5),
        (math.inf, {"positive": True, "finite": False}, math.inf),
        (np.int64(4), {"integer": True, "minimum": 1}, 4),
        (2, {"integer": True, "minimum": 0, "below": 3}, 2),
    ],
)
def test_check_scalar_returns_a_float_or_an_int(value, options, expected):
    checked = check_scalar(value, "x", **options)
    assert checked == expected and type(checked) is type(expected)


def test_the_schema_kinds_apply_the_same_rules():
    for value in (True, math.nan, -1.0, "1"):
        with pytest.raises(Invalid):
            number(minimum=0.0).convert(value)
        with pytest.raises(ConfigurationError):
            check_scalar(value, "x", minimum=0.0)
    for value in (True, 1.0, 0):
        with pytest.raises(Invalid):
            integer(1).convert(value)
        with pytest.raises(ConfigurationError):
            check_scalar(value, "x", integer=True, minimum=1)
    assert number(minimum=0.0).convert(1) == check_scalar(1, "x", minimum=0.0) == 1.0


@pytest.mark.parametrize(
    "build, name",
    [
        (lambda: FixedStepRK4(True), "RK4 step"),
        (lambda: DormandPrince45(rtol=True), "DormandPrince45 rtol"),
        (lambda: DormandPrince45(max_factor=1.0), "DormandPrince45 max_factor"),
        (lambda: DormandPrince45(max_rejections=True), "DormandPrince45 max_rejections"),
        (lambda: MeasurementModel(position_noise=True), "position_noise"),
        (lambda: MeasurementModel(counts_per_rev=True), "counts_per_rev"),
        (lambda: MeasurementModel(velocity_cutoff=math.nan), "velocity_cutoff"),
        (lambda: FiniteDifferenceSensitivity(3, smoothing=True), "smoothing"),
        (lambda: FiniteDifferenceSensitivity(3, initial=-1.0), "initial"),
    ],
)
def test_the_parts_scalars_go_through_the_one_check(build, name):
    """Booleans and out-of-range values that the hand-written checks let through are refused."""
    with pytest.raises(ConfigurationError, match=f"^{name} must be"):
        build()
