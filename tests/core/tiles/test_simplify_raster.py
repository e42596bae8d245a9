"""Tiled runs: bound, coverage and conformity across seams, voids and islands across seams,
cancel and failing workers, bad input, and Dask against the local pool."""

import numpy as np
import pytest
from osgeo import gdal
from terrain import fractal_terrain
from tile_checks import assert_conforming, corrupt_block, edges_on_line, grid_vertices
from tin_checks import assert_within

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.tiles import MemorySink, plan_tiles, simplify_raster
from dem_simplifier.core.tiles import workers as tile_workers
from dem_simplifier.core.tiles.layout import TileLayout

GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)
NODATA = -9999.0


def geotiff(tmp_path, z, name="dem.tif", nodata=NODATA):
    path = tmp_path / name
    write_geotiff(path, np.where(np.isnan(z), nodata, z), GEOTRANSFORM, nodata=nodata)
    return path


def tiled(path, tolerance, tile_size, **options):
    sink = MemorySink()
    result = simplify_raster(
        path, tolerance, tile_size=tile_size, workers=options.pop("workers", 1), sinks=[sink], **options
    )
    return result, sink.tin(result)


def check(path, result, tin, tolerance, outline_tolerance=1):
    grid = read_dem(path)
    assert_within(grid, tin, tolerance, outline_tolerance)
    assert_conforming(grid, tin)
    assert result.n_samples == np.count_nonzero(grid.valid)
    return grid


@pytest.mark.parametrize("shape, tile_size, grid_shape", [((129, 129), 65, (2, 2)), ((121, 40), 44, (3, 1))])
@pytest.mark.parametrize("method", ["optimized", "greedy", "smallest"])
def test_seams_are_within_tolerance_covered_and_conforming(tmp_path, shape, tile_size, grid_shape, method):
    z = fractal_terrain(129, seed=7)[: shape[0], : shape[1]]
    path = geotiff(tmp_path, z)
    tolerance = 0.02 * np.ptp(z)
    result, tin = tiled(path, tolerance, tile_size, method=method)
    assert result.layout.grid == grid_shape
    grid = check(path, result, tin, tolerance)
    cols, rows = grid_vertices(grid, tin)
    layout = result.layout
    # Both tiles beside an inner seam hold every one of its edges: the same vertices on both sides.
    for axis, cuts in ((0, layout.row_cuts), (1, layout.col_cuts)):
        for line in cuts[1:-1]:
            assert np.all(edges_on_line(cols, rows, tin.triangles, axis, line) == 2)


def test_tiling_costs_few_vertices(tmp_path):
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    z = fractal_terrain(257, seed=2)
    path = geotiff(tmp_path, z)
    tolerance = 0.01 * np.ptp(z)
    _, tin = tiled(path, tolerance, 129)
    untiled = simplify_grid(read_dem(path), tolerance)
    assert len(tin.vertices) <= 1.1 * len(untiled.vertices)


def test_smallest_tiles_decimate_inside_their_seams(tmp_path):
    # The decimation removes inner vertices only: the seams' vertices are those of Optimized's run.
    z = fractal_terrain(129, seed=3)
    path = geotiff(tmp_path, z)
    tolerance = 0.01 * np.ptp(z)
    tins = {method: tiled(path, tolerance, 65, method=method) for method in ("optimized", "smallest")}
    grid = check(path, *tins["smallest"], tolerance)
    (_, optimized), (_, smallest) = tins["optimized"], tins["smallest"]
    assert len(smallest.vertices) < 0.9 * len(optimized.vertices)
    on_seams = [
        {(c, r) for c, r in zip(*grid_vertices(grid, tin)) if r in (0, 64, 128) or c in (0, 64, 128)}
        for tin in (optimized, smallest)
    ]
    assert on_seams[0] == on_seams[1]


def voids(size=97):
    """A fractal with a void larger than a tile across the middle node, an island inside it
    split by both seams, and a lake across one seam."""
    z = fractal_terrain(129, seed=4)[:size, :size]
    r, c = np.mgrid[0:size, 0:size]
    centre = size // 2
    distance = np.hypot(r - centre, c - centre)
    z[distance < 30] = np.nan
    z[distance < 6] = 500.0 + r[distance < 6]  # the island
    z[(np.abs(r - 24) < 4) & (np.abs(c - 70) < 10)] = np.nan  # a lake across a row seam
    z[70:73, 5:15] = np.nan
    return z


@pytest.mark.parametrize("method", ["optimized", "smallest"])
@pytest.mark.parametrize("nodata_mode", ["outline", "holes", "fill"])
def test_voids_and_islands_across_seams(tmp_path, nodata_mode, method):
    z = voids()
    path = geotiff(tmp_path, z)
    tolerance = 0.02 * np.nanmax(z)
    result, tin = tiled(path, tolerance, 25, nodata_mode=nodata_mode, method=method)
    assert result.layout.n_tiles == 16
    check(path, result, tin, tolerance)


def test_outline_tolerance_wider_than_one_cell(tmp_path):
    z = voids()
    path = geotiff(tmp_path, z)
    tolerance = 0.02 * np.nanmax(z)
    result, tin = tiled(path, tolerance, 33, nodata_mode="outline", outline_tolerance=3)
    check(path, result, tin, tolerance, outline_tolerance=3)


def test_lone_cells_and_strips_on_a_seam_in_holes_mode(tmp_path):
    z = np.full((41, 41), np.nan)
    z[20, 3:38] = np.linspace(0, 30, 35)  # a one-cell strip along the seam row
    z[5, 20] = 3.0  # a lone cell on the seam column
    z[30:36, 25:36] = 7.0
    path = geotiff(tmp_path, z)
    result, tin = tiled(path, 0.5, 21, nodata_mode="holes")
    check(path, result, tin, 0.5)


def test_outputs_stream_to_geopackage_and_2dm(tmp_path):
    z = voids()
    path = geotiff(tmp_path, z)
    result = simplify_raster(
        path,
        5.0,
        tile_size=33,
        workers=1,
        output=tmp_path / "tin.gpkg",
        vertices_output=tmp_path / "vertices.gpkg",
        mesh_output=tmp_path / "tin.2dm",
    )
    triangle_file, vertex_file = gdal.OpenEx(str(tmp_path / "tin.gpkg")), gdal.OpenEx(str(tmp_path / "vertices.gpkg"))
    triangles, vertices = triangle_file.GetLayer(0), vertex_file.GetLayer(0)
    assert triangles.GetFeatureCount() == result.n_triangles
    assert vertices.GetFeatureCount() == result.n_vertices
    ids = sorted(f.GetField("vertex_id") for f in vertices)
    assert ids == list(range(result.n_vertices))
    used = {f.GetField(name) for f in triangles for name in ("v1", "v2", "v3")}
    assert used <= set(ids)
    lines = (tmp_path / "tin.2dm").read_text().splitlines()
    assert sum(line.startswith("E3T") for line in lines) == result.n_triangles
    assert sum(line.startswith("ND") for line in lines) == result.n_vertices


def test_cancel_stops_the_workers_and_leaves_no_output(tmp_path):
    path = geotiff(tmp_path, fractal_terrain(129, seed=1))
    calls = []

    def is_cancelled():
        calls.append(1)
        return len(calls) > 3

    outputs = tmp_path / "out"
    outputs.mkdir()
    with pytest.raises(Cancelled):
        simplify_raster(
            path,
            1.0,
            tile_size=33,
            workers=2,
            output=outputs / "tin.gpkg",
            mesh_output=outputs / "tin.2dm",
            is_cancelled=is_cancelled,
        )
    assert list(outputs.iterdir()) == []


def test_a_corrupt_block_fails_the_run_naming_the_tile_and_leaves_no_output(tmp_path):
    z = fractal_terrain(2049, seed=1)[:1200, :1200]
    path = geotiff(tmp_path, z)
    corrupt_block(path)  # rows and columns 256-511: inside tile 0,0, away from every seam
    outputs = tmp_path / "out"
    outputs.mkdir()
    with pytest.raises(ValueError, match=r"^tile 0,0 \(rows 0-600, columns 0-600\): cannot read rows"):
        simplify_raster(path, 50.0, tile_size=601, workers=2, output=outputs / "tin.gpkg")
    assert list(outputs.iterdir()) == []


def test_unreadable_raster_is_refused_before_any_output(tmp_path):
    z = fractal_terrain(129, seed=1)
    path = geotiff(tmp_path, z)
    corrupt_block(path, (0, 0))
    with pytest.raises(ValueError, match="cannot read rows 0-"):
        simplify_raster(path, 20.0, tile_size=33, workers=1, output=tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


@pytest.mark.parametrize(
    "options, message",
    [
        ({"tile_size": 2}, "at least 3 cells a side"),
        ({"memory_limit": 100, "workers": 2}, r"raise it to at least \d+ MiB"),
        ({"tile_size": 33, "method": "partition"}, "the partition method needs it whole"),
        ({"tile_size": 33, "workers": -1}, "number of workers"),
    ],
)
def test_bad_input_is_refused_before_any_output(tmp_path, options, message):
    path = geotiff(tmp_path, fractal_terrain(65, seed=1))
    with pytest.raises(ValueError, match=message):
        simplify_raster(path, 1.0, output=tmp_path / "tin.gpkg", **options)
    assert not (tmp_path / "tin.gpkg").exists()


def test_unreachable_scheduler_is_refused_before_any_output(tmp_path, monkeypatch):
    pytest.importorskip("distributed", reason="dask.distributed is not installed")
    monkeypatch.setattr(tile_workers, "CONNECT_SECONDS", 1)
    path = geotiff(tmp_path, fractal_terrain(65, seed=1))
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        simplify_raster(path, 1.0, tile_size=33, client="tcp://127.0.0.1:9", output=tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


def test_memory_limit_sizes_the_tiles():
    layout, workers = plan_tiles((12000, 12000), memory_limit=1024, workers=2)
    rows, cols = layout.tile_shape
    assert workers == 2 and layout.n_tiles > 1
    assert 2 * (128 + rows * cols * 100 / 2**20) <= 1024
    assert layout == TileLayout.regular((12000, 12000), max(rows, cols))


def canonical(tin):
    """A TIN as the sorted corner coordinates of its triangles, whatever the ids."""
    corners = np.round(tin.vertices[tin.triangles], 6).tolist()
    return sorted(tuple(sorted(map(tuple, triangle))) for triangle in corners)


def test_a_vrt_mosaic_gives_the_same_tin_as_one_file(tmp_path):
    z = voids()
    whole = geotiff(tmp_path, z)
    halves = [geotiff(tmp_path, z[:, :50], "west.tif"), tmp_path / "east.tif"]
    east_geotransform = (GEOTRANSFORM[0] + 50 * GEOTRANSFORM[1], *GEOTRANSFORM[1:])
    write_geotiff(halves[1], np.where(np.isnan(z[:, 50:]), NODATA, z[:, 50:]), east_geotransform, nodata=NODATA)
    mosaic = tmp_path / "mosaic.vrt"
    gdal.BuildVRT(str(mosaic), [str(path) for path in halves]).FlushCache()
    _, from_file = tiled(whole, 5.0, 33)
    _, from_mosaic = tiled(mosaic, 5.0, 33)
    assert canonical(from_mosaic) == canonical(from_file)


def test_dask_local_cluster_gives_the_same_tin_as_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    z = voids()
    path = geotiff(tmp_path, z)
    _, local = tiled(path, 5.0, 33, workers=2)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            result, on_dask = tiled(path, 5.0, 33, client=client)
    assert result.workers == 2
    assert canonical(on_dask) == canonical(local)
    np.testing.assert_array_equal(np.unique(on_dask.vertices, axis=0), np.unique(local.vertices, axis=0))


def test_a_failed_run_leaves_the_previous_outputs_as_they_were(tmp_path):
    path = geotiff(tmp_path, fractal_terrain(129, seed=1))
    outputs = {name: tmp_path / name for name in ("tin.gpkg", "vertices.gpkg", "tin.2dm")}
    simplify_raster(
        path,
        20.0,
        tile_size=65,
        workers=1,
        output=outputs["tin.gpkg"],
        vertices_output=outputs["vertices.gpkg"],
        mesh_output=outputs["tin.2dm"],
    )
    before = {name: target.read_bytes() for name, target in outputs.items()}
    calls = []
    with pytest.raises(Cancelled):
        simplify_raster(
            path,
            1.0,
            tile_size=33,
            workers=1,
            output=outputs["tin.gpkg"],
            vertices_output=outputs["vertices.gpkg"],
            mesh_output=outputs["tin.2dm"],
            is_cancelled=lambda: calls.append(1) or len(calls) > 5,
        )
    assert {name: target.read_bytes() for name, target in outputs.items()} == before
    assert sorted(entry.name for entry in tmp_path.iterdir()) == sorted([path.name, *outputs])


@pytest.mark.parametrize("nodata_mode, outline_tolerance", [("holes", 1), ("outline", 0)])
def test_one_cell_rows_between_voids_are_vertices_where_triangles_cover_valid_cells_only(
    tmp_path, nodata_mode, outline_tolerance
):
    # Rows of data one cell high between rows of nodata: no triangle can hold them without
    # covering nodata, so they are vertices of no triangle (an outline tolerance of 0 is holes).
    z = fractal_terrain(129, seed=3)[:20, :20]
    z[1::2, :] = np.nan
    path = geotiff(tmp_path, z)
    result, tin = tiled(path, 1.0, 8, nodata_mode=nodata_mode, outline_tolerance=outline_tolerance)
    assert result.layout.n_tiles > 1
    check(path, result, tin, 1.0, outline_tolerance)
