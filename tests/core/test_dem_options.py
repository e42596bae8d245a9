"""simplifydem's options: declared once as (key, label) pairs, validated once, naming the option."""

import math

import pytest

from dem_simplifier.core.choices import choice_keys
from dem_simplifier.core.dem_options import (
    METHOD,
    METHODS,
    NODATA_MODE,
    REALISM,
    TECHNIQUES,
    TILED_METHODS,
    SimplifyOptions,
    check_tiled,
)
from dem_simplifier.core.errors import InputError
from dem_simplifier.core.realism.elevation_choice import Objective
from dem_simplifier.core.tin.domain import NODATA_MODES


@pytest.mark.parametrize(
    "option, value, message",
    [
        ("tolerance", 0.0, "tolerance ε must be a positive number"),
        ("tolerance", math.nan, "tolerance ε must be a positive number"),
        ("max_vertices", -1, "vertex budget is 0"),
        ("method", "fastest", "the method is one of optimized, greedy, partition, auto, smallest, fit, flip, decimate"),
        ("nodata_mode", "bridges", "the nodata mode is one of outline, holes, fill, got 'bridges'"),
        ("outline_tolerance", -1, "outline tolerance is a number of cells >= 0, got -1"),
        ("realism", "prettiest", "the realism is one of None, extrema"),
        ("memory_limit", -1, "memory limit is 0"),
        ("tile_size", 2, "a tile is at least 3 cells a side"),
        ("workers", -1, "number of workers is 0"),
    ],
)
def test_a_bad_option_is_refused_by_its_name(option, value, message):
    with pytest.raises(InputError, match=message):
        SimplifyOptions(**{"tolerance": 1.0, option: value})


def test_options_are_normalised_once():
    options = SimplifyOptions("2.5", max_vertices=10.0, memory_limit=512, tile_size=64.0, scheduler=" tcp://x:1 ")
    assert (options.tolerance, options.max_vertices, options.tile_size) == (2.5, 10, 64)
    assert isinstance(options.memory_limit, float) and options.scheduler == "tcp://x:1"
    with pytest.raises(AttributeError):
        options.tolerance = 3.0  # frozen: every pipeline sees what was validated


def test_the_declarations_agree():
    # The dialog's methods come first, in its order; the others measure one technique alone.
    assert METHODS[: len(METHOD)] == choice_keys(METHOD) and set(METHODS) == set(TECHNIQUES) | {"partition", "auto"}
    assert NODATA_MODES == choice_keys(NODATA_MODE) == ("outline", "holes", "fill")
    assert REALISM[0][0] is None
    assert all(Objective(key).value == key for key, _ in REALISM[1:])
    for choices in (METHOD, NODATA_MODE, REALISM):
        assert len(set(choice_keys(choices))) == len(choices) and all(label for _, label in choices)


def test_the_tiled_rule_is_one():
    # Of the dialog's methods every refinement tiles (Smallest too); the patch methods do not.
    assert [key for key in choice_keys(METHOD) if key in TILED_METHODS] == ["optimized", "greedy", "smallest"]
    assert set(TILED_METHODS) == set(TECHNIQUES)
    for method in TILED_METHODS:
        check_tiled(SimplifyOptions(1.0, method=method), "a tile size was given")
    for options, message in [
        (SimplifyOptions(1.0, method="partition"), r"tiled \(why\).*the partition method needs it whole: choose"),
        (SimplifyOptions(1.0, method="auto"), "the auto method needs it whole: choose Smallest, Optimized or Greedy"),
        (SimplifyOptions(1.0, max_vertices=5), "set Maximum vertices to 0"),
        (SimplifyOptions(1.0, realism="area"), "set Realism to None"),
    ]:
        with pytest.raises(InputError, match=message):
            check_tiled(options, "why")
