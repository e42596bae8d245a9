"""Benchmark: DEM Simplifier's ``simplify_grid``, technique by technique, against pydelatin (and
pymartini, for reference), and its direct GeoPackage writer against QGIS's feature writer.

Run from the repository root (``make bench BENCHES=tin`` runs the full table)::

    .venv/bin/python bench/bench_tin.py            # full run (about half an hour)
    .venv/bin/python bench/bench_tin.py --quick    # no 4097 x 4097 terrain, no repeats
    .venv/bin/python bench/bench_tin.py --only jacksboro --only fractal1025
    .venv/bin/python bench/bench_tin.py --only fractal4097 --pct 1 --no-martini

Options: ``--only NAME`` (substring of a DEM name, repeatable), ``--pct P`` (only ε = P % of relief,
P in 0.2, 1, 3; repeatable), ``--no-martini``, ``--no-numpy``, ``--timeout S`` (per method run, default
1800 s).

For every DEM and every tolerance ε = 0.2 %, 1 % and 3 % of the DEM's relief (max - min of its valid
cells) each method runs in a fresh Python process, so that the peak resident memory (VmHWM) that
process reports is that method's alone; loading the DEM happens in that process too, the same way for
every method.  Our methods are core's refinement with its techniques one by one: ``greedy`` (vertices
at their samples, Delaunay: what pydelatin does), ``fit`` (free vertex elevations, the Chebyshev star
fit), ``flip`` (data-dependent edge flips), ``decimate`` (vertices removed after the refinement),
``optimized`` (fit and flips) and ``smallest`` (all three: the default).  Wall time covers
the simplification call only; for ours it includes core's own independent check inside
``simplify_grid``, and it follows a warm-up run on a 65 x 65 corner that loads the compiled loops
(numba; its seconds are reported apart, as pydelatin's import is left out of its time).  Ours
split their scans and fits over the cores the process may use (``core.batching``; the report's
header says how many, ``DEM_SIMPLIFIER_THREADS=1`` runs them on one); pydelatin runs on one.  The target
cells (4097 x 4097 at 1 % and 0.2 %, the 600 x 600 DEM at 0.2 %) are timed 3 times for ``optimized``,
``smallest`` and pydelatin, interleaved; the targets use the default's medians.  Every mesh is then checked by the
evaluator in this file, which is independent of ``core``: it rasterizes each triangle over the cell
centres of its bounding box with exact integer edge functions and interpolates barycentrically, so it
reports the largest vertical error over *all* valid cells (and counts valid cells no triangle covers).

The numba-off column: the default method runs once more in a child whose environment has
``DEM_SIMPLIFIER_COMPILED=0`` (core/compiled.py then never imports numba), on every DEM and ε (the
target cells 3 times, interleaved with the other two), and its TIN is verified like every other.
The child reports whether the compiled loops were on and whether numba got imported, and a digest
of its mesh, which the report compares with the numba run's (core promises the same TIN bit for
bit).  Issue 24's target is numpy / numba ≤ 2.5× in wall time at the target cells.  ``--no-numpy``
skips the column; without numba installed it is skipped too, the default being numpy already.

DEMs with voids also run the default in every nodata mode (holes, outline, fill), with the
coverage each promises; a synthetic coast (tests/terrain.py ``coastal_terrain``) is one of them.
The GeoPackage rows write the ``optimized`` TIN of the 600 x 600 DEM at 0.2 % (about 446 k
triangles) and of the 4097 x 4097 terrain at 1 %, directly (core.gpkg; the median of 3 writes) and
through QGIS's ``QgsVectorFileWriter`` feature by feature, as the feature sink does (once).

pydelatin cannot handle nodata: voids are filled with the value of the nearest valid cell before
it runs, and its error is measured on valid cells only.  Its vertices come back as
``(x = col, y = rows - 1 - row, z)`` (flipped in y) with float32 z; the mesh is checked as it is,
with its own float32 vertex heights.  pymartini needs a ``2**k + 1`` square float32 grid, so other
grids are padded by repeating their edges; its ``max_error`` is not a strict bound (it only looks at
hypotenuse midpoints), so its rows are shown for reference only.

The Markdown report is printed and written to ``build/bench_tin.md``.  The exit status is 0 even when a
performance target is missed; it is 1 when a verified error of one of *our* meshes exceeds ε (or a
valid cell is left uncovered, or ``within_tolerance`` is False), and 3 when our simplifier fails to run.
"""

import argparse
import atexit
import importlib.util
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from checkout import import_checkout

import_checkout()
from dem_simplifier.core.dem_options import DEFAULT_METHOD  # noqa: E402  (the checkout's: import_checkout)

REPO = Path(__file__).resolve().parents[1]
SHARED_DEMS = REPO.parent / "shared" / "data" / "dems"
BUNDLED_DEMS = REPO / "resources" / "sample_dem"
REPORT = REPO / "build" / "bench_tin.md"

FRACTIONS = (0.002, 0.01, 0.03)  # ε as a fraction of the DEM's relief
OURS = ("greedy", "fit", "flip", "decimate", "optimized", "smallest")  # techniques one by one, then combined
DEFAULT = DEFAULT_METHOD
# Timed as often as the default at the target cells, for the record (the default's targets are its own).
TIMED_REFERENCES = tuple(method for method in ("optimized", "smallest") if method != DEFAULT)
RATIO_COLUMNS = (DEFAULT, *TIMED_REFERENCES, "greedy")  # vertices / pydelatin's, in the first table
NODATA_MODES = ("holes", "outline", "fill")  # the default, outline, is the DEFAULT row itself
# Targets of issue 24 (the vertex ratios and times of the default) and issue 8 (the rest).
TARGET_MEDIAN_VERTEX_RATIO = 0.62  # the default / pydelatin, median over DEMs without voids x ε
TARGET_MAX_VERTEX_RATIO = 0.95  # and in every single case
TIME_TARGETS = (
    ("fractal4097", 0.01, 0.35),
    ("fractal4097", 0.002, 1.0),
    ("gmt_tut_relief_colorado_rockies", 0.002, 1.5),
)
PEAK_TARGETS = (("fractal4097", 0.002, DEFAULT, 614.0), ("fractal4097", 0.002, "smallest", 1024.0))  # MiB
TARGET_GPKG_SECONDS = 2.0  # for about 446 k triangles
TARGET_GROWTH_EXPONENT = 1.1  # wall time 1025² -> 4097² at 1 %, against the cell count
TARGET_RUNS = 3  # the timing targets use the median of this many runs (fresh processes each)
# The numba-off column: DEFAULT in a child with the compiled loops switched off (core/compiled.py).
NUMPY = f"{DEFAULT} numpy"
TARGET_NUMPY_RATIO = 2.5  # issue 24: numba off / numba on, wall time at the TIME_TARGETS cells
GPKG_CASES = (("gmt_tut_relief_colorado_rockies", 0.002), ("fractal4097", 0.01))
SYNTHETIC_CELL = 10.0  # metres; synthetic grids get a north-up geotransform with this cell size
CHILD_TIMEOUT = 1800  # default seconds per (method, DEM, ε) process; --timeout changes it
# A verified error above ε by more than this relative slack (float rounding) counts as a failure.
REL_SLACK = 1e-9


# --------------------------------------------------------------------------------------------------
# Imports of the project


def import_project():
    """Import ``dem_simplifier.core`` from the checkout (:func:`checkout.import_checkout`)."""
    import_checkout()
    import dem_simplifier.core.sampling as sampling

    return sampling


def import_terrain():
    """The synthetic terrain module ``tests/terrain.py``, loaded from its file."""
    spec = importlib.util.spec_from_file_location("bench_terrain", REPO / "tests" / "terrain.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def synthetic_geotransform(size):
    return (0.0, SYNTHETIC_CELL, 0.0, size * SYNTHETIC_CELL, 0.0, -SYNTHETIC_CELL)


def load_grid(dem):
    """The DemGrid of a DEM description, loaded the same way for every method."""
    sampling = import_project()
    if dem["kind"] == "tif":
        return sampling.read_dem(dem["path"])
    z = np.load(dem["path"])
    return sampling.grid_from_array(z, synthetic_geotransform(z.shape[0]))


# --------------------------------------------------------------------------------------------------
# Memory


def proc_status_mb(key):
    """A ``/proc/self/status`` field (VmHWM, VmRSS) in MiB."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"{key} missing from /proc/self/status")


# --------------------------------------------------------------------------------------------------
# Independent evaluator


def mesh_errors(z, valid, vrow, vcol, vz, triangles, coverable=None, max_cells=4_000_000, piece_cells=1_000_000):
    """Largest |TIN - DEM| over the valid cells of ``z`` for a mesh whose vertices are cell centres.

    Parameters
    ----------
    z, valid : (rows, cols) float and bool arrays: the DEM and its valid-cell mask.
    vrow, vcol : (n,) integer grid positions of the vertices (may lie outside the grid, e.g. padding).
    vz : (n,) float vertex heights, as the mesh holds them.
    triangles : (m, 3) vertex ids, either orientation.
    coverable : (rows, cols) bool, optional: cells whose centres triangles may cover (the nodata
        mode's); nodata centres inside triangles elsewhere are counted as not_coverable.

    Returns a dict: max_error, where (row, col) of the worst cell, uncovered (valid cells that are
    neither a vertex nor in a triangle), outside_triangles (valid cells in no triangle),
    not_coverable (nodata centres in a triangle outside ``coverable``), isolated_vertices (vertices
    of no triangle), nodata_inside (invalid cells inside or on a triangle), overlap_cells (excess
    hits of cells strictly inside more than one triangle), degenerate (zero-area triangles), checked
    (cell-triangle pairs tested).
    """
    rows, cols = z.shape
    z = np.ascontiguousarray(z, dtype=np.float64).ravel()
    valid = np.ascontiguousarray(valid, dtype=bool).ravel()
    coverable = valid if coverable is None else np.ascontiguousarray(coverable, dtype=bool).ravel()
    vrow = np.asarray(vrow, dtype=np.int64)
    vcol = np.asarray(vcol, dtype=np.int64)
    vz = np.asarray(vz, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    if tri.size and (tri.min() < 0 or tri.max() >= len(vrow)):
        raise ValueError("triangle refers to a missing vertex")
    R = vrow[tri]
    C = vcol[tri]
    area2 = (C[:, 1] - C[:, 0]) * (R[:, 2] - R[:, 0]) - (C[:, 2] - C[:, 0]) * (R[:, 1] - R[:, 0])
    degenerate = int(np.count_nonzero(area2 == 0))
    keep = area2 != 0
    R, C, area2, tri = R[keep], C[keep], area2[keep], tri[keep]
    sign = np.sign(area2)
    ZV = vz[tri]
    rmin = np.maximum(R.min(axis=1), 0)
    rmax = np.minimum(R.max(axis=1), rows - 1)
    cmin = np.maximum(C.min(axis=1), 0)
    cmax = np.minimum(C.max(axis=1), cols - 1)
    height = np.maximum(rmax - rmin + 1, 0)
    width = np.maximum(cmax - cmin + 1, 0)
    # Split tall bounding boxes into row bands ("pieces") so one huge triangle never makes a huge batch.
    band = np.maximum(1, piece_cells // np.maximum(width, 1))
    n_pieces = np.where(height * width > 0, -(-height // band), 0)
    piece_tri = np.repeat(np.arange(len(tri)), n_pieces)
    piece_k = np.arange(piece_tri.size) - np.repeat(np.cumsum(n_pieces) - n_pieces, n_pieces)
    piece_r0 = rmin[piece_tri] + piece_k * band[piece_tri]
    piece_h = np.minimum(band[piece_tri], rmax[piece_tri] + 1 - piece_r0)
    piece_w = width[piece_tri]
    piece_n = piece_h * piece_w
    ends = np.cumsum(piece_n)

    covered = np.zeros(rows * cols, dtype=bool)
    # A vertex is a sample of the mesh even when no triangle uses it (core counts such isolated
    # vertices, e.g. on one-cell-wide strips between voids, as covered): its error is |vz - z|.
    used = np.zeros(len(vrow), dtype=bool)
    used[tri.ravel()] = True
    on_grid = (vrow >= 0) & (vrow < rows) & (vcol >= 0) & (vcol < cols)
    vflat = vrow[on_grid] * cols + vcol[on_grid]
    covered[vflat] = True
    vertex_err = np.where(valid[vflat], np.abs(vz[on_grid] - z[vflat]), -1.0)
    best = float(vertex_err.max(initial=-1.0))
    where = divmod(int(vflat[np.argmax(vertex_err)]), cols) if best >= 0 else (-1, -1)
    strict_seen = np.zeros(rows * cols, dtype=bool)
    strict_hits = 0
    nodata_inside = 0
    not_coverable = 0
    in_triangle = np.zeros(rows * cols, dtype=bool)
    checked = 0
    start = 0
    while start < piece_tri.size:
        before = ends[start - 1] if start else 0
        stop = max(int(np.searchsorted(ends, before + max_cells, side="right")), start + 1)
        p = slice(start, stop)
        counts = piece_n[p]
        total = int(counts.sum())
        checked += total
        owner = np.repeat(np.arange(stop - start), counts)
        k = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
        w = piece_w[p][owner]
        dr = k // w
        rr = piece_r0[p][owner] + dr
        t = piece_tri[p][owner]
        cc = cmin[t] + (k - dr * w)
        del k, dr, w, owner
        Rt, Ct, s = R[t], C[t], sign[t]
        # Edge functions = barycentric weights times 2*area, exact in int64, made >= 0 inside.
        w0 = s * ((Ct[:, 2] - Ct[:, 1]) * (rr - Rt[:, 1]) - (Rt[:, 2] - Rt[:, 1]) * (cc - Ct[:, 1]))
        w1 = s * ((Ct[:, 0] - Ct[:, 2]) * (rr - Rt[:, 2]) - (Rt[:, 0] - Rt[:, 2]) * (cc - Ct[:, 2]))
        w2 = s * ((Ct[:, 1] - Ct[:, 0]) * (rr - Rt[:, 0]) - (Rt[:, 1] - Rt[:, 0]) * (cc - Ct[:, 0]))
        del Rt, Ct, s
        inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
        strict = (w0 > 0) & (w1 > 0) & (w2 > 0)
        flat = rr * cols + cc
        del rr, cc
        covered[flat[inside]] = True
        in_triangle[flat[inside]] = True
        nodata_inside += int(np.count_nonzero(~valid[flat[inside]]))
        not_coverable += int(np.count_nonzero(~coverable[flat[inside]]))
        # Overlap check: a cell strictly inside two triangles is hit twice, so the hit count exceeds
        # the number of distinct strictly-interior cells.
        sflat = flat[strict]
        strict_hits += sflat.size
        strict_seen[sflat] = True
        del sflat, strict
        sel = np.nonzero(inside)[0]
        sel = sel[valid[flat[sel]]]
        if sel.size:
            tt = t[sel]
            zt = ZV[tt]
            interp = (w0[sel] * zt[:, 0] + w1[sel] * zt[:, 1] + w2[sel] * zt[:, 2]) / np.abs(area2[tt])
            err = np.abs(interp - z[flat[sel]])
            i = int(np.argmax(err))
            if err[i] > best:
                best = float(err[i])
                where = divmod(int(flat[sel[i]]), cols)
        del w0, w1, w2, inside, flat, t, sel
        start = stop
    uncovered = int(np.count_nonzero(valid & ~covered))
    return {
        "max_error": best if best >= 0 else float("nan"),
        "where": [int(where[0]), int(where[1])],
        "uncovered": uncovered,
        "overlap_cells": int(strict_hits - np.count_nonzero(strict_seen)),
        "degenerate": degenerate,
        "nodata_inside": nodata_inside,
        "not_coverable": not_coverable,
        "outside_triangles": int(np.count_nonzero(valid & ~in_triangle)),
        "isolated_vertices": int(np.count_nonzero(~used)),
        "checked": checked,
    }


# --------------------------------------------------------------------------------------------------
# Methods (each run in a child process)


def coverable_cells(valid, nodata_mode):
    """The cells a nodata mode lets triangles cover (outline tolerance 1), by definition."""
    from scipy import ndimage

    if nodata_mode == "fill":
        return np.ones_like(valid)
    if nodata_mode == "holes":
        return valid
    return ndimage.maximum_filter(valid, size=3, mode="constant")


def warm_up(grid, eps, method, nodata_mode):
    """Run ours once on a corner of ``grid``, so that the compiled loops (numba, and their machine
    code cached on disk) are loaded before the timer, as pydelatin's extension is imported before
    its own; returns the seconds that took (reported apart)."""
    from dem_simplifier.core.sampling import DemGrid
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    corner = (slice(0, 65), slice(0, 65))
    # numba compiles a kernel per array type: the corner's arrays are contiguous and as writable
    # as the grid's, and its ε small against its own relief, so the run reaches the fit and the
    # flips too (a corner smoother than ε at the whole DEM's scale only scanned).
    arrays = []
    for whole in (grid.z, grid.valid):
        part = np.ascontiguousarray(whole[corner])
        part.setflags(write=whole.flags.writeable)
        arrays.append(part)
    small = DemGrid(z=arrays[0], valid=arrays[1], geotransform=grid.geotransform)
    t0 = time.perf_counter()
    if np.count_nonzero(small.valid) >= 3:
        relief = float(np.ptp(small.z[small.valid]))
        try:
            simplify_grid(small, min(eps, 0.002 * relief) or eps, method=method, nodata_mode=nodata_mode)
        except ValueError:  # a corner of collinear valid cells: nothing to warm
            pass
    return time.perf_counter() - t0


def mesh_digest(*arrays):
    """A short hash of a mesh's arrays, to tell whether two runs made the same TIN bit for bit."""
    import hashlib

    digest = hashlib.sha256()
    for array in arrays:
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()[:16]


def run_ours(grid, eps, method=DEFAULT, nodata_mode="outline"):
    from dem_simplifier.core.compiled import use_compiled
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    warmup_seconds = warm_up(grid, eps, method, nodata_mode)
    t0 = time.perf_counter()
    tin = simplify_grid(grid, eps, method=method, nodata_mode=nodata_mode)
    seconds = time.perf_counter() - t0
    peak = proc_status_mb("VmHWM")
    vrow = np.asarray(tin.vertex_row, dtype=np.int64)
    vcol = np.asarray(tin.vertex_col, dtype=np.int64)
    verts = np.asarray(tin.vertices, dtype=np.float64)
    # Every vertex is at the centre of a cell; greedy vertices are valid samples at their DEM z.
    inside = (vrow >= 0) & (vrow < grid.shape[0]) & (vcol >= 0) & (vcol < grid.shape[1])
    vr, vc = np.clip(vrow, 0, grid.shape[0] - 1), np.clip(vcol, 0, grid.shape[1] - 1)
    x0, dx, _, y0, _, dy = grid.geotransform
    on_data = grid.valid[vr, vc] & inside
    checks = {
        "vertices_outside_grid": int(np.count_nonzero(~inside)),
        "vertices_on_invalid_cells": int(np.count_nonzero(~grid.valid[vr, vc] & inside))
        if nodata_mode == "holes"
        else 0,
        "vertex_z_mismatch": float(np.max(np.abs(verts[on_data, 2] - grid.z[vr, vc][on_data]), initial=0.0))
        if method in ("greedy", "flip")
        else 0.0,
        "vertex_xy_mismatch": float(
            max(
                np.max(np.abs(verts[:, 0] - (x0 + (vcol + 0.5) * dx)), initial=0.0),
                np.max(np.abs(verts[:, 1] - (y0 + (vrow + 0.5) * dy)), initial=0.0),
            )
        ),
        "self_max_error": float(tin.max_error),
        "within_tolerance": bool(tin.within_tolerance),
        "n_samples": int(tin.n_samples),
        "nodata_mode": nodata_mode,
        "warmup_seconds": warmup_seconds,
        "compiled": use_compiled(),
        "numba_loaded": "numba" in sys.modules,
    }
    mesh = (vrow, vcol, verts[:, 2], np.asarray(tin.triangles))
    checks["mesh_digest"] = mesh_digest(*mesh)
    checks["_coverable"] = coverable_cells(grid.valid, nodata_mode)
    return mesh, seconds, peak, checks


def run_gpkg(grid, eps, workdir):
    """Seconds to write the optimized TIN's triangles to a GeoPackage directly (the median of
    :data:`TARGET_RUNS` writes) and through QGIS's vector file writer, feature by feature as the
    feature sink does (once: it is several times slower)."""
    from osgeo import osr

    from dem_simplifier.core.gpkg import write_layer
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from qgis.core import (
        QgsApplication,
        QgsCoordinateReferenceSystem,
        QgsCoordinateTransformContext,
        QgsVectorFileWriter,
    )

    app = QgsApplication([], False)
    app.initQgis()
    from dem_simplifier.plugin.compat import FAST_INSERT, WKB_POLYGON_Z
    from dem_simplifier.plugin.features import triangle_rows

    tin = simplify_grid(grid, eps)
    rows = triangle_rows(tin)
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32613)
    times = {}
    direct = []
    for _ in range(TARGET_RUNS):
        t0 = time.perf_counter()
        write_layer(
            os.path.join(workdir, "direct.gpkg"),
            "tin",
            srs.ExportToWkt(),
            rows.geometry,
            rows.named_columns(),
            rows.blobs,
            replace_file=True,
        )
        direct.append(time.perf_counter() - t0)
    times["direct"] = float(np.median(direct))
    options = QgsVectorFileWriter.SaveVectorOptions()
    options.driverName = "GPKG"
    t0 = time.perf_counter()
    writer = QgsVectorFileWriter.create(
        os.path.join(workdir, "sink.gpkg"),
        rows.fields,
        WKB_POLYGON_Z,
        QgsCoordinateReferenceSystem("EPSG:32613"),
        QgsCoordinateTransformContext(),
        options,
    )
    for feature in rows.features():
        writer.addFeature(feature, FAST_INSERT)
    del writer
    times["sink"] = time.perf_counter() - t0
    return times, len(rows)


def fill_voids(grid):
    """Elevations with every invalid cell set to its nearest valid cell's value (for pydelatin)."""
    if grid.valid.all():
        return grid.z, 0
    from scipy import ndimage

    index = ndimage.distance_transform_edt(~grid.valid, return_distances=False, return_indices=True)
    return grid.z[tuple(index)], int(np.count_nonzero(~grid.valid))


def run_delatin(grid, eps):
    from pydelatin import Delatin

    z, filled = fill_voids(grid)
    rows = z.shape[0]
    t0 = time.perf_counter()
    tin = Delatin(z, max_error=eps)
    verts = tin.vertices
    tris = tin.triangles
    seconds = time.perf_counter() - t0
    peak = proc_status_mb("VmHWM")
    x = verts[:, 0].astype(np.float64)
    y = verts[:, 1].astype(np.float64)
    vcol = np.rint(x).astype(np.int64)
    vrow = (rows - 1) - np.rint(y).astype(np.int64)  # pydelatin's y axis points up: y = rows-1-row
    checks = {
        "self_max_error": float(tin.error),
        "filled_cells": filled,
        "non_integer_vertices": int(np.count_nonzero((x != vcol) | (y != np.rint(y)))),
        "vertex_z_mismatch": float(np.max(np.abs(verts[:, 2] - z[vrow, vcol]), initial=0.0)),
    }
    mesh = (vrow, vcol, verts[:, 2].astype(np.float64), tris)
    checks["_dem_z_vertices"] = z[vrow, vcol]  # popped by the child: same mesh with float64 heights
    checks["_core_evaluate"] = True
    return mesh, seconds, peak, checks


def run_martini(grid, eps):
    from pymartini import Martini

    rows, cols = grid.shape
    size = 2 ** max(1, math.ceil(math.log2(max(rows, cols) - 1))) + 1 if max(rows, cols) > 2 else 3
    z, _ = fill_voids(grid)
    terrain = np.pad(z, ((0, size - rows), (0, size - cols)), mode="edge").astype(np.float32)
    t0 = time.perf_counter()
    martini = Martini(size)
    tile = martini.create_tile(terrain)
    verts, tris = tile.get_mesh(eps)
    seconds = time.perf_counter() - t0
    peak = proc_status_mb("VmHWM")
    vcol = verts[:, 0].astype(np.int64)  # pymartini: vertex (x, y) is terrain[y, x], no flip
    vrow = verts[:, 1].astype(np.int64)
    checks = {
        "padded_to": size,
        "vertices_in_grid": int(np.count_nonzero((vrow < rows) & (vcol < cols))),
    }
    mesh = (vrow, vcol, terrain[vrow, vcol].astype(np.float64), tris)
    return mesh, seconds, peak, checks


METHODS = {"delatin": run_delatin, "martini": run_martini}


class _Done(Exception):
    """Ends a child early (timing repeats skip verification)."""


def child_main(spec_json, out_path):
    spec = json.loads(spec_json)
    result = {"method": spec["method"], "dem": spec["dem"]["name"], "eps": spec["eps"]}
    try:
        grid = load_grid(spec["dem"])
        result["loaded_rss_mb"] = proc_status_mb("VmRSS")
        if spec["method"] == "gpkg":
            times, count = run_gpkg(grid, spec["eps"], os.path.dirname(out_path))
            result.update(ok=True, triangles=count, **{f"{k}_seconds": v for k, v in times.items()})
            raise _Done
        if spec["method"] in OURS:
            mesh, seconds, peak, checks = run_ours(
                grid, spec["eps"], spec["method"], spec.get("nodata_mode", "outline")
            )
        else:
            mesh, seconds, peak, checks = METHODS[spec["method"]](grid, spec["eps"])
        dem_z_vertices = checks.pop("_dem_z_vertices", None)
        core_evaluate = checks.pop("_core_evaluate", False)
        coverable = checks.pop("_coverable", None)
        vrow, vcol, vz, tris = mesh
        result.update(seconds=seconds, peak_mb=peak, vertices=len(vrow), triangles=len(tris))
        result.update(checks)
        if not spec.get("verify", True):  # a timing repeat
            result["ok"] = True
            raise _Done
        t0 = time.perf_counter()
        result["verify"] = mesh_errors(grid.z, grid.valid, vrow, vcol, vz, tris, coverable)
        if dem_z_vertices is not None:
            result["verify_dem_z"] = mesh_errors(grid.z, grid.valid, vrow, vcol, dem_z_vertices, tris)
        result["verify_seconds"] = time.perf_counter() - t0
        if core_evaluate:
            # Cross-check the competitor's mesh with core's evaluator too.
            from dem_simplifier.core.tin.evaluate import evaluate_tin

            ev = evaluate_tin(grid.z, grid.valid, vcol, vrow, vz, tris)
            result["core_eval"] = {"max_error": float(ev.max_error), "uncovered": int(ev.n_uncovered)}
        result["ok"] = True
    except _Done:
        pass
    except Exception as error:  # reported in the table; the parent decides the exit status
        import traceback

        result["ok"] = False
        result["error"] = f"{type(error).__name__}: {error}"
        result["traceback"] = traceback.format_exc()
    with open(out_path, "w") as out:
        json.dump(result, out)


# --------------------------------------------------------------------------------------------------
# Parent: DEMs, runs, report


def discover_dems(quick, workdir, only=None):
    def wanted(name):
        return not only or any(n.lower() in name.lower() for n in only)

    dems = []
    seen = set()
    for folder, source in ((BUNDLED_DEMS, "bundled"), (SHARED_DEMS, "shared")):
        if folder.is_dir():
            for path in sorted(folder.glob("*.tif")):
                if path.name in seen:  # a bundled copy of a shared DEM: run it once
                    continue
                seen.add(path.name)
                if wanted(path.stem):
                    dems.append({"name": path.stem, "kind": "tif", "path": str(path), "source": source})
    terrain = import_terrain()
    synthetic = [
        (f"fractal{size}", lambda size=size: terrain.fractal_terrain(size, seed=0))
        for size in ((1025,) if quick else (1025, 4097))
    ]
    synthetic.append(("coast513", lambda: terrain.coastal_terrain(513, seed=3)))
    for name, make in synthetic:
        if wanted(name):
            path = os.path.join(workdir, f"{name}.npy")
            np.save(path, make())
            dems.append({"name": name, "kind": "npy", "path": path, "source": "synthetic"})
    return dems


def run_child(spec, workdir, log=None, timeout=CHILD_TIMEOUT, script=__file__):
    """One method on one DEM at one ε, in a fresh process running ``script --child`` (this file's
    by default; bench_patches.py passes its own): the child's JSON result, with the process's wall
    seconds, or ``{"ok": False, "error": …}``.  The child's last stderr line goes to ``log``.  A spec
    with ``"compiled": False`` runs with the compiled loops off (``DEM_SIMPLIFIER_COMPILED=0``)."""
    name = "_".join(
        str(part)
        for part in (
            spec["method"],
            spec.get("nodata_mode", ""),
            "numpy" if spec.get("compiled") is False else "",
            spec["dem"]["name"],
            spec["fraction"],
            spec.get("run", 0),
        )
    )
    out = os.path.join(workdir, f"{name}.json")
    command = [sys.executable, os.path.abspath(script), "--child", json.dumps(spec), out]
    env = dict(os.environ)
    if spec.get("compiled") is False:
        env["DEM_SIMPLIFIER_COMPILED"] = "0"
    started = time.perf_counter()
    try:
        proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"ok": False, "error": f"timeout after {timeout:g} s"}
    if proc.returncode != 0 or not os.path.exists(out):
        tail = (proc.stderr or proc.stdout or "").strip().splitlines()[-5:]
        return {"ok": False, "error": f"child exit {proc.returncode}: " + " | ".join(tail)}
    with open(out) as f:
        result = json.load(f)
    result["process_seconds"] = time.perf_counter() - started
    if log is not None and proc.stderr.strip():
        log.append(
            f"{spec['method']} {spec['dem']['name']} {spec['fraction']}: stderr: "
            + proc.stderr.strip().splitlines()[-1][:300]
        )
    return result


def fmt_num(value, digits=3):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}g}" if abs(value) < 10**digits else f"{value:.0f}"


def fmt_err(result, eps):
    """Verified max error with its ratio to ε; '!' marks error > ε, 'U' uncovered valid cells."""
    if not result or not result.get("ok"):
        return "FAILED"
    v = result["verify"]
    if v["max_error"] > eps * (1 + REL_SLACK):
        text = f"{v['max_error']:.6g} (ε{v['max_error'] - eps:+.2g}) **>ε**"
    else:
        text = f"{v['max_error']:.4g} ({v['max_error'] / eps:.3f}ε)"
    if v["uncovered"]:
        text += f" **{v['uncovered']} uncovered**"
    return text


def fmt_ratio(value):
    return "–" if value is None else f"{value:.3f}"


def ratio(a, b):
    return a / b if a is not None and b else None


def get(result, key):
    return result.get(key) if result and result.get("ok") else None


def measured(dems, results):
    """(dem, fraction, entry) for every DEM and tolerance that has results, in table order."""
    for dem in dems:
        for fraction in FRACTIONS:
            entry = results.get((dem["name"], fraction))
            if entry is not None:
                yield dem, fraction, entry


def key_of(method, nodata_mode="outline"):
    """The results key of one of our methods in a nodata mode, or of a peer."""
    return method if nodata_mode == "outline" else f"{method}/{nodata_mode}"


def seconds_of(entry, method):
    """The time of ``method`` in ``entry``: the median of its runs when it was repeated."""
    runs = [entry.get(method)] + entry.get("repeats", {}).get(method, [])
    times = [r["seconds"] for r in runs if r and r.get("ok")]
    return float(np.median(times)) if times else None


def vertex_ratios(dems, results):
    """(dem, fraction, the default's vertices / pydelatin's) over the DEMs without voids."""
    for dem, fraction, entry in measured(dems, results):
        if not dem["voids"]:
            r = ratio(get(entry.get(DEFAULT), "vertices"), get(entry.get("delatin"), "vertices"))
            if r is not None:
                yield dem, fraction, r


def growth_exponent(results, method):
    """Exponent of wall time against cell count from fractal1025 to fractal4097 at 1 %."""
    small, large = results.get(("fractal1025", 0.01)), results.get(("fractal4097", 0.01))
    if not small or not large:
        return None
    t_small, t_large = seconds_of(small, method), seconds_of(large, method)
    if not t_small or not t_large:
        return None
    return math.log(t_large / t_small) / math.log((4097 / 1025) ** 2)


def build_report(dems, results, gpkg, meta, with_martini, notes):
    lines = ["# DEM Simplifier benchmark", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items()]
    lines += [
        "- ε is a fraction of each DEM's relief (max - min of valid cells). V: vertices; s: wall seconds "
        "of the simplification call (ours include the independent check); cells timed several times "
        "show the median. Verified max error: the benchmark's own rasterizing evaluator over every valid "
        "cell, on each method's own mesh.",
        "- † DEM has nodata: voids filled with the nearest valid value for pydelatin/pymartini; errors "
        "counted on valid cells only; ours in the default nodata mode (outline).",
        "",
        "## Vertices and seconds, technique by technique",
        "",
        "| dem | ε (% relief) | delatin V | "
        + " | ".join(f"{m} V" for m in OURS)
        + "".join(f" | {m} / delatin" for m in RATIO_COLUMNS)
        + " | delatin s | "
        + " | ".join(f"{m} s" for m in OURS)
        + f" | t {DEFAULT} / delatin | {DEFAULT} peak MB | {DEFAULT} verified max err |",
        "|---|---|" + "---:|" * (2 * len(OURS) + 8),
    ]
    for dem, fraction, entry in measured(dems, results):
        eps = entry["eps"]
        d, o = entry.get("delatin"), entry.get(DEFAULT)
        name = f"{dem['name']} {dem['rows']}×{dem['cols']}" + (" †" if dem["voids"] else "")
        cells = [name, f"{fmt_num(eps, 4)} ({fraction * 100:g} %)", str(get(d, "vertices") or "–")]
        cells += [str(get(entry.get(m), "vertices") or "FAILED") for m in OURS]
        cells += [fmt_ratio(ratio(get(entry.get(m), "vertices"), get(d, "vertices"))) for m in RATIO_COLUMNS]
        cells += [fmt_num(seconds_of(entry, "delatin"))] + [fmt_num(seconds_of(entry, m)) for m in OURS]
        cells += [
            fmt_ratio(ratio(seconds_of(entry, DEFAULT), seconds_of(entry, "delatin"))),
            fmt_num(get(o, "peak_mb"), 4),
            fmt_err(o, eps),
        ]
        lines.append("| " + " | ".join(cells) + " |")

    # What each technique contributes, against plain greedy insertion.
    lines += [
        "",
        "## What each technique contributes (vertices / greedy's, DEMs without voids)",
        "",
        "| technique | median | min | max |",
        "|---|---:|---:|---:|",
    ]
    for method in OURS[1:]:
        share = [
            ratio(get(e.get(method), "vertices"), get(e.get("greedy"), "vertices"))
            for dem, _, e in measured(dems, results)
            if not dem["voids"]
        ]
        share = [r for r in share if r is not None]
        if share:
            lines.append(f"| {method} | {np.median(share):.3f} | {min(share):.3f} | {max(share):.3f} |")

    # The numba-off column.
    numpy_rows = [(dem, fraction, entry) for dem, fraction, entry in measured(dems, results) if NUMPY in entry]
    if numpy_rows:
        lines += [
            "",
            f"## Without numba ({DEFAULT} with DEM_SIMPLIFIER_COMPILED=0)",
            "",
            "Each in a fresh process, after the same warm-up; cells timed several times (the target cells, "
            "without --quick) show the medians of their interleaved runs. Same TIN: the numpy run's mesh (vertex "
            "cells, heights, triangles) is bit for bit the numba run's.",
            "",
            f"| dem | ε (% relief) | {DEFAULT} V | numba s | numpy s | numpy / numba | numba peak MB | numpy peak MB "
            "| numpy verified max err | same TIN |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for dem, fraction, entry in numpy_rows:
            on, off = entry.get(DEFAULT), entry[NUMPY]
            eps = entry["eps"]
            t_on, t_off = seconds_of(entry, DEFAULT), seconds_of(entry, NUMPY)
            digests = get(on, "mesh_digest"), get(off, "mesh_digest")
            same = "–" if None in digests else ("yes" if digests[0] == digests[1] else "**no**")
            lines.append(
                f"| {dem['name']} | {fmt_num(eps, 4)} ({fraction * 100:g} %) | {get(off, 'vertices') or 'FAILED'} | "
                f"{fmt_num(t_on)} | {fmt_num(t_off)} | {fmt_ratio(ratio(t_off, t_on))} | "
                f"{fmt_num(get(on, 'peak_mb'), 4)} | {fmt_num(get(off, 'peak_mb'), 4)} | {fmt_err(off, eps)} | {same} |"
            )

    # Nodata modes.
    void_rows = [(dem, fraction, entry) for dem, fraction, entry in measured(dems, results) if dem["voids"]]
    if void_rows:
        lines += [
            "",
            f"## Nodata modes ({DEFAULT}; voids cost vertices only in holes mode)",
            "",
            "| dem | ε | holes V | outline V | fill V | holes: valid cells in no triangle | "
            "outline: in no triangle | fill: in no triangle | nodata centres covered against the mode |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for dem, fraction, entry in void_rows:
            runs = [entry.get(key_of(DEFAULT, mode)) for mode in NODATA_MODES]
            outside = [str(r["verify"]["outside_triangles"]) if r and r.get("ok") else "–" for r in runs]
            against = sum(r["verify"]["not_coverable"] for r in runs if r and r.get("ok"))
            lines.append(
                f"| {dem['name']} | {fraction * 100:g} % | "
                + " | ".join(str(get(r, "vertices") or "–") for r in runs)
                + " | "
                + " | ".join(outside)
                + f" | {against} |"
            )

    # GeoPackage writing.
    if gpkg:
        lines += [
            "",
            "## Writing the TIN to a GeoPackage",
            "",
            "| dem | ε | triangles | direct s | direct triangles/s "
            "| QGIS writer s | QGIS writer triangles/s | speed-up |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        ]
        for (name, fraction), r in gpkg.items():
            if r.get("ok"):
                lines.append(
                    f"| {name} | {fraction * 100:g} % | {r['triangles']} | {r['direct_seconds']:.2f} | "
                    f"{r['triangles'] / r['direct_seconds']:.0f} | {r['sink_seconds']:.2f} | "
                    f"{r['triangles'] / r['sink_seconds']:.0f} | {r['sink_seconds'] / r['direct_seconds']:.1f}× |"
                )
            else:
                lines.append(f"| {name} | {fraction * 100:g} % | FAILED: {r.get('error', '')[:150]} | | | | | |")

    # Targets.
    lines += ["", "## Targets (issues 8 and 24)", "", "| target | measured | result |", "|---|---|---|"]

    def row(label, value, limit, text):
        verdict = "– (not run)" if value is None else ("PASS" if value <= limit else "FAIL")
        lines.append(f"| {label} | {text if value is not None else '–'} | {verdict} |")

    ratios = list(vertex_ratios(dems, results))
    values = [r for _, _, r in ratios]
    worst = max(ratios, key=lambda item: item[2]) if ratios else None
    row(
        f"median vertex ratio {DEFAULT} (the default) / pydelatin ≤ {TARGET_MEDIAN_VERTEX_RATIO} "
        "(DEMs without voids × ε)",
        float(np.median(values)) if values else None,
        TARGET_MEDIAN_VERTEX_RATIO,
        f"{np.median(values):.3f} over {len(values)} cases" if values else "",
    )
    row(
        f"no single case above {TARGET_MAX_VERTEX_RATIO}",
        max(values) if values else None,
        TARGET_MAX_VERTEX_RATIO,
        f"max {worst[2]:.3f} ({worst[0]['name']}, {worst[1] * 100:g} %)" if worst else "",
    )
    for name, fraction, limit in TIME_TARGETS:
        entry = results.get((name, fraction))
        for method in (DEFAULT, *TIMED_REFERENCES):
            t_o = seconds_of(entry, method) if entry else None
            t_d = seconds_of(entry, "delatin") if entry else None
            runs = len([r for r in [entry.get(method)] + entry.get("repeats", {}).get(method, []) if r]) if entry else 0
            row(
                f"{name} at {fraction * 100:g} %: {method}'s wall time ≤ {limit} × pydelatin's (medians of "
                f"{TARGET_RUNS})" + (" (reference)" if method != DEFAULT else ""),
                ratio(t_o, t_d),
                limit,
                f"{t_o:.2f} s vs {t_d:.2f} s = {t_o / t_d:.2f}× ({runs} runs)" if t_o and t_d else "",
            )
    for (name, _fraction), r in gpkg.items():
        if r.get("ok") and name == GPKG_CASES[0][0]:
            row(
                f"{r['triangles']} triangles to a GeoPackage ≤ {TARGET_GPKG_SECONDS:g} s",
                r["direct_seconds"],
                TARGET_GPKG_SECONDS,
                f"{r['direct_seconds']:.2f} s (QGIS writer {r['sink_seconds']:.2f} s)",
            )
    for name, fraction, method, limit in PEAK_TARGETS:
        target = results.get((name, fraction), {}).get(method)
        row(
            f"peak memory of {method}{' (the default)' if method == DEFAULT else ''} on {name} at "
            f"{fraction * 100:g} % ≤ {limit:.0f} MiB",
            get(target, "peak_mb"),
            limit,
            f"{get(target, 'peak_mb'):.0f} MiB" if get(target, "peak_mb") else "",
        )
    for method in (DEFAULT, "greedy", "delatin"):
        exponent = growth_exponent(results, method)
        row(
            f"growth exponent of {method}'s wall time, 1025² → 4097² at 1 % ≤ {TARGET_GROWTH_EXPONENT}"
            + (" (reference)" if method != DEFAULT else ""),
            exponent,
            TARGET_GROWTH_EXPONENT,
            f"{exponent:.2f}" if exponent is not None else "",
        )
    if numpy_rows:
        for name, fraction, _ in TIME_TARGETS:
            entry = results.get((name, fraction), {})
            t_on, t_off = seconds_of(entry, DEFAULT), seconds_of(entry, NUMPY)
            runs = len([r for r in [entry.get(NUMPY)] + entry.get("repeats", {}).get(NUMPY, []) if r])
            row(
                f"{name} at {fraction * 100:g} %: {DEFAULT} without numba ≤ {TARGET_NUMPY_RATIO} × with numba "
                f"(medians of {TARGET_RUNS})",
                ratio(t_off, t_on),
                TARGET_NUMPY_RATIO,
                f"{t_off:.2f} s vs {t_on:.2f} s = {t_off / t_on:.2f}× ({runs} runs)" if t_on and t_off else "",
            )
    timed = [(n, f) for n, f, _ in TIME_TARGETS if (n, f) in results]
    for name, fraction in timed:
        entry = results[(name, fraction)]
        for method in (DEFAULT, *TIMED_REFERENCES, "delatin", NUMPY):
            if method not in entry:
                continue
            runs = [entry.get(method)] + entry.get("repeats", {}).get(method, [])
            times = [f"{r['seconds']:.2f}" for r in runs if r and r.get("ok")]
            notes.append(f"{name} at {fraction * 100:g} %: {method} runs {', '.join(times)} s (interleaved)")

    # Details.
    lines += [
        "",
        "## Details",
        "",
        "Self-reported errors (ours: Tin.max_error from core's evaluator; pydelatin: .error), triangle "
        "counts, resident memory right after loading the DEM, verification time. 'delatin err, DEM z' "
        "re-checks pydelatin's mesh with float64 DEM heights at its vertices instead of its float32 ones; "
        "'delatin err, core eval' is core.tin.evaluate.evaluate_tin on pydelatin's own mesh (cross-check "
        "of the two evaluators). 'ours checks', over all four methods: vertices at cell centres (on valid "
        "cells in holes mode, at their DEM z for greedy and flip), no nodata centre covered against the "
        "mode, no overlapping triangles, every valid cell in a triangle outside holes mode, Tin.max_error "
        "equal to the benchmark's verified error.",
        "",
        f"| dem | ε | {DEFAULT} T | delatin T | {DEFAULT} self err | delatin self err | delatin err, DEM z | "
        f"delatin err, core eval | {DEFAULT} loaded MB | delatin loaded MB | {DEFAULT} verify s | ours checks |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for dem, fraction, entry in measured(dems, results):
        o, d = entry.get(DEFAULT), entry.get("delatin")
        eps = entry["eps"]
        dz = d.get("verify_dem_z") if d and d.get("ok") else None
        dc = d.get("core_eval") if d and d.get("ok") else None
        bad = []
        for key, r in entry.items():
            if key in ("eps", "repeats", "delatin", "martini") or not r:
                continue
            bad += [f"{key}: {problem}" for problem in our_problems(r, eps)]
        lines.append(
            f"| {dem['name']} | {fraction * 100:g} % | {get(o, 'triangles') or '–'} | "
            f"{get(d, 'triangles') or '–'} | {fmt_num(get(o, 'self_max_error'), 5)} | "
            f"{fmt_num(get(d, 'self_max_error'), 5)} | "
            f"{fmt_num(dz['max_error'] if dz else None, 5)} | "
            f"{fmt_num(dc['max_error'] if dc else None, 5)} | "
            f"{fmt_num(get(o, 'loaded_rss_mb'), 4)} | {fmt_num(get(d, 'loaded_rss_mb'), 4)} | "
            f"{fmt_num(get(o, 'verify_seconds'))} | {'; '.join(bad) if bad else 'ok'} |"
        )
    if with_martini:
        lines += [
            "",
            "## pymartini (reference only — NOT a strict bound: its meshes can exceed their own max_error)",
            "",
            "Square 2^k+1 float32 grid required: other grids are padded by repeating edges "
            "(vertex count includes the padding).",
            "",
            "| dem | ε | martini V (in grid) | padded to | s | peak MB | verified max err |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for dem, fraction, entry in measured(dems, results):
            m = entry.get("martini")
            eps = entry["eps"]
            if not m or not m.get("ok"):
                lines.append(
                    f"| {dem['name']} | {fraction * 100:g} % | FAILED | | | | {(m or {}).get('error', '')[:120]} |"
                )
                continue
            lines.append(
                f"| {dem['name']} | {fraction * 100:g} % | {m['vertices']} ({m['vertices_in_grid']}) | "
                f"{m['padded_to']} | {fmt_num(m['seconds'])} | {fmt_num(m['peak_mb'], 4)} | "
                f"{fmt_err(m, eps)} |"
            )
    if notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"


def our_problems(r, eps):
    """What is wrong with one of our runs, as short phrases (none for a correct TIN)."""
    if not r.get("ok"):
        return ["FAILED: " + r.get("error", "?")[:200]]
    v = r["verify"]
    bad = []
    if v["max_error"] > eps * (1 + REL_SLACK):
        bad.append(f"verified error {v['max_error']:.6g} > ε {eps:.6g}")
    if r["vertices_outside_grid"] or r["vertices_on_invalid_cells"]:
        bad.append(f"{r['vertices_outside_grid']}+{r['vertices_on_invalid_cells']} bad vertices")
    if r["vertex_z_mismatch"] > 0:
        bad.append(f"vertex z off by {r['vertex_z_mismatch']:.3g}")
    if r["vertex_xy_mismatch"] > 1e-6 * max(1.0, abs(SYNTHETIC_CELL)):
        bad.append(f"vertex xy off by {r['vertex_xy_mismatch']:.3g}")
    if not r["within_tolerance"]:
        bad.append("within_tolerance False")
    if v["overlap_cells"]:
        bad.append(f"{v['overlap_cells']} overlap cells")
    if v["not_coverable"]:
        bad.append(f"{v['not_coverable']} nodata centres covered against the mode")
    if v["uncovered"] or (r["nodata_mode"] != "holes" and v["outside_triangles"]):
        bad.append(f"{v['uncovered']} uncovered, {v['outside_triangles']} in no triangle")
    if v["degenerate"]:
        bad.append(f"{v['degenerate']} zero-area triangles")
    if abs(r["self_max_error"] - v["max_error"]) > 1e-9 * max(1.0, eps):
        bad.append(f"self err ≠ verified ({r['self_max_error']:.6g} vs {v['max_error']:.6g})")
    return bad


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the 4097 x 4097 terrain and the timing repeats")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="run only DEMs whose name contains NAME (repeatable)"
    )
    parser.add_argument("--no-martini", action="store_true", help="skip pymartini")
    parser.add_argument(
        "--no-numpy", action="store_true", help="skip the numba-off column (the default with DEM_SIMPLIFIER_COMPILED=0)"
    )
    parser.add_argument(
        "--pct",
        action="append",
        type=float,
        choices=[f * 100 for f in FRACTIONS],
        help="run only this ε, in %% of relief (repeatable; default all)",
    )
    parser.add_argument(
        "--timeout", type=float, default=CHILD_TIMEOUT, help=f"seconds allowed per method run (default {CHILD_TIMEOUT})"
    )
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child_main(*args.child)
        return 0

    started = time.perf_counter()
    import_project()
    from dem_simplifier.core.compiled import use_compiled

    # Without numba (or with it switched off here), the default is the numpy code already.
    numpy_column = not args.no_numpy and use_compiled()
    workdir = tempfile.mkdtemp(prefix="dem_bench_")
    atexit.register(shutil.rmtree, workdir, True)
    load_before = os.getloadavg()
    core_before, git_before = core_fingerprint(), git_description()
    dems = discover_dems(args.quick, workdir, args.only)
    if args.only and not dems:
        print(f"no DEM matches {args.only}", file=sys.stderr)
        return 2
    peers = ["delatin"] + ([] if args.no_martini else ["martini"])
    notes = []
    results = {}
    gpkg = {}

    def run(spec, label):
        r = run_child(spec, workdir, notes, args.timeout)
        status = (
            r["error"]
            if not r.get("ok")
            else (
                f"V={r['vertices']} {r['seconds']:.2f}s {r['peak_mb']:.0f}MiB"
                + (f" err={r['verify']['max_error']:.4g}/{spec['eps']:.4g}" if "verify" in r else "")
                if "vertices" in r
                else f"direct {r['direct_seconds']:.2f}s, QGIS writer {r['sink_seconds']:.2f}s"
            )
        )
        print(
            f"[{time.perf_counter() - started:7.1f}s] {spec['dem']['name']:<36} {spec['fraction'] * 100:>4g}% "
            f"{label:<18} {status}",
            file=sys.stderr,
            flush=True,
        )
        return r

    for dem in dems:
        grid = load_grid(dem)
        zv = grid.z[grid.valid]
        relief = float(zv.max() - zv.min())
        dem.update(rows=grid.shape[0], cols=grid.shape[1], voids=int(grid.valid.size - zv.size), relief=relief)
        del grid, zv
        if relief <= 0:
            notes.append(f"{dem['name']}: flat (relief 0), skipped")
            continue
        for fraction in FRACTIONS:
            if args.pct and not any(abs(fraction * 100 - p) < 1e-9 for p in args.pct):
                continue
            eps = fraction * relief
            entry = results.setdefault((dem["name"], fraction), {"eps": eps})
            base = {"dem": dem, "eps": eps, "fraction": fraction}
            for method in list(OURS) + peers:
                entry[method] = run(dict(base, method=method), method)
            if numpy_column:
                entry[NUMPY] = run(dict(base, method=DEFAULT, compiled=False), NUMPY)
            if dem["voids"]:
                for mode in NODATA_MODES:
                    if mode != "outline":
                        entry[key_of(DEFAULT, mode)] = run(
                            dict(base, method=DEFAULT, nodata_mode=mode), key_of(DEFAULT, mode)
                        )
            timed = any(dem["name"].startswith(n) and fraction == f for n, f, _ in TIME_TARGETS)
            if timed and not args.quick:
                # Extra timing runs, interleaved so that every method sees the same machine load.
                for _ in range(TARGET_RUNS - 1):
                    for key in (DEFAULT, *TIMED_REFERENCES, "delatin") + ((NUMPY,) if numpy_column else ()):
                        spec = dict(base, method=DEFAULT if key == NUMPY else key, verify=False)
                        if key == NUMPY:
                            spec["compiled"] = False
                        r = run(spec, f"{key} (timing)")
                        entry.setdefault("repeats", {}).setdefault(key, []).append(r)
            if any(dem["name"].startswith(n) and fraction == f for n, f in GPKG_CASES):
                gpkg[(dem["name"], fraction)] = run(dict(base, method="gpkg"), "GeoPackage write")

    # Status and notes
    exit_code = 0
    martini_cells, martini_over = 0, []
    for (name, fraction), entry in results.items():
        eps = entry["eps"]
        for key, r in entry.items():
            if key in ("eps", "repeats", "delatin", "martini") or not r:
                continue
            problems = our_problems(r, eps)
            if problems:
                notes.append(f"OURS ({key}) on {name} at {fraction * 100:g} %: " + "; ".join(problems))
                exit_code = max(exit_code, 3 if not r.get("ok") else 1)
        off, on = entry.get(NUMPY), entry.get(DEFAULT)
        if get(off, "compiled") or get(off, "numba_loaded"):
            notes.insert(0, f"**the numba-off run on {name} at {fraction * 100:g} % loaded numba**: its column is void")
        if get(off, "mesh_digest") and get(on, "mesh_digest") and off["mesh_digest"] != on["mesh_digest"]:
            notes.insert(0, f"**numba and numpy made different TINs on {name} at {fraction * 100:g} %**")
        m = entry.get("martini")
        if m and m.get("ok"):
            martini_cells += 1
            if m["verify"]["max_error"] > eps * (1 + REL_SLACK):
                martini_over.append(m["verify"]["max_error"] / eps)
        r = entry.get("delatin")
        if r and r.get("ok") and r["verify"]["max_error"] > eps * (1 + REL_SLACK):
            own = r.get("self_max_error")
            notes.append(
                f"delatin exceeds ε on {name} at {fraction * 100:g} %: verified {r['verify']['max_error']:.6g} "
                f"vs ε {eps:.6g}"
                + (f" (self-reported {own:.6g})" if own is not None else "")
                + (
                    f"; with float64 DEM heights at its vertices {r['verify_dem_z']['max_error']:.6g}"
                    if "verify_dem_z" in r
                    else ""
                )
            )
        if r and r.get("ok") and r["verify"]["uncovered"]:
            notes.append(f"delatin leaves {r['verify']['uncovered']} valid cells uncovered on {name}")
    if martini_over:
        notes.append(
            f"pymartini exceeds its own max_error = ε in {len(martini_over)} of {martini_cells} runs, "
            f"by up to {max(martini_over):.2f}ε (not a strict bound, as expected)"
        )
    if any(e.get("delatin", {}).get("ok") for e in results.values()):
        notes.append(
            "pydelatin works in float32: its vertex heights are float32 and its own error "
            "measure can be a few float32 ulps optimistic, so it may exceed ε by ~1e-5 relative"
        )
    warmups = [
        r["warmup_seconds"]
        for e in results.values()
        for r in e.values()
        if isinstance(r, dict) and "warmup_seconds" in r and r.get("compiled")
    ]
    if warmups:
        notes.append(
            f"ours run once on a 65² corner before the timer, which loads the compiled loops (numba and "
            f"their cached machine code), as pydelatin's extension is imported before its timer: "
            f"median {np.median(warmups):.2f} s, at most {max(warmups):.2f} s a process"
        )
    core_after = core_fingerprint()
    if core_after != core_before:
        notes.insert(
            0,
            f"**core/ changed during the run** (core hash {core_before} -> {core_after}, "
            f"git {git_before} -> {git_description()}): results mix library versions; run again",
        )
    meta = {
        "core": f"git {git_before}, core/**/*.py hash {core_before}",
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"numpy {np.__version__}",
        "threads": threads_note(),
        "versions": versions(),
        "mode": "quick" if args.quick else "full",
        "synthetic DEMs": "tests/terrain.py fractal_terrain(size, seed=0), roughness 0.55, relief 1000, "
        f"{SYNTHETIC_CELL:g} m cells (fractal1025 is fractal4097[::4, ::4]); coast513 is "
        "coastal_terrain(513, seed=3): the lowest 45 % is sea (nodata), with lone rocks and a pier",
        "total wall": f"{time.perf_counter() - started:.0f} s",
        "load average (1 min) before / after": f"{load_before[0]:.2f} / {os.getloadavg()[0]:.2f}",
    }
    report = build_report(dems, results, gpkg, meta, not args.no_martini, notes)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(report)
    print(report)
    print(f"written {REPORT}; exit status {exit_code}", file=sys.stderr)
    return exit_code


def core_fingerprint():
    """Hash of core/*.py, to notice the library changing under a running benchmark."""
    import hashlib

    digest = hashlib.sha256()
    for path in sorted((REPO / "core").rglob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:12]


def threads_note():
    """The threads our runs split their work on (core.batching), and pydelatin's one."""
    import_project()
    from dem_simplifier.core.batching import threads

    setting = os.environ.get("DEM_SIMPLIFIER_THREADS")
    source = f"DEM_SIMPLIFIER_THREADS={setting}" if setting else "every core this process may use"
    return f"ours on {threads()} ({source}), pydelatin on 1"


def git_description():
    try:
        head = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(REPO), "status", "--porcelain", "--", "core"], capture_output=True, text=True, timeout=10
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (head or "no commit") + (" + uncommitted changes in core/" if dirty else "")


def versions():
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in ("pydelatin", "pymartini", "numba"):
        try:
            out.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            out.append(f"{name} missing")
    return ", ".join(out)


if __name__ == "__main__":
    sys.exit(main())
