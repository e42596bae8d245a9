"""The library's exception hierarchy (core/errors.py): its relations, which keep every caller of
``ValueError`` and ``RuntimeError`` working, and one site of each subpackage raising its kind."""

import numpy as np
import pytest
from terrain import GEOTRANSFORM, fractal_terrain

from dem_simplifier.core.errors import Cancelled, DemSimplifierError, InputError, InternalError, OutputError
from dem_simplifier.core.install import optional_package
from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.partition import bichromatic_partition
from dem_simplifier.core.patches import simplify_patches
from dem_simplifier.core.points import simplify_points
from dem_simplifier.core.realism.intervals import constant_intervals
from dem_simplifier.core.realism.socp import ConeSolverError, ConeSolverMissing
from dem_simplifier.core.report.tin_error import measure_tin
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tiles.raster_tin import plan_tiles
from dem_simplifier.core.tiles.workers import named
from dem_simplifier.core.tin import simplify_grid


def small_grid():
    return grid_from_array(fractal_terrain(33, seed=3), GEOTRANSFORM)


@pytest.mark.parametrize(
    "kind, bases",
    [
        (InputError, (DemSimplifierError, ValueError)),
        (OutputError, (DemSimplifierError, ValueError)),
        (Cancelled, (DemSimplifierError,)),
        (InternalError, (DemSimplifierError, RuntimeError)),
        (ConeSolverMissing, (InputError,)),
        (ConeSolverError, (InputError,)),
    ],
)
def test_each_kind_is_also_what_the_library_raised_before(kind, bases):
    for base in bases:
        assert issubclass(kind, base)


def test_the_kinds_are_distinct():
    kinds = (InputError, OutputError, Cancelled, InternalError)
    for kind in kinds:
        assert [issubclass(kind, other) for other in kinds].count(True) == 1
    assert not issubclass(Cancelled, (ValueError, RuntimeError))
    assert not issubclass(InputError, RuntimeError) and not issubclass(InternalError, ValueError)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: simplify_grid(small_grid(), 0.0), "tolerance ε must be a positive number"),
        (lambda: grid_from_array(np.zeros((0, 4)), GEOTRANSFORM), "non-empty 2-D array"),
        (lambda: plan_tiles((1000, 1000), tile_size=2), "a tile is at least"),
        (lambda: simplify_patches(small_grid(), -1.0), "tolerance ε must be a positive number"),
        (lambda: simplify_points([0.0, 1.0], [0.0, 1.0], [0.0, 1.0], 0.1), "at least 3 points"),
        (lambda: bichromatic_partition(np.zeros((1, 2)), np.zeros((0, 2))), "no blue point"),
        (lambda: constant_intervals(np.zeros((3, 3)), -1.0), "uncertainty ±δ must be a finite number >= 0"),
        (lambda: measure_tin(small_grid(), np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)), "no triangle"),
        (lambda: optional_package("no_such_package"), "no optional package is called"),
    ],
    ids=["tin", "sampling", "tiles", "patches", "points", "partition", "realism", "report", "install"],
)
def test_bad_input_raises_input_error(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_an_output_in_a_missing_folder_raises_output_error(tmp_path):
    destination = tmp_path / "missing" / "dem.tif"
    with pytest.raises(OutputError, match="does not exist: create it or choose another output"):
        write_geotiff(destination, np.zeros((4, 4)), GEOTRANSFORM)
    assert not destination.parent.exists()


def test_a_raster_output_of_another_format_raises_output_error(tmp_path):
    with pytest.raises(OutputError, match="is written as a GeoTIFF"):
        write_geotiff(tmp_path / "dem.asc", np.zeros((4, 4)), GEOTRANSFORM)


def test_a_cancel_raises_cancelled():
    with pytest.raises(Cancelled):
        simplify_grid(small_grid(), 1.0, is_cancelled=lambda: True)


def test_a_failed_independent_check_raises_internal_error(monkeypatch):
    import dem_simplifier.core.tin.grid_tin as tin_simplify

    real = tin_simplify.evaluate_tin

    def lying(*args, **kwargs):
        result = real(*args, **kwargs)
        return type(result)(**{**result.__dict__, "max_error": 1e6})

    monkeypatch.setattr(tin_simplify, "evaluate_tin", lying)
    with pytest.raises(InternalError, match="internal error: the independent check measured"):
        simplify_grid(small_grid(), 1.0)


@pytest.mark.parametrize(
    "error, kind",
    [
        (InputError("band 2 does not exist"), InputError),
        (ValueError("a numpy refusal"), InputError),
        (OutputError("cannot write x.gpkg"), OutputError),
        (InternalError("internal error: a seam vertex"), InternalError),
        (KeyError("a bug elsewhere"), InternalError),
    ],
)
def test_a_task_failure_keeps_its_kind_and_names_its_tile(error, kind):
    raised = named(error, "tile 3/4")
    assert type(raised) is kind
    assert str(raised) == f"tile 3/4: {error}"


def test_a_task_cancel_stays_the_same_cancel():
    cancel = Cancelled()
    assert named(cancel, "tile 1/4") is cancel
