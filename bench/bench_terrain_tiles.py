"""Benchmark: Cesium terrain tiles (issue 20) — tiles per second, bytes per tile, pyramid size and
peak memory of ``dem-simplifier tiles``, its ε-TIN tiles against a naive regular-grid mesher at the
same per-level error, and the 12 000² DEM to MAX_ZOOM under MEMORY_LIMIT=1024 (as ``simplifydem``
in the tiled-runs bench).

Run from the repository root (``make bench BENCHES=terrain_tiles``)::

    .venv/bin/python bench/bench_terrain_tiles.py              # the DEMs below and the 12 000² DEM
    .venv/bin/python bench/bench_terrain_tiles.py --skip-large  # the small DEMs only (minutes)
    .venv/bin/python bench/bench_terrain_tiles.py --large-max-zoom 13   # the 12 000² DEM to a lower level
    .venv/bin/python bench/bench_terrain_tiles.py --skip-large --only landlab_srtm_frontrange_CO  # one DEM
    .venv/bin/python bench/bench_terrain_tiles.py --skip-large --workers 1  # in one process

Each DEM (a bundled one and a few shared ones, ε = 1 % of relief, levels 0 to the default
MAX_ZOOM) is written by a fresh ``python -m dem_simplifier.core.cli tiles`` process; the peak
resident memory is the largest sum, sampled every 0.1 s, of the RSS of that process and all its
descendants (``bench_tiles.tree_rss_kib``), CPU time that of the whole process tree, with the load
averages before and after (the machine is shared).  The 12 000² DEM is ``bench_huge``'s cached one
(``bench_tiles.make_dem``'s terrain and lake, generated when missing), placed in UTM zone 33N by a
VRT (the generator writes no CRS, and a pyramid needs one), run with MEMORY_LIMIT=1024.

The naive peer, for every tile the engine wrote: ``n × n`` samples spread evenly over the tile's
218² samples of the level's grid, borders included, for ``n`` in :data:`GRID_SAMPLES` (217 = 7 · 31
cells has no power-of-two steps), two triangles a grid cell; the coarsest grid whose decoded
heights are within the level's error (``layer.json``) at every valid cell of the tile is kept.
Both meshes are judged here on the same samples: the level's raster as the engine makes it
(``pyramid._reproject``, GDAL's warp to the level's EPSG:4326 grid), re-made for this comparison
after the timed run, a tile window at a time; the ε-TIN tiles are read back by
``tests/quantized_mesh_checks.read_tile`` and their error measured by ``bench_tin.mesh_errors``.
The grid's vertices at nodata cells take the nearest valid height (as the engine's *fill* mode);
its tiles are encoded by the engine's own encoder (``quantized_mesh.encode_tile``: the same
header, edge lists, high-water-mark indices and zig-zag deltas), on the same height range (the
ε-TIN tile's header) with the same metadata extension object, and gzipped as the engine gzips its
tiles, so bytes compare like for like.  A tile without a valid cell (the ellipsoid, where the DEM
has no sample of a parent's level) counts the engine's tile for both.  The grid is not watertight
between tiles of different ``n`` (a client would need skirts); the ε-TIN's borders are, which costs
it vertices.

The report is printed and written to ``build/bench_terrain_tiles.md``; exit status 1 when a tile of
either mesh breaks its level's error or the ε-TIN leaves a valid cell uncovered.
"""

import argparse
import gzip
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
import bench_huge  # noqa: E402
import bench_tiles  # noqa: E402
from checkout import import_checkout  # noqa: E402

WORK = REPO / "build" / "bench_terrain_tiles"
REPORT = REPO / "build" / "bench_terrain_tiles.md"
BUNDLED_DEMS = REPO / "resources" / "sample_dem"
SMALL_DEMS = (
    "landlab_srtm_frontrange_CO.tif",
    "gmt_tut_relief_colorado_rockies.tif",
    "gmt_bathy_1m_azores.tif",
    "lidar_pkg_dem_minnesota_1m.tif",
)
TOLERANCE_SHARE = 0.01  # of the DEM's relief
LARGE_SIZE = 12000
LARGE_CRS = "EPSG:32633"  # the generator's 400 000 E, 5 000 000 N: UTM zone 33N, about 45° N
MEMORY_LIMIT = 1024  # MiB, as the tiled-runs bench gives simplifydem
# Samples a side of the naive grids: 2, 8, 32 and 218 fall on the 217-cell tile evenly.
GRID_SAMPLES = (2, 3, 5, 8, 15, 29, 57, 109, 218)
# A measured error above the level's by more than this relative slack (float rounding) fails.
REL_SLACK = 1e-9


def small_dem_paths(bench_tin):
    """The small DEMs found: bundled first, else in the shared folder beside the checkout."""
    found = []
    for name in SMALL_DEMS:
        for folder in (BUNDLED_DEMS, bench_tin.SHARED_DEMS):
            if (folder / name).exists():
                found.append(folder / name)
                break
    return found


def relief(path):
    from osgeo import gdal

    dataset = gdal.Open(str(path))  # kept while its band is read: GDAL frees the band with it
    low, high = dataset.GetRasterBand(1).ComputeRasterMinMax(False)
    return high - low


def large_dem(cache, size):
    """The cached size² DEM of ``bench_huge`` in :data:`LARGE_CRS` (a VRT beside the report) and its relief."""
    from osgeo import gdal

    path, dem_relief, made = bench_huge.make_dem(cache, size)
    vrt = WORK / f"dem{size}.vrt"
    gdal.Translate(str(vrt), str(path), format="VRT", outputSRS=LARGE_CRS)
    return vrt, dem_relief, made


@dataclass
class CliRun:
    """One ``dem-simplifier tiles`` process: its JSON results, wall time, CPU time of the whole
    process tree (user and system), peak RSS of the tree (MiB), its stderr and the load averages
    (1, 5, 15 min) before and after."""

    results: dict
    seconds: float
    cpu_seconds: float
    peak_mib: float
    log: str
    load_before: tuple
    load_after: tuple


def run_cli(arguments):
    """Run ``python -m dem_simplifier.core.cli tiles ARGUMENTS --json`` from the checkout, sampling
    the RSS of its process tree: a :class:`CliRun`."""
    package = import_checkout()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(package), os.environ.get("PYTHONPATH")])))
    command = [sys.executable, "-m", "dem_simplifier.core.cli", "tiles", *map(str, arguments), "--json"]
    load_before = os.getloadavg()
    cpu_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    # Output to files, not pipes: a long run's progress never fills a pipe and blocks it.
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        started = time.perf_counter()
        process = subprocess.Popen(command, env=env, stdout=out, stderr=err, text=True)
        peak = 0
        while process.poll() is None:
            peak = max(peak, bench_tiles.tree_rss_kib(process.pid)[1])
            time.sleep(0.1)
        seconds = time.perf_counter() - started
        out.seek(0)
        err.seek(0)
        answer, log = out.read(), err.read()
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_seconds = cpu.ru_utime + cpu.ru_stime - cpu_before.ru_utime - cpu_before.ru_stime
    if process.returncode:
        raise RuntimeError(f"{' '.join(command)} failed:\n{log[-3000:]}")
    return CliRun(json.loads(answer), seconds, cpu_seconds, peak / 1024.0, log, load_before, os.getloadavg())


@dataclass
class LevelComparison:
    """One level's tiles as the engine wrote them (``tin_*``) and as the naive grid (``grid_*``):
    counts, gzipped bytes, the largest error measured over the level's error, and the grids' sizes;
    ``empty`` tiles have no valid cell (the ellipsoid, the engine's tile counted for both)."""

    level: int
    error: float
    tiles: int = 0
    empty: int = 0
    tin_vertices: int = 0
    tin_triangles: int = 0
    tin_bytes: int = 0
    tin_worst: float = 0.0
    tin_uncovered: int = 0
    grid_vertices: int = 0
    grid_triangles: int = 0
    grid_bytes: int = 0
    grid_worst: float = 0.0
    grid_samples: list = field(default_factory=list)


def nearest_filled(z, valid):
    """``z`` with each invalid cell given its nearest valid cell's value (zeros without one)."""
    from scipy import ndimage

    if valid.all():
        return z
    if not valid.any():
        return np.zeros_like(z)
    index = ndimage.distance_transform_edt(~valid, return_distances=False, return_indices=True)
    return z[tuple(index)]


def grid_error(heights, at, z, valid):
    """Largest |grid − z| at valid cells of the tile window ``z``: ``heights`` on the samples ``at``
    (rows and columns), each grid cell split along its north-west to south-east diagonal."""
    cells = np.arange(z.shape[0])
    quad = np.clip(np.searchsorted(at, cells, side="right") - 1, 0, len(at) - 2)
    t = (cells - at[quad]) / (at[quad + 1] - at[quad])
    tr, tc = t[:, None], t[None, :]
    qr, qc = quad[:, None], quad[None, :]
    z00, z01 = heights[qr, qc], heights[qr, qc + 1]
    z10, z11 = heights[qr + 1, qc], heights[qr + 1, qc + 1]
    # Above the diagonal (tc ≥ tr) the triangle is z00, z01, z11; below it z00, z10, z11.
    upper = z00 + tc * (z01 - z00) + tr * (z11 - z01)
    lower = z00 + tr * (z10 - z00) + tc * (z11 - z10)
    interpolated = np.where(tc >= tr, upper, lower)
    return float(np.abs(interpolated - z)[valid].max(initial=0.0))


def naive_grid_tile(z, valid, error, tin, scheme, QuantizedTile):
    """The coarsest grid of :data:`GRID_SAMPLES` within ``error`` at every valid cell of the tile
    window ``z``, heights quantized on the ε-TIN tile ``tin``'s range: ``(QuantizedTile, samples a
    side, error)``."""
    low, high = tin.min_height, tin.max_height
    filled = nearest_filled(z, valid)
    for n in GRID_SAMPLES:
        at = np.rint(np.linspace(0, scheme.TILE_CELLS, n)).astype(np.int64)
        k = np.rint((filled[np.ix_(at, at)] - low) / (high - low) * scheme.QUANTIZED_MAX)
        if not (k.min() >= 0 and k.max() <= scheme.QUANTIZED_MAX):
            raise ValueError(f"tile {tin.level}/{tin.x}/{tin.y}: a grid height is outside the tile's height range")
        t = k / scheme.QUANTIZED_MAX
        worst = grid_error((1.0 - t) * low + t * high, at, z, valid)
        if worst <= error * (1 + REL_SLACK):
            break
    rows, cols = np.meshgrid(at, at, indexing="ij")
    index = np.arange(n * n).reshape(n, n)
    a, b, c, d = index[:-1, :-1], index[:-1, 1:], index[1:, :-1], index[1:, 1:]
    # Counter-clockwise in u, v (v grows northwards, against the rows).
    triangles = np.concatenate([np.stack([a, d, b], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    tile = QuantizedTile(
        tin.level,
        tin.x,
        tin.y,
        (cols.ravel() * scheme.UV_STEP).astype(np.uint16),
        ((scheme.TILE_CELLS - rows.ravel()) * scheme.UV_STEP).astype(np.uint16),
        k.ravel().astype(np.uint16),
        triangles.astype(np.int64),
        low,
        high,
    )
    return tile, n, worst


def compare_with_grid(dem_path, folder, bench_tin):
    """Every tile of the pyramid in ``folder`` against its naive grid: a :class:`LevelComparison` a level."""
    from osgeo import gdal
    from quantized_mesh_checks import read_tile

    from dem_simplifier.core.terrain_tiles import pyramid, scheme
    from dem_simplifier.core.terrain_tiles.quantized_mesh import QuantizedTile, encode_tile

    layer = json.loads((folder / "layer.json").read_text(encoding="utf-8"))
    errors = {entry["level"]: entry["error"] for entry in layer["metadata"]["levels"]}
    dem = pyramid._Dem.open(str(dem_path))
    side = scheme.TILE_CELLS + 1
    levels = []
    with tempfile.TemporaryDirectory(prefix="levels.", dir=WORK) as work:
        source_vrt = dem.band_vrt(os.path.join(work, "source.vrt"))
        for level, error in sorted(errors.items()):
            tiles = pyramid._level_tiles(level, dem.bounds)
            raster = pyramid._reproject(source_vrt, dem, tiles, os.path.join(work, f"level{level}.tif"))
            dataset = gdal.Open(raster)
            band = dataset.GetRasterBand(1)
            found = LevelComparison(level, error)
            for path in sorted((folder / str(level)).glob("*/*.terrain")):
                x, y = int(path.parent.name), int(path.stem)
                top, left = (tiles.y1 - y) * scheme.TILE_CELLS, (x - tiles.x0) * scheme.TILE_CELLS
                z = band.ReadAsArray(left, top, side, side).astype(np.float64)
                valid = np.isfinite(z)
                tin = read_tile(path, level, x, y)
                measured = bench_tin.mesh_errors(
                    np.where(valid, z, 0.0),
                    valid,
                    scheme.TILE_CELLS - tin.v // scheme.UV_STEP,
                    tin.u // scheme.UV_STEP,
                    tin.positions()[2],
                    tin.triangles,
                )
                found.tiles += 1
                found.tin_vertices += len(tin.u)
                found.tin_triangles += len(tin.triangles)
                found.tin_bytes += path.stat().st_size
                found.tin_worst = max(found.tin_worst, measured["max_error"] / error)
                found.tin_uncovered += measured["outside_triangles"]
                if not valid.any():
                    # The ellipsoid where the DEM has no sample: the engine's own grid counts for both.
                    found.empty += 1
                    found.grid_vertices += len(tin.u)
                    found.grid_triangles += len(tin.triangles)
                    found.grid_bytes += path.stat().st_size
                    continue
                grid, samples, grid_worst = naive_grid_tile(z, valid, error, tin, scheme, QuantizedTile)
                grid_bytes = gzip.compress(encode_tile(grid, normals=False, metadata=tin.metadata()), mtime=0)
                found.grid_vertices += len(grid.u)
                found.grid_triangles += len(grid.triangles)
                found.grid_bytes += len(grid_bytes)
                found.grid_worst = max(found.grid_worst, grid_worst / error)
                found.grid_samples.append(samples)
            band = dataset = None
            os.unlink(raster)
            levels.append(found)
    return levels


def total(levels):
    """The levels summed (the worst errors the largest), as one :class:`LevelComparison`."""
    out = LevelComparison(-1, 0.0)
    for level in levels:
        for name in ("tiles", "empty", "tin_vertices", "tin_triangles", "tin_bytes", "tin_uncovered"):
            setattr(out, name, getattr(out, name) + getattr(level, name))
        for name in ("grid_vertices", "grid_triangles", "grid_bytes"):
            setattr(out, name, getattr(out, name) + getattr(level, name))
        out.tin_worst, out.grid_worst = max(out.tin_worst, level.tin_worst), max(out.grid_worst, level.grid_worst)
        out.grid_samples += level.grid_samples
    return out


LEVEL_HEADER = (
    "| level | ε (m) | tiles (without valid cell) | vertices ε-TIN / grid | triangles ε-TIN / grid | "
    "bytes ε-TIN / grid (gzipped) | ε-TIN / grid: vertices, bytes | grid samples a side: median; tiles at 218 | "
    "max error / ε: ε-TIN, grid |",
    "|---|---|---|---|---|---|---|---|---|",
)


def level_row(found, name=None):
    samples = np.array(found.grid_samples)
    full = int((samples == GRID_SAMPLES[-1]).sum())
    sizes = f"{np.median(samples):.0f}; {full} at {GRID_SAMPLES[-1]}" if samples.size else "–"
    return (
        f"| {name or found.level} | {f'{found.error:.3g}' if name is None else ''} | {found.tiles} "
        f"({found.empty}) | {found.tin_vertices} / {found.grid_vertices} | {found.tin_triangles} / "
        f"{found.grid_triangles} | {found.tin_bytes} / {found.grid_bytes} | "
        f"{found.tin_vertices / found.grid_vertices:.3f}, {found.tin_bytes / found.grid_bytes:.3f} | {sizes} | "
        f"{found.tin_worst:.3f}, {found.grid_worst:.3f} |"
    )


SUMMARY_HEADER = (
    "| DEM | ε (m) | levels | tiles | wall s | CPU s | tiles / s | peak RSS (MiB) | pyramid (bytes) | bytes / tile | "
    "grid pyramid (bytes) | ε-TIN / grid bytes | ε-TIN / grid vertices | max error / ε: ε-TIN, grid |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
)


def summary_row(name, tolerance, run, all_levels, levels):
    tiles = int(run.results["TILE_COUNT"])
    size = int(run.results["BYTES"])
    if all_levels is None:
        compared = "not compared | | | "
    else:
        compared = (
            f"{all_levels.grid_bytes} | {all_levels.tin_bytes / all_levels.grid_bytes:.3f} | "
            f"{all_levels.tin_vertices / all_levels.grid_vertices:.3f} | "
            f"{all_levels.tin_worst:.3f}, {all_levels.grid_worst:.3f}"
        )
    return (
        f"| {name} | {tolerance:.3g} | {levels} | {tiles} | {run.seconds:.1f} | {run.cpu_seconds:.1f} | "
        f"{tiles / run.seconds:.1f} | {run.peak_mib:.0f} | {size} | {size / tiles:.0f} | {compared} |"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--skip-large", action="store_true", help="leave out the 12 000² DEM")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="of the small DEMs only this one (file stem; repeatable)"
    )
    parser.add_argument("--large-size", type=int, default=LARGE_SIZE, help="side of the large DEM (default 12000)")
    parser.add_argument("--large-max-zoom", type=int, help="MAX_ZOOM of the large DEM (default: its default level)")
    parser.add_argument("--skip-large-grid", action="store_true", help="no naive-grid comparison on the large DEM")
    parser.add_argument("--cache", type=Path, default=bench_huge.default_cache(), help="folder of the large DEM")
    parser.add_argument("--workers", type=int, help="the command's worker processes (default: its own, every core)")
    options = parser.parse_args()
    import_checkout("")
    bench_tin, _ = bench_tiles.import_project()
    WORK.mkdir(parents=True, exist_ok=True)
    lines, details, failed = [], [], False

    def report(*new_lines):
        """Print the lines and rewrite the report with them, so a long run shows each row when measured."""
        lines.extend(new_lines)
        REPORT.write_text("\n".join(lines + [""] + details) + "\n")
        print("\n".join(new_lines), flush=True)

    report(
        f"# Cesium terrain tiles (issue 20), ε = {TOLERANCE_SHARE:.0%} of relief at MAX_ZOOM",
        "",
        bench_huge.machine(),
        "",
        *SUMMARY_HEADER,
    )
    small = [path for path in small_dem_paths(bench_tin) if options.only is None or path.stem in options.only]
    runs = [(path, path.stem, relief(path), [], True) for path in small]
    if not options.skip_large:
        dem, dem_relief, made = large_dem(options.cache, options.large_size)
        extra = [f"--memory-limit={MEMORY_LIMIT}"]
        if options.large_max_zoom is not None:
            extra.append(f"--max-zoom={options.large_max_zoom}")
        origin = "reused" if made is None else f"made in {made:.0f} s"
        details.append(f"{options.large_size:,}² DEM {origin}: {dem}")
        name = f"{options.large_size:,}² (MEMORY_LIMIT={MEMORY_LIMIT})"
        runs.append((dem, name, dem_relief, extra, not options.skip_large_grid))
    workers = [] if options.workers is None else [f"--workers={options.workers}"]
    for dem, name, dem_relief, extra, compare in runs:
        tolerance = TOLERANCE_SHARE * dem_relief
        out = WORK / f"{Path(dem).stem}_pyramid"
        run = run_cli([dem, "-e", tolerance, "-o", out, *extra, *workers])
        levels = compare_with_grid(dem, out, bench_tin) if compare else None
        all_levels = total(levels) if levels else None
        layer = json.loads((out / "layer.json").read_text(encoding="utf-8"))
        n_levels = f"{layer['minzoom']}–{layer['maxzoom']}"
        if all_levels is not None:
            failed |= all_levels.tin_worst > 1 + REL_SLACK or all_levels.grid_worst > 1 + REL_SLACK
            failed |= all_levels.tin_uncovered > 0
        notes = [line.strip() for line in run.log.splitlines() if "terrain tiles:" in line and "level" in line]
        details += [
            f"## {name}",
            "",
            f"{dem}: relief {dem_relief:.1f} m, ε {tolerance:.4g} m; load average "
            f"{bench_huge.loads(run.load_before)} before, {bench_huge.loads(run.load_after)} after (1/5/15 min); "
            + ("" if all_levels is None else f"valid cells in no ε-TIN triangle: {all_levels.tin_uncovered}; ")
            + "; ".join(notes),
            "",
        ]
        if levels:
            details += [*LEVEL_HEADER, *(level_row(level) for level in levels), level_row(all_levels, "all"), ""]
        report(summary_row(name, tolerance, run, all_levels, n_levels))
    report("")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
