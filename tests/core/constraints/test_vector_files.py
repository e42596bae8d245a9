"""The elevation field of a flat area (core.constraints.vector_files.field_z), shared by the
command line and both algorithms: a number, NULL standing for a default where there is one, and
anything else refused naming the feature and the field."""

import math

import pytest

from dem_simplifier.core.constraints.vector_files import field_z
from dem_simplifier.core.errors import InputError

DEFAULT = "the lowest valid DEM value inside"


@pytest.mark.parametrize("value, z", [(12, 12.0), (1520.5, 1520.5), (-3, -3.0), ("7.25", 7.25)])
def test_a_number_is_the_elevation(value, z):
    assert field_z("lakes", 4, "level", value) == z
    assert field_z("lakes", 4, "level", value, DEFAULT) == z


def test_null_stands_for_the_default_where_there_is_one():
    assert field_z("lakes", 4, "level", None, DEFAULT) is None
    with pytest.raises(
        InputError, match=r"^feature 4 of lakes has no finite elevation in the field level \(got NULL\): fill it in$"
    ):
        field_z("lakes", 4, "level", None)


@pytest.mark.parametrize("value", [math.nan, math.inf, "high", (1, 2)])
def test_what_is_no_finite_number_is_refused_naming_the_feature_and_field(value):
    message = r"^feature 4 of lakes has no finite elevation in the field level \(got .*\): fill it in, or leave it NULL"
    with pytest.raises(InputError, match=f"{message} for {DEFAULT}$"):
        field_z("lakes", 4, "level", value, DEFAULT)
