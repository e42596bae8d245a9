"""Benchmark: the whole job, DEM file in and GeoPackage out, as a user runs it: a fresh
``qgis_process`` run of *Simplify DEM to TIN* against a fresh Python script that does the same with
pydelatin (issue 24).

Run from the repository root (``make bench BENCHES=job`` runs every case)::

    .venv/bin/python bench/bench_job.py                    # the three cases, 3 interleaved rounds
    .venv/bin/python bench/bench_job.py --quick            # the 600 x 600 DEM only, one round
    .venv/bin/python bench/bench_job.py --only fractal4097 --pct 1

Options: ``--only NAME`` (substring of a case's DEM name, repeatable), ``--pct P`` (only ε = P % of
relief, P in 0.2, 1; repeatable), ``--runs N`` (timed rounds, default 3; 1 with ``--quick``),
``--timeout S`` (per process, default 1800 s).

The cases are issue 24's: the 600 x 600 DEM ``gmt_tut_relief_colorado_rockies`` at ε = 0.2 % of its
relief, and the 4097 x 4097 fractal terrain of bench_tin.py at 1 % and 0.2 %, written once as a
Float64 GeoTIFF in UTM zone 13N (EPSG:32613, 10 m cells) into a temporary folder.  Every
measurement is the wall time of a whole fresh process (``time.perf_counter`` around it) and its
peak resident memory (``wait4``'s ``ru_maxrss``):

- *ours*: ``qgis_process run demsimplifier:simplifydem`` with the checkout enabled as plugin
  ``dem_simplifier`` in a throwaway profile (tests/process_checks.py ``plugin_environment``),
  default parameters but ``BAND=1``, ``TOLERANCE`` and ``OUTPUT`` (a ``.gpkg``).  QGIS's Python is
  the system one, which lacks the venv's numba; a folder linking the venv's numba and llvmlite goes
  on its ``PYTHONPATH``, as if numba were installed for QGIS, and the run's log is checked for the
  plugin's "numba is not installed" line.
- *start-up*: ``qgis_process run native:rasterlayerstatistics`` on a 65 x 65 GeoTIFF, in the same
  kind of profile without the plugin (the same profile but an empty plugin folder): QGIS's own
  start-up, Python and its Processing plugin included.  It is subtracted from ours; the plugin's
  own loading (numba's included) is not.  The same run with the plugin enabled is shown beside it,
  for what loading the plugin costs.
- *peer*: this file with ``--peer``, a fresh Python that reads the DEM with GDAL, runs pydelatin's
  ``Delatin(z, max_error=ε)``, and writes its triangles as PolygonZ features (map coordinates
  through the geotransform, geometry only) to a GeoPackage with OGR, in one transaction.

Before the rounds, ours and the peer run once untimed on the 65 x 65 raster (numba's cached machine
code, the plugin's and pydelatin's files in the page cache).  Each round runs start-up, start-up
with the plugin, ours and the peer one after the other, so all see the same machine load; the
report takes medians over the rounds.  The target is (ours − start-up) / peer ≤ 1.0.

Every output of the first round is read back with OGR and checked at every valid cell by
bench_tin.py's independent evaluator (``mesh_errors``): ours must be within ε, cover every valid
cell (outline mode), have its corners at cell centres and as many triangles as it reports;
pydelatin's error is reported (its heights are float32).  Later rounds must report the same counts.

The Markdown report is printed and written to ``build/bench_job.md``.  The exit status is 0 even
when the target is missed; 1 when one of our outputs fails its check, 3 when a case could not be
measured (a process failed, or an output could not be read back).
"""

import argparse
import atexit
import importlib.util
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
REPORT = REPO / "build" / "bench_job.md"
CASES = (  # issue 24's whole-job cases: DEM name and ε as a fraction of its relief
    ("gmt_tut_relief_colorado_rockies", 0.002),
    ("fractal4097", 0.01),
    ("fractal4097", 0.002),
)
TARGET_RATIO = 1.0  # (ours - start-up) / peer
RUNS = 3
TIMEOUT = 1800  # seconds per process
FRACTAL_SIZE = 4097
FRACTAL_EPSG = 32613  # UTM zone 13N
FRACTAL_ORIGIN = (440000.0, 4450000.0)  # its north-west corner, metres
TINY_SIZE = 65  # the start-up raster and the warm-up
STARTUP_ALGORITHM = "native:rasterlayerstatistics"
# ISO WKB of a triangle: byte order, type, ring count, point count, then 4 points (the ring closed).
WKB_HEADER = np.array([1], "<u1").tobytes() + np.array([1003, 1, 4], "<u4").tobytes()
WKB_TRIANGLE_BYTES = len(WKB_HEADER) + 4 * 3 * 8


# --------------------------------------------------------------------------------------------------
# The peer: a fresh Python script (this file with --peer)


def peer_job(dem_path, eps, output):
    """Read the DEM with GDAL, run pydelatin, write its triangles to a GeoPackage in one OGR
    transaction; prints the counts and the seconds of each step as JSON."""
    from osgeo import gdal, ogr
    from pydelatin import Delatin

    started = time.perf_counter()
    gdal.UseExceptions()
    ogr.UseExceptions()
    dataset = gdal.Open(dem_path)
    band = dataset.GetRasterBand(1)
    z = band.ReadAsArray()
    nodata = band.GetNoDataValue()
    if nodata is not None and np.any(z == nodata):
        raise ValueError(f"{dem_path} has nodata cells, which pydelatin cannot take")
    read = time.perf_counter()
    tin = Delatin(z, max_error=eps)
    vertices, triangles = tin.vertices, tin.triangles
    simplified = time.perf_counter()
    x0, dx, _, y0, _, dy = dataset.GetGeoTransform()
    # pydelatin's vertex (x, y) is cell (row, col) = (rows - 1 - y, x): its y axis points up.
    row = z.shape[0] - 1 - vertices[:, 1].astype(np.float64)
    xyz = np.column_stack([x0 + (vertices[:, 0] + 0.5) * dx, y0 + (row + 0.5) * dy, vertices[:, 2]])
    rings = xyz[np.concatenate([triangles, triangles[:, :1]], axis=1)].astype("<f8")
    blobs = np.empty((len(triangles), WKB_TRIANGLE_BYTES), np.uint8)
    blobs[:, : len(WKB_HEADER)] = np.frombuffer(WKB_HEADER, np.uint8)
    blobs[:, len(WKB_HEADER) :] = rings.reshape(len(triangles), -1).view(np.uint8)
    out = ogr.GetDriverByName("GPKG").CreateDataSource(output)
    layer = out.CreateLayer("tin", dataset.GetSpatialRef(), ogr.wkbPolygon25D)
    feature = ogr.Feature(layer.GetLayerDefn())
    out.StartTransaction()
    for blob in blobs:
        feature.SetFID(ogr.NullFID)
        feature.SetGeometryDirectly(ogr.CreateGeometryFromWkb(blob.tobytes()))
        layer.CreateFeature(feature)
    out.CommitTransaction()
    written = time.perf_counter()
    out = None  # closing writes the spatial index
    counts = {"vertices": len(vertices), "triangles": len(triangles), "self_max_error": float(tin.error)}
    steps = {"read_s": read - started, "delatin_s": simplified - read, "write_s": written - simplified}
    steps["close_s"] = time.perf_counter() - written
    print(json.dumps(dict(counts, **steps)))


# --------------------------------------------------------------------------------------------------
# Inputs and environments


def write_geotiff(path, z):
    """``z`` as a Float64 GeoTIFF of SYNTHETIC_CELL cells from FRACTAL_ORIGIN, in FRACTAL_EPSG."""
    from bench_tin import SYNTHETIC_CELL
    from osgeo import gdal, osr

    gdal.UseExceptions()
    x0, y0 = FRACTAL_ORIGIN
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(FRACTAL_EPSG)
    dataset = gdal.GetDriverByName("GTiff").Create(str(path), z.shape[1], z.shape[0], 1, gdal.GDT_Float64)
    dataset.SetGeoTransform((x0, SYNTHETIC_CELL, 0.0, y0, 0.0, -SYNTHETIC_CELL))
    dataset.SetProjection(srs.ExportToWkt())
    dataset.GetRasterBand(1).WriteArray(z)
    dataset = None


def fractal_geotiff(workdir, size):
    """tests/terrain.py's fractal terrain (seed 0, as bench_tin.py makes it) as a GeoTIFF in
    ``workdir``, written on first use."""
    from bench_tin import import_terrain

    path = Path(workdir) / f"fractal{size}.tif"
    if not path.exists():
        write_geotiff(path, import_terrain().fractal_terrain(size, seed=0))
    return path


def dem_path(name, workdir):
    """The GeoTIFF of a case's DEM: a bundled or shared one, or the fractal; None when missing."""
    from bench_tin import BUNDLED_DEMS, SHARED_DEMS

    if name == f"fractal{FRACTAL_SIZE}":
        return fractal_geotiff(workdir, FRACTAL_SIZE)
    for folder in (BUNDLED_DEMS, SHARED_DEMS):
        if (folder / f"{name}.tif").exists():
            return folder / f"{name}.tif"
    return None


def numba_for_qgis(workdir):
    """A folder linking this Python's numba and llvmlite (packages and metadata), for QGIS's
    Python to import them as if installed there; None when this Python has no numba."""
    if importlib.util.find_spec("numba") is None:
        return None
    folder = Path(workdir) / "numba_site"
    folder.mkdir()
    for name in ("numba", "llvmlite"):
        package = Path(importlib.util.find_spec(name).origin).parent
        for source in [package, *package.parent.glob(f"{name}-*.dist-info")]:
            (folder / source.name).symlink_to(source, target_is_directory=source.is_dir())
    return folder


def environments(workdir):
    """The processes' environments: ``plugin``, qgis_process with plugin dem_simplifier enabled in
    a throwaway profile; ``qgis``, the same profile with an empty plugin folder (QGIS alone);
    ``peer``, the peer's Python; and whether numba was linked for QGIS's Python."""
    from checkout import import_checkout

    import_checkout("")
    from process_checks import plugin_environment

    profile, plugins, empty = (Path(workdir) / name for name in ("profile", "plugins", "no_plugins"))
    for folder in (profile, plugins, empty):
        folder.mkdir()
    (plugins / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    variables = {"GDAL_PAM_ENABLED": "NO"}  # no .aux.xml statistics beside the DEMs
    numba_site = numba_for_qgis(workdir)
    if numba_site is not None:
        variables["PYTHONPATH"] = os.pathsep.join(filter(None, [str(numba_site), os.environ.get("PYTHONPATH")]))
    plugin = plugin_environment(plugins, profile, **variables)
    plugin.pop("DEM_SIMPLIFIER_COMPILED", None)  # the compiled loops as a user gets them
    envs = {"plugin": plugin, "qgis": dict(plugin, QGIS_PLUGINPATH=str(empty))}
    envs["peer"] = dict(os.environ, GDAL_PAM_ENABLED="NO")
    return envs, numba_site is not None


# --------------------------------------------------------------------------------------------------
# Runs


def timed_process(command, env, log_stem, timeout):
    """Run ``command`` in a fresh process: (wall seconds, peak resident MiB, stdout), stdout and
    stderr kept in ``log_stem``.out/.err; raises RuntimeError, with stderr's end, when it fails."""
    out_path, err_path = Path(f"{log_stem}.out"), Path(f"{log_stem}.err")
    with open(out_path, "w") as stdout, open(err_path, "w") as stderr:
        started = time.perf_counter()
        process = subprocess.Popen(command, env=env, stdout=stdout, stderr=stderr)
        timer = threading.Timer(timeout, process.send_signal, (signal.SIGKILL,))
        timer.start()
        try:
            _, status, usage = os.wait4(process.pid, 0)  # wait4: this process's own peak memory
        finally:
            timer.cancel()
        seconds = time.perf_counter() - started
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        tail = " | ".join(err_path.read_text(errors="replace").strip().splitlines()[-4:])
        killed = " (killed after the timeout)" if process.returncode == -signal.SIGKILL else ""
        raise RuntimeError(f"{command[0]} exit {process.returncode}{killed}: {tail}")
    return seconds, usage.ru_maxrss / 1024.0, out_path.read_text()  # ru_maxrss: KiB on Linux


def run_ours(env, dem, eps, output, log_stem, timeout):
    from process_checks import QGIS_PROCESS

    command = [QGIS_PROCESS, "run", "demsimplifier:simplifydem", "--json", "--"]
    command += [f"INPUT={dem}", "BAND=1", f"TOLERANCE={eps!r}", f"OUTPUT={output}"]
    seconds, peak, stdout = timed_process(command, env, log_stem, timeout)
    answer = json.loads(stdout)
    info = answer.get("log", {}).get("info", [])
    return {
        "seconds": seconds,
        "peak_mb": peak,
        "results": answer["results"],
        "numba_missing": any("numba is not installed" in line for line in info),
        "summary": next((line for line in info if line.startswith("TIN of")), ""),  # the plugin's own line
        "qgis_version": answer.get("qgis_version"),
    }


def run_startup(env, tiny, output, log_stem, timeout):
    from process_checks import QGIS_PROCESS

    command = [QGIS_PROCESS, "run", STARTUP_ALGORITHM, "--", f"INPUT={tiny}", "BAND=1", f"OUTPUT_HTML_FILE={output}"]
    seconds, peak, _ = timed_process(command, env, log_stem, timeout)
    return {"seconds": seconds, "peak_mb": peak}


def run_peer(env, dem, eps, output, log_stem, timeout):
    command = [sys.executable, os.path.abspath(__file__), "--peer", str(dem), repr(eps), str(output)]
    seconds, peak, stdout = timed_process(command, env, log_stem, timeout)
    return dict(json.loads(stdout), seconds=seconds, peak_mb=peak)


# --------------------------------------------------------------------------------------------------
# Checks of the outputs


def read_triangles(path):
    """The corners (m, 3, 3: x, y, z) of every triangle of the PolygonZ layer of a GeoPackage, read
    feature by feature with OGR (GDAL 3.6's Arrow stream returns empty geometries for the blobs
    GDAL itself writes, with x, y, z envelopes)."""
    from osgeo import ogr

    ogr.UseExceptions()
    dataset = ogr.Open(str(path))
    layers = [dataset.GetLayer(i) for i in range(dataset.GetLayerCount())]
    polygons = [layer for layer in layers if ogr.GT_Flatten(layer.GetGeomType()) == ogr.wkbPolygon]
    if len(polygons) != 1:
        raise ValueError(f"{path}: {len(polygons)} polygon layers, expected 1")
    layer = polygons[0]
    definition = layer.GetLayerDefn()
    layer.SetIgnoredFields([definition.GetFieldDefn(i).GetName() for i in range(definition.GetFieldCount())])
    blobs = b"".join(feature.GetGeometryRef().ExportToIsoWkb() for feature in layer)
    if len(blobs) % WKB_TRIANGLE_BYTES:
        raise ValueError(f"{path}: a geometry other than a triangle (ISO WKB PolygonZ, one ring of 4 points)")
    blobs = np.frombuffer(blobs, np.uint8).reshape(-1, WKB_TRIANGLE_BYTES)
    header = np.frombuffer(WKB_HEADER, np.uint8)
    if not (blobs[:, : len(header)] == header).all():
        raise ValueError(f"{path}: a geometry other than a triangle (ISO WKB PolygonZ, one ring of 4 points)")
    ring = np.ascontiguousarray(blobs[:, len(header) :]).view("<f8").reshape(-1, 4, 3)
    if not (ring[:, 3] == ring[:, 0]).all():
        raise ValueError(f"{path}: a ring that does not close")
    return ring[:, :3]


def check_output(path, grid, eps):
    """The independent evaluator's verdict on the triangles of a GeoPackage against the DEM
    (bench_tin.mesh_errors over every valid cell), with how far a corner lies from a cell centre."""
    from bench_tin import coverable_cells, mesh_errors

    corners = read_triangles(path).reshape(-1, 3)
    x0, dx, _, y0, _, dy = grid.geotransform
    col = (corners[:, 0] - x0) / dx - 0.5
    row = (corners[:, 1] - y0) / dy - 0.5
    vcol, vrow = np.rint(col).astype(np.int64), np.rint(row).astype(np.int64)
    triangles = np.arange(len(corners)).reshape(-1, 3)
    verdict = mesh_errors(
        grid.z, grid.valid, vrow, vcol, corners[:, 2], triangles, coverable_cells(grid.valid, "outline")
    )
    verdict["off_centre_cells"] = float(max(np.abs(col - vcol).max(initial=0), np.abs(row - vrow).max(initial=0)))
    verdict["triangles"] = len(triangles)
    verdict["vertices"] = len(np.unique(vrow * grid.shape[1] + vcol))
    return verdict


def our_problems(ours, verdict, eps):
    """What is wrong with our output, as short phrases (none for a correct one)."""
    from bench_tin import REL_SLACK

    bad = []
    if verdict["max_error"] > eps * (1 + REL_SLACK):
        bad.append(f"verified error {verdict['max_error']:.6g} > ε {eps:.6g}")
    if verdict["uncovered"] or verdict["outside_triangles"]:
        bad.append(f"{verdict['uncovered']} valid cells uncovered, {verdict['outside_triangles']} in no triangle")
    if verdict["overlap_cells"] or verdict["degenerate"] or verdict["not_coverable"]:
        bad.append(
            f"{verdict['overlap_cells']} overlap cells, {verdict['degenerate']} zero-area triangles, "
            f"{verdict['not_coverable']} nodata centres covered against the mode"
        )
    if verdict["off_centre_cells"] > 1e-6:
        bad.append(f"a corner {verdict['off_centre_cells']:.3g} cells off its cell centre")
    results = ours["results"]
    if verdict["triangles"] != results["TRIANGLE_COUNT"] or verdict["vertices"] != results["VERTEX_COUNT"]:
        bad.append(
            f"{verdict['triangles']} triangles and {verdict['vertices']} corners read back, "
            f"{results['TRIANGLE_COUNT']} and {results['VERTEX_COUNT']} reported"
        )
    if abs(results["MAX_ERROR"] - verdict["max_error"]) > 1e-9 * max(1.0, eps):
        bad.append(f"MAX_ERROR {results['MAX_ERROR']:.6g} ≠ verified {verdict['max_error']:.6g}")
    return bad


# --------------------------------------------------------------------------------------------------
# Report


def median(runs, key="seconds"):
    values = [run[key] for run in runs]
    return float(np.median(values)) if values else None


def build_report(cases, meta, notes):
    from bench_tin import fmt_num as fmt

    lines = ["# DEM Simplifier whole-job benchmark", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items()]
    lines += [
        "- Seconds: wall time of whole fresh processes, medians over the rounds; ours is `qgis_process run "
        "demsimplifier:simplifydem` writing a GeoPackage, start-up is `qgis_process run "
        f"{STARTUP_ALGORITHM}` on a {TINY_SIZE}² raster without the plugin, the peer a Python script "
        "reading the DEM with GDAL, running pydelatin and writing its triangles with OGR in one transaction.",
        "",
        "## Whole job",
        "",
        "| dem | ε (% relief) | ours s | start-up s | start-up with the plugin s | ours − start-up s | peer s "
        f"| (ours − start-up) / peer | target ≤ {TARGET_RATIO:g} | ours peak MiB | peer peak MiB | rounds |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|",
    ]
    for case in cases:
        label = (
            f"| {case['name']} {case['rows']}×{case['cols']} | {fmt(case['eps'], 4)} ({case['fraction'] * 100:g} %) |"
        )
        if case.get("error"):
            lines.append(f"{label} FAILED: {case['error'][:200]} |" + " |" * 9)
            continue
        ours, startup, plugin, peer = (median(case[key]) for key in ("ours", "startup", "startup_plugin", "peer"))
        ratio = (ours - startup) / peer
        lines.append(
            f"{label} {fmt(ours)} | {fmt(startup)} | {fmt(plugin)} | {fmt(ours - startup)} | {fmt(peer)} | "
            f"{ratio:.2f}× | {'met' if ratio <= TARGET_RATIO else 'missed'} | "
            f"{fmt(median(case['ours'], 'peak_mb'), 4)} | {fmt(median(case['peer'], 'peak_mb'), 4)} | "
            f"{len(case['ours'])} |"
        )
    lines += [
        "",
        "## Outputs, read back and checked at every valid cell",
        "",
        "The first round's GeoPackages, read with OGR and checked by bench_tin.py's evaluator.",
        "",
        "| dem | ε | ours V | ours triangles | ours MAX_ERROR | ours verified max err | ours check | "
        "pydelatin V | pydelatin triangles | pydelatin verified max err | pydelatin uncovered |",
        "|---|---|---:|---:|---:|---:|---|---:|---:|---:|---:|",
    ]
    for case in cases:
        if case.get("error") or "verify" not in case:
            continue
        ours, peer = case["ours"][0]["results"], case["peer"][0]
        mine, theirs = case["verify"], case["verify_peer"]
        eps = case["eps"]
        lines.append(
            f"| {case['name']} | {case['fraction'] * 100:g} % | {ours['VERTEX_COUNT']} | {ours['TRIANGLE_COUNT']} | "
            f"{ours['MAX_ERROR']:.6g} | {mine['max_error']:.6g} ({mine['max_error'] / eps:.4f}ε) | "
            f"{'; '.join(case['problems']) or 'ok'} | {peer['vertices']} | {peer['triangles']} | "
            f"{theirs['max_error']:.6g} ({theirs['max_error'] / eps:.4f}ε) | {theirs['uncovered']} |"
        )
    if notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in notes]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------------
# Main


def measure_case(case, envs, workdir, tiny, runs, timeout, log):
    """Every round of one case, then the checks of its first outputs (into ``case``)."""
    steps = {
        "startup": lambda stem: run_startup(envs["qgis"], tiny, f"{stem}.html", stem, timeout),
        "startup_plugin": lambda stem: run_startup(envs["plugin"], tiny, f"{stem}.html", stem, timeout),
        "ours": lambda stem: run_ours(envs["plugin"], case["path"], case["eps"], f"{stem}.gpkg", stem, timeout),
        "peer": lambda stem: run_peer(envs["peer"], case["path"], case["eps"], f"{stem}.gpkg", stem, timeout),
    }
    stem = Path(workdir) / f"{case['name']}_{case['fraction']}"
    for key in steps:
        case[key] = []
    for round_ in range(runs):
        for key, step in steps.items():
            result = step(f"{stem}_{key}_{round_}")
            case[key].append(result)
            log(f"{case['name']} {case['fraction'] * 100:g} % round {round_ + 1}: {key} {result['seconds']:.2f} s")
    first_ours, first_peer = f"{stem}_ours_0.gpkg", f"{stem}_peer_0.gpkg"
    later = [(r["results"]["TRIANGLE_COUNT"], p["triangles"]) for r, p in zip(case["ours"], case["peer"])]
    if len(set(later)) != 1:
        case.setdefault("notes", []).append(f"the rounds' triangle counts differ: {later}")
    from bench_tin import load_grid

    grid = load_grid({"kind": "tif", "path": str(case["path"])})
    case["verify"] = check_output(first_ours, grid, case["eps"])
    case["verify_peer"] = check_output(first_peer, grid, case["eps"])
    case["problems"] = our_problems(case["ours"][0], case["verify"], case["eps"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="the 600 x 600 DEM only, one round")
    parser.add_argument("--only", action="append", metavar="NAME", help="only cases whose DEM name contains NAME")
    parser.add_argument(
        "--pct", action="append", type=float, choices=sorted({f * 100 for _, f in CASES}), help="only this ε, in %%"
    )
    parser.add_argument("--runs", type=int, help=f"timed rounds (default {RUNS}; 1 with --quick)")
    parser.add_argument("--timeout", type=float, default=TIMEOUT, help=f"seconds per process (default {TIMEOUT})")
    parser.add_argument("--peer", nargs=3, metavar=("DEM", "EPS", "OUTPUT"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.peer:
        dem, eps, output = args.peer
        peer_job(dem, float(eps), output)
        return 0

    started = time.perf_counter()
    from bench_tin import core_fingerprint, git_description, load_grid, threads_note, versions

    runs = args.runs or (1 if args.quick else RUNS)
    wanted = [
        (name, fraction)
        for name, fraction in CASES
        if (not args.quick or not name.startswith("fractal"))
        and (not args.only or any(n.lower() in name.lower() for n in args.only))
        and (not args.pct or any(abs(fraction * 100 - p) < 1e-9 for p in args.pct))
    ]
    if not wanted:
        print("no case matches the options", file=sys.stderr)
        return 2
    workdir = tempfile.mkdtemp(prefix="dem_bench_job_")
    atexit.register(shutil.rmtree, workdir, True)
    load_before = os.getloadavg()
    core_before, git_before = core_fingerprint(), git_description()

    def log(text):
        print(f"[{time.perf_counter() - started:7.1f}s] {text}", file=sys.stderr, flush=True)

    tiny = fractal_geotiff(workdir, TINY_SIZE)
    envs, numba_linked = environments(workdir)
    notes = []
    # The warm-up, untimed: ε = 0.2 % of the tiny raster's relief reaches the fit and the flips.
    tiny_grid = load_grid({"kind": "tif", "path": str(tiny)})
    tiny_eps = 0.002 * float(np.ptp(tiny_grid.z[tiny_grid.valid]))
    warm_stem = Path(workdir) / "warm_up"
    warm = run_ours(envs["plugin"], tiny, tiny_eps, f"{warm_stem}_ours.gpkg", f"{warm_stem}_ours", args.timeout)
    peer_warm = run_peer(envs["peer"], tiny, tiny_eps, f"{warm_stem}_peer.gpkg", f"{warm_stem}_peer", args.timeout)
    log(f"warm-up: ours {warm['seconds']:.2f} s, peer {peer_warm['seconds']:.2f} s")
    if warm["numba_missing"]:
        notes.insert(
            0, "**the plugin ran without numba** (its log says numba is not installed): ours is the numpy code"
        )

    cases = []
    exit_code = 0
    for name, fraction in wanted:
        path = dem_path(name, workdir)
        if path is None:
            notes.append(f"{name}: not found in resources/sample_dem or ../shared/data/dems, skipped")
            continue
        grid = load_grid({"kind": "tif", "path": str(path)})
        values = grid.z[grid.valid]
        case = {
            "name": name,
            "fraction": fraction,
            "path": path,
            "rows": grid.shape[0],
            "cols": grid.shape[1],
            "eps": fraction * float(values.max() - values.min()),
        }
        del grid, values
        cases.append(case)
        try:
            measure_case(case, envs, workdir, tiny, runs, args.timeout, log)
        except (RuntimeError, ValueError, KeyError) as error:
            case["error"] = f"{type(error).__name__}: {error}"
            notes.append(f"{name} at {fraction * 100:g} %: {case['error']}")
            exit_code = 3
            continue
        notes += [f"{name} at {fraction * 100:g} %: {note}" for note in case.get("notes", [])]
        if case["problems"]:
            notes.append(f"OURS on {name} at {fraction * 100:g} %: " + "; ".join(case["problems"]))
            exit_code = max(exit_code, 1)
        if any(run["results"].get("TILE_COUNT", 1) != 1 for run in case["ours"]):
            notes.append(f"{name} at {fraction * 100:g} %: ours ran tiled (TILE_COUNT > 1)")
        peer = case["peer"][0]
        notes.append(
            f"{name} at {fraction * 100:g} %: the plugin's log (round 1): {case['ours'][0]['summary']!r}; "
            f"the peer's steps (round 1): read {peer['read_s']:.2f} s, pydelatin {peer['delatin_s']:.2f} s, "
            f"features {peer['write_s']:.2f} s, closing (GDAL fills the spatial index) {peer['close_s']:.2f} s"
        )
        for key in ("startup", "startup_plugin", "ours", "peer"):
            notes.append(
                f"{name} at {fraction * 100:g} %: {key} runs "
                + ", ".join(f"{run['seconds']:.2f}" for run in case[key])
                + " s"
            )
    core_after = core_fingerprint()
    if core_after != core_before:
        notes.insert(
            0,
            f"**core/ changed during the run** (core hash {core_before} -> {core_after}, git {git_before} -> "
            f"{git_description()}): results mix library versions; run again",
        )
    meta = {
        "core": f"git {git_before}, core/**/*.py hash {core_before}",
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"numpy {np.__version__}, QGIS {warm['qgis_version']}",
        "threads": threads_note(),
        "versions": versions(),
        "numba in qgis_process": ("this Python's, linked onto QGIS's PYTHONPATH" if numba_linked else "none")
        + ("; **the plugin's log says it is missing**" if warm["numba_missing"] else ""),
        "warm-up (untimed)": f"ours {warm['seconds']:.2f} s, peer {peer_warm['seconds']:.2f} s on {TINY_SIZE}²",
        "rounds": runs,
        "total wall": f"{time.perf_counter() - started:.0f} s",
        "load average (1 min) before / after": f"{load_before[0]:.2f} / {os.getloadavg()[0]:.2f}",
    }
    report = build_report(cases, meta, notes)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(report)
    print(report)
    print(f"written {REPORT}; exit status {exit_code}", file=sys.stderr)
    return exit_code


if __name__ == "__main__":
    sys.exit(main())
