"""Benchmark: tiled runs (issue 11) — memory of a whole ``qgis_process`` run on a 12 000² DEM under
MEMORY_LIMIT=1024, the vertices tiling costs on the 4097² terrain, and 2 workers against 1.

Run from the repository root (``make bench BENCHES=tiles``)::

    .venv/bin/python bench/bench_tiles.py            # the issue's targets (about 15 minutes)
    .venv/bin/python bench/bench_tiles.py --size 4000 --skip-speed   # smaller, quicker

The 12 000 × 12 000 float32 DEM (144 M cells) is generated block by block into
``build/bench_tiles/`` (a 4097² fractal of 1000 m relief, bilinearly upsampled, plus a 1025²
fractal of 40 m tiled over it, and a round lake of nodata across tile seams), so the generator
never holds it either.  ``qgis_process run demsimplifier:simplifydem`` runs on it in a fresh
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
import shutil
import subprocess
import sys
import tempfile
import time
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


def make_dem(path, size):
    """The bench DEM, written block by block as a tiled, compressed float32 GeoTIFF."""
    from osgeo import gdal

    if path.exists():
        return
    coarse = terrain.fractal_terrain(4097, seed=11)
    fine = terrain.fractal_terrain(1025, seed=12, relief=40.0)
    driver = gdal.GetDriverByName("GTiff")
    temporary = path.with_suffix(".part.tif")
    dataset = driver.Create(
        str(temporary), size, size, 1, gdal.GDT_Float32, ["TILED=YES", "COMPRESS=DEFLATE", "PREDICTOR=3", "BIGTIFF=YES"]
    )
    dataset.SetGeoTransform((400000.0, CELL, 0.0, 5000000.0 + size * CELL, 0.0, -CELL))
    band = dataset.GetRasterBand(1)
    band.SetNoDataValue(-9999.0)
    scale = 4096.0 / (size - 1)
    for top in range(0, size, 512):
        rows = np.arange(top, min(top + 512, size))
        r, c = np.meshgrid(rows * scale, np.arange(size) * scale, indexing="ij")
        r0, c0 = np.minimum(r.astype(int), 4095), np.minimum(c.astype(int), 4095)
        fr, fc = r - r0, c - c0
        z = (1 - fr) * ((1 - fc) * coarse[r0, c0] + fc * coarse[r0, c0 + 1]) + fr * (
            (1 - fc) * coarse[r0 + 1, c0] + fc * coarse[r0 + 1, c0 + 1]
        )
        z += fine[rows[:, None] % 1025, np.arange(size)[None, :] % 1025]
        lake = np.hypot(rows[:, None] - 0.45 * size, np.arange(size)[None, :] - 0.55 * size) < 0.06 * size
        z[lake] = -9999.0
        band.WriteArray(z.astype(np.float32), 0, int(top))
    dataset = None
    os.replace(temporary, path)


def tree_rss_kib(pid):
    """RSS of ``pid`` and all its descendants, KiB."""
    total, children = 0, {}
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
                        total += int(line.split()[1])
        except OSError:
            pass
        stack += children.get(current, [])
    return total


def qgis_process(arguments, profile):
    """Run ``qgis_process run`` with the plugin from a snapshot; returns (results, seconds, peak MiB, log)."""
    env = dict(
        os.environ,
        QT_QPA_PLATFORM="offscreen",
        QGIS_CUSTOM_CONFIG_PATH=str(profile / "profile"),
        QGIS_PLUGINPATH=str(profile / "plugins"),
    )
    started = time.perf_counter()
    process = subprocess.Popen(
        ["qgis_process.bin", "run", "demsimplifier:simplifydem", "--json", "--", *arguments],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    peak = 0
    while process.poll() is None:
        peak = max(peak, tree_rss_kib(process.pid))
        time.sleep(0.1)
    out, err = process.communicate()
    seconds = time.perf_counter() - started
    if process.returncode:
        raise RuntimeError(f"qgis_process failed:\n{err[-3000:]}")
    answer = json.loads(out)
    log = answer.get("log", {})
    lines = log.get("info", []) if isinstance(log, dict) else str(log).splitlines()
    return answer["results"], seconds, peak / 1024.0, "\n".join([err, *lines])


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


def verify(dem, gpkg, bench_tin, tile_checks):
    """Independent check of the written TIN, window by window (see the module docstring)."""
    from osgeo import gdal, ogr

    dataset = gdal.Open(str(dem))
    band = dataset.GetRasterBand(1)
    x0, dx, _, y0, _, dy = dataset.GetGeoTransform()
    rows, cols = dataset.RasterYSize, dataset.RasterXSize
    source = ogr.Open(str(gpkg))
    layer = source.GetLayer(0)
    triangles, corners = [], []
    for feature in layer:
        ring = feature.GetGeometryRef().GetGeometryRef(0)
        corners.append(ring.GetPoints()[:3])
        triangles.append((feature.GetField("v1"), feature.GetField("v2"), feature.GetField("v3")))
    triangles = np.array(triangles, dtype=np.int64)
    corners = np.array(corners)
    n = triangles.max() + 1
    vcol, vrow, vz = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n)
    vcol[triangles.ravel()] = np.rint((corners[:, :, 0].ravel() - x0) / dx - 0.5)
    vrow[triangles.ravel()] = np.rint((corners[:, :, 1].ravel() - y0) / dy - 0.5)
    vz[triangles.ravel()] = corners[:, :, 2].ravel()
    defects = tile_checks.conformity_defects(vcol, vrow, triangles)
    rmin, rmax = vrow[triangles].min(axis=1), vrow[triangles].max(axis=1)
    cmin, cmax = vcol[triangles].min(axis=1), vcol[triangles].max(axis=1)
    worst, outside, overlap = 0.0, 0, 0
    for top in range(0, rows, WINDOW):
        for left in range(0, cols, WINDOW):
            h, w = min(WINDOW, rows - top), min(WINDOW, cols - left)
            z = band.ReadAsArray(left, top, w, h).astype(np.float64)
            valid = z != -9999.0
            near = (rmax >= top) & (rmin < top + h) & (cmax >= left) & (cmin < left + w)
            result = bench_tin.mesh_errors(z, valid, vrow - top, vcol - left, vz, triangles[near])
            worst = max(worst, result["max_error"])
            outside += result["outside_triangles"]
            overlap += result["overlap_cells"]
    return {"max_error": worst, "outside_triangles": outside, "overlap_cells": overlap, **defects}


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
        load_before = os.getloadavg()
        results, seconds_2, peak, log = qgis_process(
            [f"INPUT={dem}", "BAND=1", f"TOLERANCE={TOLERANCE}", f"MEMORY_LIMIT={MEMORY_LIMIT}", f"OUTPUT={out}"],
            profile,
        )
        tiled = [line.strip() for line in log.splitlines() if "Tiled run" in line]
        checked = verify(dem, out, bench_tin, tile_checks)
        bad = (
            checked["max_error"] > TOLERANCE * (1 + 1e-9)
            or checked["outside_triangles"]
            or checked["overlap_cells"]
            or any(
                checked[k]
                for k in (
                    "t_junctions",
                    "edges_over_two",
                    "edges_twice_one_way",
                    "zero_area",
                    "mixed_orientation",
                    "repeated_vertices",
                )
            )
        )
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
                load_1 = os.getloadavg()
                results_1, seconds_1, peak_1, _ = qgis_process(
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
