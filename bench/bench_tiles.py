"""Benchmark: tiled runs (issue 11) — memory of a whole ``qgis_process`` run on a 12 000² DEM under
MEMORY_LIMIT=1024, the vertices tiling costs on the 4097² terrain, and 2 workers against 1.

Run from the repository root (``make bench BENCHES=tiles``)::

    .venv/bin/python bench/bench_tiles.py            # the issue's targets (about 15 minutes)
    .venv/bin/python bench/bench_tiles.py --size 4000 --skip-speed   # smaller, quicker

The 12 000 × 12 000 float32 DEM (144 M cells) is generated block by block into
``build/bench_tiles/`` (a 4097² fractal of 1000 m relief, bilinearly upsampled, plus a 1025²
fractal of 40 m tiled over it, and a round lake of nodata across tile seams), so the generator
never holds it either; it is kept and reused while the stamp beside it matches (``make_dem``,
which ``bench_huge.py`` shares).  ``qgis_process run demsimplifier:simplifydem`` runs on it in a fresh
process; the peak resident memory of the whole run is the largest sum, sampled every 0.1 s, of
the RSS of qgis_process and all its descendants (the worker processes).  The TIN it wrote is
then checked here, independently of ``core``: window by window, every triangle touching the
window is rasterized by ``bench_tin.mesh_errors`` (exact integer edge functions), which reports
the largest error at valid cells, valid cells in no triangle and cells inside two triangles;
T-junctions, repeated vertices and edges shared more than twice come from the triangles alone
(``tests/tile_checks.conformity_defects``).  Speed: the same DEM with WORKERS=1 and WORKERS=2,
wall time of the whole qgis_process run, with the load average beside it (the machine is shared);
the target compares the same tiles (TILE_SIZE of the 2-worker layout), and 1 worker with the
larger tiles MEMORY_LIMIT gives it is shown for reference.
Vertices: ``simplify_grid`` on the 4097² terrain at ε = 1 % of relief against ``simplify_raster``
in 2 x 2 tiles and in the tiles MEMORY_LIMIT=1024 gives.

The report is printed and written to ``build/bench_tiles.md``; exit status 1 when a verified TIN
breaks ε, coverage or conformity.
"""

import argparse
import importlib.util
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
WORK = REPO / "build" / "bench_tiles"
REPORT = REPO / "build" / "bench_tiles.md"
CELL = 2.0  # metres
TOLERANCE = 5.0  # metres, the ε
MEMORY_LIMIT = 1024  # MiB
TARGET_PEAK_MIB = 1536
TARGET_VERTEX_RATIO = 1.03
TARGET_SPEEDUP = 1.6
WINDOW = 2000  # cells a side of the verification windows


def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


terrain = load("bench_terrain", REPO / "tests" / "terrain.py")


def import_project():
    bench_tin = load("bench_tin_module", REPO / "bench" / "bench_tin.py")
    bench_tin.import_project()
    sys.path.insert(0, str(REPO / "tests"))
    import tile_checks

    return bench_tin, tile_checks


COMPRESSED = ("TILED=YES", "COMPRESS=DEFLATE", "PREDICTOR=3", "BIGTIFF=YES")
NODATA = -9999.0
BAND_ROWS = 512  # rows the generator computes and writes at once


def terrain_scale(size):
    """Coarse-fractal cells a DEM cell, so that a ``size``² DEM spans the 4097² fractal once."""
    return 4096.0 / (size - 1)


def default_lakes(size):
    """The one round lake of the bench DEM, across tile seams: (row, col, radius) in cells."""
    return [(0.45 * size, 0.55 * size, 0.06 * size)]


def make_dem(path, size, scale=None, lakes=None, creation_options=COMPRESSED):
    """The bench DEM, written block by block as a tiled float32 GeoTIFF, unless a complete one is
    there.

    A 4097² fractal of 1000 m relief, bilinearly resampled at ``scale`` fractal cells a cell
    (:func:`terrain_scale` by default; a DEM larger than the fractal at a finer scale continues it
    mirrored, so the terrain stays continuous and alike), plus a 1025² fractal of 40 m tiled over
    it, with round ``lakes`` of nodata ((row, col, radius) cells, :func:`default_lakes` by default).
    The DEM is written under a temporary name and renamed; a stamp beside it (the parameters, the
    file's size, the elevation range) marks it complete, so an interrupted or different one is
    made again.  Returns the relief and whether the DEM was made (not reused).
    """
    from osgeo import gdal

    scale = terrain_scale(size) if scale is None else scale
    lakes = default_lakes(size) if lakes is None else lakes
    stamp = path.with_suffix(".json")
    wanted = {"size": size, "scale": scale, "lakes": [list(lake) for lake in lakes], "options": list(creation_options)}
    if path.exists() and stamp.exists():
        made = json.loads(stamp.read_text())
        if made.get("bytes") == path.stat().st_size and all(made.get(k) == v for k, v in wanted.items()):
            return made["relief"], False
    stamp.unlink(missing_ok=True)
    coarse = terrain.fractal_terrain(4097, seed=11)
    fine = terrain.fractal_terrain(1025, seed=12, relief=40.0)
    temporary = path.with_suffix(".part.tif")
    dataset = gdal.GetDriverByName("GTiff").Create(
        str(temporary), size, size, 1, gdal.GDT_Float32, list(creation_options)
    )
    dataset.SetGeoTransform((400000.0, CELL, 0.0, 5000000.0 + size * CELL, 0.0, -CELL))
    band = dataset.GetRasterBand(1)
    band.SetNoDataValue(NODATA)
    columns = np.arange(size)
    c0, fc = _mirrored(columns * scale)
    low, high = np.inf, -np.inf
    for top in range(0, size, BAND_ROWS):
        rows = np.arange(top, min(top + BAND_ROWS, size))
        r0, fr = _mirrored(rows * scale)
        # Bilinear in two passes: the coarse rows needed, along the columns, then between rows.
        needed, at = np.unique(np.concatenate([r0, r0 + 1]), return_inverse=True)
        along = coarse[needed][:, c0] * (1 - fc) + coarse[needed][:, c0 + 1] * fc
        z = along[at[: rows.size]] * (1 - fr)[:, None]
        z += along[at[rows.size :]] * fr[:, None]
        z += fine[rows % 1025][:, columns % 1025]
        for row, col, radius in lakes:
            inside = np.abs(rows - row) < radius
            if inside.any():
                z[inside] = np.where(
                    np.hypot(rows[inside, None] - row, columns[None, :] - col) < radius, NODATA, z[inside]
                )
        valid = z[z != NODATA]
        if valid.size:
            low, high = min(low, valid.min()), max(high, valid.max())
        band.WriteArray(z.astype(np.float32), 0, int(top))
    dataset = None
    os.replace(temporary, path)
    relief = float(high) - float(low)
    stamp.write_text(json.dumps({**wanted, "bytes": path.stat().st_size, "relief": relief}))
    return relief, True


def _mirrored(position):
    """Index and fraction into the 4097-point fractal of coarse ``position``s, mirrored at its ends."""
    folded = np.mod(position, 8192.0)
    folded = np.where(folded > 4096.0, 8192.0 - folded, folded)
    index = np.minimum(folded.astype(np.int64), 4095)
    return index, folded - index


def tree_rss_kib(pid):
    """RSS of ``pid`` and of ``pid`` with all its descendants, KiB."""
    total, own, children = 0, 0, {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    parent = int(stat.read().rsplit(")", 1)[1].split()[1])
                children.setdefault(parent, []).append(int(entry))
            except OSError:
                continue
    stack = [pid]
    while stack:
        current = stack.pop()
        try:
            with open(f"/proc/{current}/status") as status:
                for line in status:
                    if line.startswith("VmRSS:"):
                        rss = int(line.split()[1])
                        total += rss
                        own = rss if current == pid else own
        except OSError:
            pass
        stack += children.get(current, [])
    return own, total


@dataclass
class ProcessRun:
    """One ``qgis_process run``: its results, wall time, CPU time of the whole process tree (user
    and system, the workers' included), peak RSS of the whole tree and of qgis_process alone (MiB),
    log, and the load averages (1, 5, 15 min) before and after."""

    results: dict
    seconds: float
    cpu_seconds: float
    peak_mib: float
    own_peak_mib: float
    log: str
    load_before: tuple
    load_after: tuple


def qgis_process(arguments, profile):
    """Run ``qgis_process run demsimplifier:simplifydem`` with the plugin from a snapshot: a :class:`ProcessRun`."""
    env = dict(
        os.environ,
        QT_QPA_PLATFORM="offscreen",
        QGIS_CUSTOM_CONFIG_PATH=str(profile / "profile"),
        QGIS_PLUGINPATH=str(profile / "plugins"),
    )
    load_before = os.getloadavg()
    cpu_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    process = subprocess.Popen(
        ["qgis_process.bin", "run", "demsimplifier:simplifydem", "--json", "--", *arguments],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # The pipes are drained by threads, so that a long run's log never fills them and blocks it.
    drained = {}
    readers = [
        threading.Thread(target=lambda name, pipe: drained.__setitem__(name, pipe.read()), args=(name, pipe))
        for name, pipe in (("out", process.stdout), ("err", process.stderr))
    ]
    for reader in readers:
        reader.start()
    peak = own_peak = 0
    while process.poll() is None:
        own, total = tree_rss_kib(process.pid)
        peak, own_peak = max(peak, total), max(own_peak, own)
        time.sleep(0.1)
    for reader in readers:
        reader.join()
    process.wait()
    seconds = time.perf_counter() - started
    # Every process of the run was waited for (the workers by qgis_process), so its CPU is here.
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_seconds = cpu.ru_utime + cpu.ru_stime - cpu_before.ru_utime - cpu_before.ru_stime
    out, err = drained["out"], drained["err"]
    if process.returncode:
        raise RuntimeError(f"qgis_process failed:\n{err[-3000:]}")
    answer = json.loads(out)
    log = answer.get("log", {})
    lines = log.get("info", []) if isinstance(log, dict) else str(log).splitlines()
    return ProcessRun(
        answer["results"],
        seconds,
        cpu_seconds,
        peak / 1024.0,
        own_peak / 1024.0,
        "\n".join([err, *lines]),
        load_before,
        os.getloadavg(),
    )


def plugin_profile():
    root = Path(tempfile.mkdtemp(prefix="bench_tiles_"))
    (root / "plugins").mkdir()
    (root / "plugins" / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    env = dict(
        os.environ,
        QT_QPA_PLATFORM="offscreen",
        QGIS_CUSTOM_CONFIG_PATH=str(root / "profile"),
        QGIS_PLUGINPATH=str(root / "plugins"),
    )
    subprocess.run(
        ["qgis_process.bin", "plugins", "enable", "dem_simplifier"], env=env, check=True, capture_output=True
    )
    return root


# A PolygonZ triangle as OGR returns it in ISO WKB: byte order, type, 1 ring, 4 points of x, y, z.
TRIANGLE_WKB = b"\x01" + (1003).to_bytes(4, "little") + (1).to_bytes(4, "little") + (4).to_bytes(4, "little")
TRIANGLE_WKB_BYTES = len(TRIANGLE_WKB) + 4 * 3 * 8


def read_tin(gpkg, geotransform):
    """The triangles of the GeoPackage's first layer, read by OGR in batches: vertex cells
    (row, col), heights, and the (m, 3) vertex ids of the triangles."""
    from osgeo import ogr

    x0, dx, _, y0, _, dy = geotransform
    source = ogr.Open(str(gpkg))
    layer = source.GetLayer(0)
    geometry = layer.GetGeometryColumn() or "geometry"
    ids, corners = [], []
    for batch in layer.GetArrowStreamAsNumPy(["INCLUDE_FID=NO"]):
        ids.append(np.stack([batch["v1"], batch["v2"], batch["v3"]], axis=1).astype(np.int64))
        wkb = np.frombuffer(b"".join(batch[geometry]), dtype=np.uint8).reshape(-1, TRIANGLE_WKB_BYTES)
        if len(wkb) != len(ids[-1]) or (wkb[:, : len(TRIANGLE_WKB)] != np.frombuffer(TRIANGLE_WKB, np.uint8)).any():
            raise ValueError(f"{gpkg}: a geometry is not a triangle (PolygonZ of 4 points)")
        corners.append(wkb[:, len(TRIANGLE_WKB) :].copy().view("<f8").reshape(-1, 4, 3)[:, :3])
    triangles = np.concatenate(ids)
    corners = np.concatenate(corners)
    n = triangles.max() + 1
    vcol, vrow, vz = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n)
    vcol[triangles.ravel()] = np.rint((corners[:, :, 0].ravel() - x0) / dx - 0.5)
    vrow[triangles.ravel()] = np.rint((corners[:, :, 1].ravel() - y0) / dy - 0.5)
    vz[triangles.ravel()] = corners[:, :, 2].ravel()
    return vrow, vcol, vz, triangles


DEFECTS = (
    "t_junctions",
    "edges_over_two",
    "edges_twice_one_way",
    "zero_area",
    "mixed_orientation",
    "repeated_vertices",
)


def verify(dem, gpkg, bench_tin, tile_checks, tolerance):
    """Independent check of the written TIN, window by window (see the module docstring):
    the checks' counts, and whether the TIN breaks ε, coverage or conformity ("bad")."""
    from osgeo import gdal

    dataset = gdal.Open(str(dem))
    band = dataset.GetRasterBand(1)
    rows, cols = dataset.RasterYSize, dataset.RasterXSize
    vrow, vcol, vz, triangles = read_tin(gpkg, dataset.GetGeoTransform())
    defects = tile_checks.conformity_defects(vcol, vrow, triangles)
    # Each window tests the triangles whose bounding boxes meet it, found in its row of windows.
    rmin, rmax = vrow[triangles].min(axis=1), vrow[triangles].max(axis=1)
    cmin, cmax = vcol[triangles].min(axis=1), vcol[triangles].max(axis=1)
    worst, outside, overlap = 0.0, 0, 0
    for top in range(0, rows, WINDOW):
        band_rows = (rmax >= top) & (rmin < top + WINDOW)
        in_rows = np.flatnonzero(band_rows)
        for left in range(0, cols, WINDOW):
            h, w = min(WINDOW, rows - top), min(WINDOW, cols - left)
            z = band.ReadAsArray(left, top, w, h).astype(np.float64)
            valid = z != NODATA
            near = in_rows[(cmax[in_rows] >= left) & (cmin[in_rows] < left + w)]
            result = bench_tin.mesh_errors(z, valid, vrow - top, vcol - left, vz, triangles[near])
            worst = max(worst, result["max_error"])
            outside += result["outside_triangles"]
            overlap += result["overlap_cells"]
    checked = {"max_error": worst, "outside_triangles": outside, "overlap_cells": overlap, **defects}
    checked["bad"] = bool(worst > tolerance * (1 + 1e-9) or outside or overlap or any(checked[k] for k in DEFECTS))
    return checked


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=12000, help="side of the generated DEM (default 12000)")
    parser.add_argument("--skip-speed", action="store_true", help="no WORKERS=1 run")
    parser.add_argument("--skip-vertices", action="store_true", help="no 4097² vertex comparison")
    options = parser.parse_args()
    bench_tin, tile_checks = import_project()
    WORK.mkdir(parents=True, exist_ok=True)
    dem = WORK / f"dem{options.size}.tif"
    make_dem(dem, options.size)
    profile = plugin_profile()
    lines, failed = [], False

    def report(*new_lines):
        """Print the lines and rewrite the report with them, so a long run shows each row when measured."""
        lines.extend(new_lines)
        REPORT.write_text("\n".join(lines) + "\n")
        print("\n".join(new_lines), flush=True)

    report(
        f"# Tiled runs (issue 11), {options.size}² float32 DEM with a lake, ε = {TOLERANCE:g} m",
        "",
        "| target | measured | result |",
        "| --- | --- | --- |",
    )
    notes = []
    try:
        out = WORK / "tin.gpkg"
        out.unlink(missing_ok=True)
        run = qgis_process(
            [f"INPUT={dem}", "BAND=1", f"TOLERANCE={TOLERANCE}", f"MEMORY_LIMIT={MEMORY_LIMIT}", f"OUTPUT={out}"],
            profile,
        )
        results, seconds_2, peak, load_before = run.results, run.seconds, run.peak_mib, run.load_before
        tiled = [line.strip() for line in run.log.splitlines() if "Tiled run" in line]
        checked = verify(dem, out, bench_tin, tile_checks, TOLERANCE)
        bad = checked["bad"]
        failed |= bad
        report(
            f"| peak RSS of the whole qgis_process run, MEMORY_LIMIT={MEMORY_LIMIT}, ≤ {TARGET_PEAK_MIB} MiB | "
            f"{peak:.0f} MiB ({float(results['TILE_COUNT']):.0f} tiles, 2 workers, {seconds_2:.0f} s, load average "
            f"{load_before[0]:.1f} before) | {'PASS' if peak <= TARGET_PEAK_MIB else 'FAIL'} |",
            f"| independent check: max error ≤ ε, no uncovered valid cell, no overlap, no T-junction | "
            f"{checked['max_error']:.4f} m, {checked['outside_triangles']} uncovered, "
            f"{checked['overlap_cells']} overlaps, "
            f"{checked['t_junctions']} T-junctions | {'FAIL' if bad else 'PASS'} |",
        )
        notes += [
            f"TIN: {float(results['VERTEX_COUNT']):.0f} vertices, {float(results['TRIANGLE_COUNT']):.0f} triangles; "
            + "; ".join(t.strip() for t in tiled),
            f"Checks: {checked}",
        ]
        if not options.skip_vertices:
            report(vertex_row(bench_tin))
        if not options.skip_speed:
            # The same tiles on 1 worker (MEMORY_LIMIT alone would give 1 worker larger tiles), then
            # the tiles MEMORY_LIMIT gives 1 worker, for reference.
            from dem_simplifier.core.tiles import plan_tiles

            layout, _ = plan_tiles((options.size, options.size), memory_limit=MEMORY_LIMIT, workers=2)
            same_tiles = [f"TILE_SIZE={max(layout.tile_shape)}"]
            for name, extra in (("the same tiles", same_tiles), ("its own tiles from MEMORY_LIMIT", [])):
                out.unlink(missing_ok=True)
                run_1 = qgis_process(
                    [
                        f"INPUT={dem}",
                        "BAND=1",
                        f"TOLERANCE={TOLERANCE}",
                        f"MEMORY_LIMIT={MEMORY_LIMIT}",
                        "WORKERS=1",
                        *extra,
                        f"OUTPUT={out}",
                    ],
                    profile,
                )
                results_1, seconds_1, peak_1, load_1 = run_1.results, run_1.seconds, run_1.peak_mib, run_1.load_before
                speedup = seconds_1 / seconds_2
                verdict = ("PASS" if speedup >= TARGET_SPEEDUP else "FAIL") if extra else "reference"
                report(
                    f"| 2 workers ≥ {TARGET_SPEEDUP}× faster than 1, {name} | 1 worker "
                    f"{float(results_1['TILE_COUNT']):.0f} tiles: {seconds_1:.0f} s / {seconds_2:.0f} s = "
                    f"{speedup:.2f}× (load average {load_1[0]:.1f} / {load_before[0]:.1f} before each; 1 worker "
                    f"peak {peak_1:.0f} MiB) | {verdict} |"
                )
    finally:
        shutil.rmtree(profile, ignore_errors=True)
        report("", *notes)
    return 1 if failed else 0


def vertex_row(bench_tin):
    """Vertices of the 4097² terrain at 1 % of relief, tiled against whole."""
    from dem_simplifier.core.outputs import write_geotiff
    from dem_simplifier.core.sampling import read_dem
    from dem_simplifier.core.tiles import MemorySink, simplify_raster
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    path = WORK / "fractal4097.tif"
    if not path.exists():
        write_geotiff(path, terrain.fractal_terrain(4097), (0.0, 10.0, 0.0, 40970.0, 0.0, -10.0))
    tolerance = 10.0
    whole = len(simplify_grid(read_dem(path), tolerance).vertices)
    counts = {}
    for name, options in (
        ("2 x 2 tiles", {"tile_size": 2049, "workers": 2}),
        (f"MEMORY_LIMIT={MEMORY_LIMIT}", {"memory_limit": MEMORY_LIMIT, "workers": 2}),
    ):
        result = simplify_raster(path, tolerance, sinks=[MemorySink()], **options)
        counts[name] = (result.n_vertices, result.tile_count, result.n_seam_vertices)
    worst = max(count for count, _, _ in counts.values()) / whole
    detail = ", ".join(
        f"{name}: {count} ({tiles} tiles, {seam} on seams)" for name, (count, tiles, seam) in counts.items()
    )
    return (
        f"| tiled ≤ {TARGET_VERTEX_RATIO}× untiled vertices, 4097² at 1 % | untiled {whole}; {detail}; worst "
        f"{worst:.3f}× | {'PASS' if worst <= TARGET_VERTEX_RATIO else 'FAIL'} |"
    )


if __name__ == "__main__":
    sys.exit(main())
