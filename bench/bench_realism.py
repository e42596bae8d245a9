"""Benchmark: removing pits within uncertainty (core.realism) against SAGA's and GRASS's sink fills,
the 1.5D profile's speed, and the extrema heuristic's gap to the optimum.

Run from the repository root (``make bench BENCHES=realism``)::

    .venv/bin/python bench/bench_realism.py           # full run, with the 4097 x 4097 terrain
    .venv/bin/python bench/bench_realism.py --quick   # no 4097 x 4097 terrain, smaller gap study

Pits.  Every DEM (the bundled ones, ../shared/data/dems/*.tif, and synthetic fractal terrains of
1025² and 4097² cells) gets a constant uncertainty of ±0.5 % of its relief.  Each method runs in a
fresh process from a GeoTIFF to a raster file, timed as a whole (wall seconds, and peak resident
memory from ``/usr/bin/time``):

- ours: ``remove_extrema(mode="pits")``, 8-connected, edges and nodata draining, Float32 output
  (read, choose, write; the core call alone is also reported; numba's cache of compiled loops is
  filled by the smaller DEMs that run first);
- SAGA "Fill Sinks (Wang & Liu)" (ta_preprocessor 4) and "Fill Sinks XXL (Wang & Liu)"
  (ta_preprocessor 5), minimum slope 0;
- GRASS ``r.fill.dir`` (import, fill, export, in a temporary location).

On the 4097² terrain ours and SAGA's XXL fill run 3 times, interleaved (the machine's load hits
both alike), and the targets compare medians: wall time ≤ 1.0 × SAGA XXL's, peak ≤ 1 GiB; both are
printed as ratios to every peer of the same run.

The fills remove every pit but change cells without bound; ours moves no cell by more than its
uncertainty and leaves only the pits no choice inside the intervals can remove (Gray et al.'s
optimum).  Every result is measured by this script the same way: pits left (8-connected local
minimum plateaus not touching the edge or nodata), cells changed, largest change.

Profile.  ``shortest_path_profile`` on 100 000 vertices (core time, median of 3).

Gap.  The heuristic for pits and peaks together (alternating Gray et al.'s exact passes) against
brute force over Claim 4's values on random Delaunay TINs of up to 10 vertices, and against the
exact dynamic program of Theorem 3 on random triangulated polygons of up to 16 vertices.

The Markdown report is printed and written to ``build/bench_realism.md``.
"""

import argparse
import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from checkout import import_checkout

REPO = Path(__file__).resolve().parents[1]
SHARED_DEMS = REPO.parent / "shared" / "data" / "dems"
BUNDLED_DEMS = REPO / "resources" / "sample_dem"
REPORT = REPO / "build" / "bench_realism.md"
UNCERTAINTY_FRACTION = 0.005
TARGET_DEM = "fractal4097"
TARGET_TIME_RATIO = 1.0  # ours / SAGA Fill Sinks XXL on TARGET_DEM, medians of interleaved runs
TARGET_PEAK_MB = 1024.0  # ours' peak resident memory on TARGET_DEM
TARGET_REPEATS = 3  # interleaved runs of ours and SAGA Fill Sinks XXL on TARGET_DEM
TARGET_PROFILE_SECONDS = 1.0
PROFILE_VERTICES = 100_000
TIMEOUT = 3600
GRASS_TIMEOUT = 600  # r.fill.dir takes far longer than the others on the 4097² terrain


def import_project():
    """``dem_simplifier`` and the test helpers importable (:func:`checkout.import_checkout`)."""
    import_checkout("")


def write_tif(path, z, geotransform, nodata=None):
    from osgeo import gdal

    dataset = gdal.GetDriverByName("GTiff").Create(
        str(path), z.shape[1], z.shape[0], 1, gdal.GDT_Float32, ["TILED=YES", "BIGTIFF=IF_SAFER"]
    )
    dataset.SetGeoTransform(geotransform)
    band = dataset.GetRasterBand(1)
    if nodata is not None:
        band.SetNoDataValue(nodata)
    band.WriteArray(z.astype(np.float32))
    dataset = None


def discover_dems(quick, workdir):
    from terrain import fractal_terrain

    dems = []
    seen = set()
    for folder in (BUNDLED_DEMS, SHARED_DEMS):
        for path in sorted(folder.glob("*.tif")) if folder.is_dir() else []:
            if path.name not in seen:
                seen.add(path.name)
                dems.append((path.stem, path))
    for size in (1025,) if quick else (1025, 4097):
        path = Path(workdir) / f"fractal{size}.tif"
        write_tif(path, fractal_terrain(size, seed=0), (0.0, 10.0, 0.0, size * 10.0, 0.0, -10.0), nodata=-9999.0)
        dems.append((f"fractal{size}", path))
    return dems


def child(dem_path, output, delta):
    """Our method in this (fresh) process: read, choose, write; prints the core seconds."""
    import_project()
    from dem_simplifier.core.outputs import write_geotiff
    from dem_simplifier.core.realism import constant_intervals, remove_extrema
    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem_path)
    started = time.perf_counter()
    result = remove_extrema(grid, constant_intervals(grid.z, delta), "pits", dtype=np.float32)
    core = time.perf_counter() - started
    write_geotiff(output, np.where(grid.valid, result.z, np.nan), grid.geotransform, nodata=-9999.0)
    print(json.dumps({"core_seconds": core}))


def timed(command, timeout=TIMEOUT):
    """Run ``command`` under /usr/bin/time -v: (ok, wall seconds, peak MiB, stdout, stderr tail).

    The command runs in a session of its own, so that a timeout ends it with all its children.
    """
    started = time.perf_counter()
    proc = subprocess.Popen(
        ["/usr/bin/time", "-v", *command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return False, float("nan"), float("nan"), "", [f"timeout after {timeout} s"]
    wall = time.perf_counter() - started
    peak = float("nan")
    for line in stderr.splitlines():
        if "Maximum resident set size" in line:
            peak = int(line.split()[-1]) / 1024.0
    return proc.returncode == 0, wall, peak, stdout, stderr.strip().splitlines()[-3:]


def run_methods(name, dem_path, delta, workdir, repeats=1):
    """Every method's output file and measurements for one DEM; ours and SAGA's XXL fill run
    ``repeats`` times, interleaved, and keep the median wall time and the largest peak."""
    out = Path(workdir) / name
    out.mkdir(exist_ok=True)
    saga = shutil.which("saga_cmd")
    ours = out / "ours.tif"
    ours_command = [sys.executable, __file__, "--child", str(dem_path), str(ours), repr(delta)]

    def saga_command(tool, path):
        return ["saga_cmd", "ta_preprocessor", tool, "-ELEV", str(dem_path), "-FILLED", str(path), "-MINSLOPE", "0"]

    repeated = {"ours": []}
    if saga:
        repeated["saga_xxl"] = []
    for _ in range(repeats):
        repeated["ours"].append(timed(ours_command))
        if saga:
            repeated["saga_xxl"].append(timed(saga_command("5", out / "saga_xxl.sdat")))
    runs = {}
    for key, results in repeated.items():
        ok = all(result[0] for result in results)
        walls = [result[1] for result in results]
        runs[key] = dict(
            ok=ok,
            wall=float(np.median(walls)),
            walls=walls,
            peak=max(result[2] for result in results),
            path=ours if key == "ours" else out / "saga_xxl.sdat",
            tail=next((result[4] for result in results if not result[0]), results[-1][4]),
        )
    runs["ours"]["core"] = (
        float(
            np.median([json.loads(result[3].strip().splitlines()[-1])["core_seconds"] for result in repeated["ours"]])
        )
        if runs["ours"]["ok"]
        else float("nan")
    )
    if saga:
        path = out / "saga.sdat"
        ok, wall, peak, _, tail = timed(saga_command("4", path))
        runs["saga"] = dict(ok=ok, wall=wall, walls=[wall], peak=peak, path=path, tail=tail)
    if shutil.which("grass"):
        path = out / "grass.tif"
        script = (
            f"r.in.gdal -o input={dem_path} output=dem --quiet && g.region raster=dem && "
            f"r.fill.dir input=dem output=filled direction=direction --quiet && "
            f"r.out.gdal input=filled output={path} type=Float32 --quiet"
        )
        # An XY location: the fill needs no projection, and some DEMs have none.
        ok, wall, peak, _, tail = timed(
            ["grass", "--tmp-location", "XY", "--exec", "bash", "-c", script], GRASS_TIMEOUT
        )
        runs["grass"] = dict(ok=ok, wall=wall, walls=[wall], peak=peak, path=path, tail=tail)
    return runs


def measure(dem_path, result_path):
    """Pits left (8-connected, edges and nodata drain), cells changed, largest change."""
    from osgeo import gdal

    from dem_simplifier.core.realism.extrema import count_extrema
    from dem_simplifier.core.realism.graph import GridGraph
    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem_path)
    dataset = gdal.Open(str(result_path))
    values = dataset.GetRasterBand(1).ReadAsArray().astype(np.float64)
    valid = grid.valid & np.isfinite(values) & (values > -9000)
    graph = GridGraph(valid, 8)
    pits = count_extrema(graph, np.where(valid, values, 0.0), boundary_drains=True).n_minima
    change = np.abs(values - grid.z.astype(np.float32).astype(np.float64))[valid]
    return pits, int(np.count_nonzero(change > 0)), float(change.max(initial=0.0)), int(grid.valid.sum() - valid.sum())


def pits_before(dem_path):
    from dem_simplifier.core.realism.extrema import count_extrema
    from dem_simplifier.core.realism.graph import GridGraph
    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem_path)
    return count_extrema(GridGraph(grid.valid, 8), grid.z, boundary_drains=True).n_minima, np.ptp(grid.z[grid.valid])


def profile_timing():
    from dem_simplifier.core.realism.profile import shortest_path_profile

    rng = np.random.default_rng(0)
    x = np.cumsum(rng.random(PROFILE_VERTICES) + 0.1)
    z = np.cumsum(rng.normal(size=PROFILE_VERTICES))
    seconds = []
    for _ in range(3):
        started = time.perf_counter()
        shortest_path_profile(x, z - 1.0, z + 1.0)
        seconds.append(time.perf_counter() - started)
    return float(np.median(seconds))


def claim4_optimum(graph, lo, hi):
    from dem_simplifier.core.realism.extrema import count_extrema

    values = np.unique(np.concatenate([lo, hi]))
    choices = [values[(values >= a) & (values <= b)] for a, b in zip(lo, hi)]
    return min(count_extrema(graph, np.array(z)).n_extrema for z in itertools.product(*choices))


def gap_study(quick):
    """Gaps of the heuristic: (against brute force on TINs, against the polygon DP)."""
    from scipy.spatial import Delaunay

    from dem_simplifier.core.realism.elevation_choice import alternate_extrema
    from dem_simplifier.core.realism.extrema import count_extrema
    from dem_simplifier.core.realism.graph import tin_graph
    from dem_simplifier.core.realism.polygon import fewest_extrema_polygon

    rng = np.random.default_rng(1)
    tin_gaps, polygon_gaps, tin_seconds = [], [], []
    for n in range(5, 11):
        for _ in range(4 if quick else 12):
            triangles = Delaunay(rng.random((n, 2))).simplices
            graph = tin_graph(n, triangles)
            centre = rng.integers(0, 5, n).astype(float)
            half = rng.integers(0, 2, n).astype(float)
            lo, hi = centre - half, centre + half
            started = time.perf_counter()
            z = alternate_extrema(graph, lo, hi, centre)
            tin_seconds.append(time.perf_counter() - started)
            tin_gaps.append(count_extrema(graph, z).n_extrema - claim4_optimum(graph, lo, hi))
    for n in range(6, 17, 2):
        for _ in range(3 if quick else 10):
            corners = list(range(n))
            triangles = []
            while len(corners) > 3:
                i = int(rng.integers(len(corners)))
                triangles.append((corners[i - 1], corners[i], corners[(i + 1) % len(corners)]))
                del corners[i]
            triangles = np.array(triangles + [tuple(corners)])
            graph = tin_graph(n, triangles)
            centre = rng.normal(size=n) * 2
            lo, hi = centre - rng.random(n), centre + rng.random(n)
            _, optimum = fewest_extrema_polygon(triangles, lo, hi)
            z = alternate_extrema(graph, lo, hi, centre)
            polygon_gaps.append(count_extrema(graph, z).n_extrema - optimum)
    return np.array(tin_gaps), np.array(polygon_gaps), float(np.median(tin_seconds))


def gap_line(gaps):
    counts = np.bincount(gaps, minlength=1)
    misses = "".join(f", +{k} in {c}" for k, c in enumerate(counts) if k and c)
    return (
        f"{len(gaps)} cases: optimal in {counts[0]} ({100 * counts[0] / len(gaps):.0f} %){misses}; "
        f"largest gap {gaps.max()}, mean {gaps.mean():.2f} extrema"
    )


def target_lines(target):
    """The targets on TARGET_DEM (wall time against SAGA's XXL fill, peak memory) and ours as
    ratios to every peer of the same run, as Markdown lines."""
    ours = target.get("ours")
    if not ours or not ours["ok"]:
        return []
    lines = [f"| target ({TARGET_DEM}) | measured | result |", "|---|---|---|"]
    xxl = target.get("saga_xxl")
    if xxl and xxl["ok"]:
        ratio = ours["wall"] / xxl["wall"]
        lines.append(
            f"| wall ≤ {TARGET_TIME_RATIO:g} × SAGA Fill Sinks XXL (medians of {len(ours['walls'])}) | "
            f"{ours['wall']:.2f} s vs {xxl['wall']:.2f} s = {ratio:.2f}× | "
            f"{'PASS' if ratio <= TARGET_TIME_RATIO else 'FAIL'} |"
        )
    else:
        lines.append(f"| wall ≤ {TARGET_TIME_RATIO:g} × SAGA Fill Sinks XXL | SAGA not run (saga_cmd missing) | n/a |")
    lines.append(
        f"| peak ≤ {TARGET_PEAK_MB / 1024:g} GiB | {ours['peak']:.0f} MiB | "
        f"{'PASS' if ours['peak'] <= TARGET_PEAK_MB else 'FAIL'} |"
    )
    lines.append("")
    peers = [(method, run) for method, run in target.items() if method != "ours" and run["ok"]]
    if peers:
        lines.append(f"| ours / peer on {TARGET_DEM} | wall | peak memory |")
        lines.append("|---|---:|---:|")
        for method, run in peers:
            lines.append(f"| {method} | {ours['wall'] / run['wall']:.2f}× | {ours['peak'] / run['peak']:.2f}× |")
        lines.append("")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--child", nargs=3, metavar=("DEM", "OUTPUT", "DELTA"))
    args = parser.parse_args(argv)
    if args.child:
        child(args.child[0], args.child[1], float(args.child[2]))
        return 0
    import_project()
    workdir = tempfile.mkdtemp(prefix="bench_realism_")
    rows, target = [], {}
    try:
        for name, path in discover_dems(args.quick, workdir):
            before, relief = pits_before(path)
            delta = UNCERTAINTY_FRACTION * relief
            runs = run_methods(name, path, delta, workdir, TARGET_REPEATS if name == TARGET_DEM else 1)
            for method, run in runs.items():
                if run["ok"]:
                    pits, changed, largest, lost = measure(path, run["path"])
                else:
                    pits = changed = largest = lost = None
                rows.append((name, delta, before, method, run, pits, changed, largest, lost))
                if name == TARGET_DEM:
                    target[method] = run
            print(f"{name}: done", flush=True)
        profile_seconds = profile_timing()
        tin_gaps, polygon_gaps, heuristic_seconds = gap_study(args.quick)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)

    lines = ["# Realistic elevations: pits within uncertainty vs SAGA and GRASS fills", ""]
    lines.append(
        f"Uncertainty ±{100 * UNCERTAINTY_FRACTION:g} % of each DEM's relief; pits are 8-connected local "
        "minimum plateaus not touching the edge or nodata. Seconds are whole runs (read, compute, write); "
        f"ours' core call in brackets; on {TARGET_DEM}, ours and SAGA XXL give medians of {TARGET_REPEATS} "
        "interleaved runs. Peak is the resident set's maximum."
    )
    lines.append("")
    lines.append("| dem | ± | pits before | method | pits left | cells changed | max change | seconds | peak MiB |")
    lines.append("|---|---:|---:|---|---:|---:|---:|---:|---:|")
    for name, delta, before, method, run, pits, changed, largest, _lost in rows:
        seconds = f"{run['wall']:.2f}" + (f" ({run['core']:.2f})" if method == "ours" and run["ok"] else "")
        if not run["ok"]:
            lines.append(
                f"| {name} | {delta:.3g} | {before} | {method} | failed: {' '.join(run['tail'])[:80]} | | | | |"
            )
            continue
        lines.append(
            f"| {name} | {delta:.3g} | {before} | {method} | {pits} | {changed} | {largest:.4g} | {seconds} | "
            f"{run['peak']:.0f} |"
        )
    lines.append("")
    lines.extend(target_lines(target))
    lines.append(
        f"Profile: shortest path through {PROFILE_VERTICES} intervals in {profile_seconds:.3f} s of core time "
        f"(target ≤ {TARGET_PROFILE_SECONDS:g} s: {'PASS' if profile_seconds <= TARGET_PROFILE_SECONDS else 'FAIL'})."
    )
    lines.append("")
    lines.append("Heuristic for pits and peaks together (NP-hard), gap in extrema to the optimum:")
    lines.append("")
    lines.append(
        f"- random Delaunay TINs, 5-10 vertices, vs brute force over Claim 4: {gap_line(tin_gaps)} "
        f"(median {1000 * heuristic_seconds:.1f} ms a TIN);"
    )
    lines.append(
        f"- random triangulated polygons, 6-16 vertices, vs the Theorem 3 dynamic program: {gap_line(polygon_gaps)}."
    )
    report = "\n".join(lines) + "\n"
    REPORT.parent.mkdir(exist_ok=True)
    REPORT.write_text(report)
    print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
