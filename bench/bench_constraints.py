"""Benchmark: issue 22's constraints, vertices and seconds with and without them, against what
users do today without them: burn the breaklines into the DEM, then simplify it with pydelatin.

Run from the repository root (``make bench BENCHES=constraints``)::

    .venv/bin/python bench/bench_constraints.py            # both DEMs, timings the median of 3 runs
    .venv/bin/python bench/bench_constraints.py --quick    # the Front Range only, one run each

The cases are tests/constraint_cases.py's: on the bundled Front Range DEM (144 x 240, ε = 20 m)
and on the 600 x 600 Colorado Rockies of ``../shared/data/dems`` (ε = 1 % of its relief), a hard
river line without Z (its z the DEM's along it) down the longest steepest-descent walk from the
highest cells, and a hydro-flattened lake (z the lowest DEM value inside) in a basin away from it.
Four TINs are made at the same ε:

- ``ours``: ``core.dem_tin.simplify_dem``, no constraints;
- ``ours + constraints``: the same with the river and the lake (``constraints=``);
- ``ours + constraints, 3 x 3 tiles``: the same in 3 x 3 tiles on 2 worker processes
  (``core.tiles.constrained``), its TIN streamed to a ``MemorySink``;
- ``pydelatin, burned``: the ArcGIS-style peer: each breakline densified at a quarter of a cell,
  every cell it passes through set to the line's z there (its Z, or the DEM's bilinear value: that
  of the point nearest the cell's centre), the lake's cells set to its z, then pydelatin;
- ``pydelatin``: pydelatin on the DEM as it is, for reference.

Seconds are those of the simplification call alone (ours include core's own checks; the burn is
reported apart), after a warm-up run that loads the compiled loops.  Every TIN is then measured
by the independent checks of tests/constraint_checks.py, which share nothing with
``core.constraints``: the error at the counted cells (valid, outside the lake) against the
original DEM, the TIN edges crossing a breakline or the lake's shore (why users need
constraints), the input segments no chain of TIN edges covers within 1/16 cell, the vertices on
the hard river whose z is not the DEM's there, and whether the lake is exactly flat over its
area.  The burned pydelatin TIN is within ε of the burned DEM; against the original its error
grows by what the burn changed.  The report is printed and written to
``build/bench_constraints.md``; the exit status is 1 when the constrained TIN of ours fails a
check, 3 when one of ours fails to run, else 0.
"""

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from bench_tin import git_description
from checkout import import_checkout

REPO = Path(__file__).resolve().parents[1]
REPORT = REPO / "build" / "bench_constraints.md"
LARGER_DEM = REPO.parent / "shared" / "data" / "dems" / "gmt_tut_relief_colorado_rockies.tif"
LARGER_FRACTION = 0.01  # its ε, of its relief
BURN_STEP = 0.25  # cells between the points of a densified breakline
REPEATS = 3  # timed runs, the median reported (1 with --quick)
TILES, TILE_WORKERS = 3, 2  # the tiled constrained run: tiles a side, worker processes
TILED = f"ours + constraints, {TILES} x {TILES} tiles"
REL_SLACK = 1e-9  # a measured error above ε by more than this (relative) is a failure


def import_project():
    import_checkout("")
    import constraint_cases
    import constraint_checks
    import sample_dems

    return constraint_cases, constraint_checks, sample_dems


def cases(quick):
    """The benchmark's constraint cases."""
    constraint_cases, _, _ = import_project()
    from dem_simplifier.core.sampling import read_dem

    made = [constraint_cases.front_range_case()]
    if not quick:
        grid = read_dem(LARGER_DEM)
        relief = float(np.ptp(grid.z[grid.valid]))
        made.append(constraint_cases.terrain_case("colorado rockies", grid, LARGER_FRACTION * relief, geographic=True))
    return made


# --------------------------------------------------------------------------------------------------
# The peer: breaklines burned into the DEM


def bilinear(z, cols, rows):
    """The DEM's bilinear value at grid points (the centre of cell (row, col) at (col, row))."""
    c0 = np.clip(np.floor(cols).astype(np.int64), 0, z.shape[1] - 2)
    r0 = np.clip(np.floor(rows).astype(np.int64), 0, z.shape[0] - 2)
    fc, fr = cols - c0, rows - r0
    top = z[r0, c0] * (1 - fc) + z[r0, c0 + 1] * fc
    bottom = z[r0 + 1, c0] * (1 - fc) + z[r0 + 1, c0 + 1] * fc
    return top * (1 - fr) + bottom * fr


def densified(cols, rows, values=None, step=BURN_STEP):
    """Points every ``step`` cells or less along a polyline, with ``values`` (per vertex)
    interpolated linearly, or None."""
    lengths = np.hypot(np.diff(cols), np.diff(rows))
    pieces = np.maximum(np.ceil(lengths / step).astype(np.int64), 1)
    segment = np.repeat(np.arange(len(lengths)), pieces)
    t = (np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / pieces[segment]
    t, segment = np.append(t, 1.0), np.append(segment, len(lengths) - 1)

    def along(v):
        return v[segment] + t * (v[segment + 1] - v[segment])

    return along(cols), along(rows), None if values is None else along(values)


def burn(case, lake_zs):
    """The DEM with every breakline and lake shore burned in and every lake's cells at its z."""
    _, constraint_checks, _ = import_project()
    z = case.z.copy()
    rows, cols = z.shape
    points = []  # (cols, rows, z) of every densified line
    for line in case.lines:
        c, r = constraint_checks.grid_points(case.geotransform, line.coordinates).T
        c, r, values = densified(c, r, line.coordinates[:, 2] if line.coordinates.shape[1] > 2 else None)
        points.append((c, r, bilinear(case.z, c, r) if values is None else values))
    for lake, lake_z in zip(case.lakes, lake_zs):
        counted, _ = constraint_checks.counted_cells(
            case.geotransform, np.ones_like(case.valid), flat_areas=[lake.rings]
        )
        z[~counted & case.valid] = lake_z  # cells inside, and those on the shore
        for ring in lake.rings:
            c, r = constraint_checks.grid_points(case.geotransform, np.vstack((ring, ring[:1]))).T
            c, r, _ = densified(c, r)
            points.append((c, r, np.full(len(c), lake_z)))
    c, r, values = (np.concatenate(parts) for parts in zip(*points))
    inside = (c > -0.5) & (c < cols - 0.5) & (r > -0.5) & (r < rows - 0.5)
    c, r, values = c[inside], r[inside], values[inside]
    cell = np.rint(r).astype(np.int64) * cols + np.rint(c).astype(np.int64)
    off_centre = np.hypot(c - np.rint(c), r - np.rint(r))
    # Each cell takes the value of the point nearest its centre.
    order = np.lexsort((off_centre, cell))
    first = order[np.flatnonzero(np.diff(cell[order], prepend=-1))]
    z.ravel()[cell[first]] = values[first]
    return z


# --------------------------------------------------------------------------------------------------
# Runs


def run_ours(case, constraints, tiles=1):
    """Ours, whole or (``tiles`` > 1) in about ``tiles`` x ``tiles`` tiles on TILE_WORKERS processes."""
    from dem_simplifier.core.dem_options import SimplifyOptions
    from dem_simplifier.core.dem_tin import simplify_dem
    from dem_simplifier.core.tiles import MemorySink

    constraint_cases, _, _ = import_project()
    dem = constraint_cases.ArrayDem(case)
    tiled = {"tile_size": -(-max(case.shape) // tiles) + 1, "workers": TILE_WORKERS} if tiles > 1 else {}
    options = SimplifyOptions(case.tolerance, **tiled)
    extra = {"constraints": case.core_constraints()} if constraints else {}
    sink = MemorySink()
    t0 = time.perf_counter()
    run = simplify_dem(dem, options, geographic=case.geographic, sinks=[sink], **extra)
    seconds = time.perf_counter() - t0
    tin = sink.tin(run.tin) if tiles > 1 else run.tin
    return np.asarray(tin.vertices, dtype=np.float64), np.asarray(tin.triangles), seconds


def run_delatin(case, z):
    from pydelatin import Delatin

    rows = z.shape[0]
    t0 = time.perf_counter()
    tin = Delatin(z, max_error=case.tolerance)
    vertices, triangles = tin.vertices, tin.triangles
    seconds = time.perf_counter() - t0
    # pydelatin's (x, y) are (col, rows - 1 - row), float32: its y axis points up.
    col, row = vertices[:, 0].astype(np.float64), rows - 1 - vertices[:, 1].astype(np.float64)
    x0, dx, _, y0, _, dy = case.geotransform
    world = np.column_stack((x0 + (col + 0.5) * dx, y0 + (row + 0.5) * dy, vertices[:, 2]))
    return world, np.asarray(triangles, dtype=np.int64), seconds


def timed(run, repeats):
    """``run()``'s TIN and the median of its seconds over ``repeats`` runs."""
    results = [run() for _ in range(repeats)]
    return results[0][0], results[0][1], float(np.median([r[2] for r in results]))


def verify(case, lake_zs, vertices, triangles):
    """The independent checks' numbers for one TIN."""
    _, checks, _ = import_project()
    lakes = [lake.rings for lake in case.lakes]
    error = checks.counted_error(case.geotransform, case.z, case.valid, vertices, triangles, lakes, case.boundary)
    lines = checks.check_breaklines(
        case.geotransform, case.shape, vertices, triangles, [line.coordinates for line in case.lines]
    )
    flats = [
        checks.check_flat_area(case.geotransform, case.z, case.valid, vertices, triangles, lake.rings, z=z)
        for lake, z in zip(case.lakes, lake_zs)
    ]
    off_dem = sum(
        checks.off_dem_line_vertices(case.geotransform, case.z, case.valid, vertices, triangles, line.coordinates)[
            0
        ].size
        for line in case.lines
        if line.hard and line.coordinates.shape[1] == 2
    )
    crossing = lines.crossing_edges.union(*(flat.shore.crossing_edges for flat in flats))
    uncovered = len(lines.uncovered) + sum(len(flat.shore.uncovered) for flat in flats)
    checked = lines.checked_segments + sum(flat.shore.checked_segments for flat in flats)
    return {
        "vertices": len(vertices),
        "max_error": error.max_error,
        "uncovered_cells": error.n_uncovered,
        "crossing_edges": len(crossing),
        "uncovered_segments": uncovered,
        "checked_segments": checked,
        "off_dem_line_vertices": off_dem,
        # Flatness and area only: the shore's crossings and coverage are counted with the lines'.
        "lake_problems": [
            f"{len(flat.not_flat)} triangles off its z, {flat.area_covered:.1f} of {flat.area_expected:.1f} cells²"
            for flat in flats
            if len(flat.not_flat) or abs(flat.area_covered - flat.area_expected) > flat.area_tolerance
        ],
    }


# --------------------------------------------------------------------------------------------------
# Report

ROWS = ("ours", "ours + constraints", TILED, "pydelatin, burned", "pydelatin")


def report(results, meta, notes):
    out = ["# Constraints (issue 22): breaklines and a lake, against burning them into the DEM", ""]
    out += [f"- {key}: {value}" for key, value in meta.items()] + [""]
    out.append(
        "| DEM | ε | TIN | vertices | × ours | × pydelatin, burned | seconds | max error at counted cells "
        "| uncovered counted cells | TIN edges crossing a constraint | constraint segments not TIN edges "
        "| river vertices off the DEM's z | lake flat |"
    )
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, eps), entry in results.items():
        base, peer = entry.get("ours"), entry.get("pydelatin, burned")
        for key in ROWS:
            r = entry.get(key)
            if r is None:
                continue
            if "error" in r:
                out.append(f"| {name} | {eps:.4g} | {key} | FAILED: {r['error']} |" + " |" * 9)
                continue
            v = r["verify"]
            ratio = f"{v['vertices'] / base['verify']['vertices']:.3f}" if base and "verify" in base else "–"
            to_peer = f"{v['vertices'] / peer['verify']['vertices']:.3f}" if peer and "verify" in peer else "–"
            seconds = f"{r['seconds']:.2f}" + (f" + burn {r['burn_seconds']:.2f}" if "burn_seconds" in r else "")
            flat = "yes" if not v["lake_problems"] else "no: " + "; ".join(v["lake_problems"])
            out.append(
                f"| {name} | {eps:.4g} | {key} | {v['vertices']} | {ratio} | {to_peer} | {seconds} | "
                f"{v['max_error']:.4g} ({v['max_error'] / eps:.3f}ε) | {v['uncovered_cells']} | "
                f"{v['crossing_edges']} | "
                f"{v['uncovered_segments']} of {v['checked_segments']} | {v['off_dem_line_vertices']} | {flat} |"
            )
    out += [""] + [f"- {note}" for note in notes]
    return "\n".join(out) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="the Front Range only, one run each")
    args = parser.parse_args(argv)
    _, checks, _ = import_project()
    repeats = 1 if args.quick else REPEATS
    started = time.perf_counter()
    load_before, core_before = os.getloadavg()[0], git_description()
    made = cases(args.quick)
    # Warm-up, not timed: the compiled loops load on the first run of each kind.
    warm = replace(made[0], z=made[0].z[:65, :65], valid=made[0].valid[:65, :65], lines=(), lakes=())
    run_ours(warm, False)
    results, notes, exit_code = {}, [], 0
    for case in made:
        lake_zs = [
            checks.lake_z(case.geotransform, case.z, case.valid, lake.rings) if lake.z is None else lake.z
            for lake in case.lakes
        ]
        entry = results.setdefault((case.name, case.tolerance), {})
        t0 = time.perf_counter()
        burned = burn(case, lake_zs)
        burn_seconds = time.perf_counter() - t0
        runs = {
            "ours": lambda case=case: run_ours(case, False),
            "ours + constraints": lambda case=case: run_ours(case, True),
            TILED: lambda case=case: run_ours(case, True, TILES),
            "pydelatin, burned": lambda case=case, burned=burned: run_delatin(case, burned),
            "pydelatin": lambda case=case: run_delatin(case, case.z),
        }
        for key, run in runs.items():
            try:
                vertices, triangles, seconds = timed(run, repeats)
            except Exception as error:  # reported in the table
                entry[key] = {"error": f"{type(error).__name__}: {error}"}
                if key.startswith("ours"):
                    exit_code = 3
                continue
            entry[key] = {"seconds": seconds, "verify": verify(case, lake_zs, vertices, triangles)}
            if key == "pydelatin, burned":
                entry[key]["burn_seconds"] = burn_seconds
            print(f"[{time.perf_counter() - started:6.1f}s] {case.name}: {key} done", file=sys.stderr, flush=True)
        for key in ("ours + constraints", TILED):
            ours = entry[key].get("verify")
            if ours is None:
                continue
            problems = []
            if ours["max_error"] > case.tolerance * (1 + REL_SLACK) or ours["uncovered_cells"]:
                problems.append(
                    f"error {ours['max_error']:.6g} > ε or {ours['uncovered_cells']} counted cells uncovered"
                )
            if (
                ours["crossing_edges"]
                or ours["uncovered_segments"]
                or ours["lake_problems"]
                or ours["off_dem_line_vertices"]
            ):
                problems.append("a constraint is not honoured")
            if problems:
                notes.insert(0, f"**{key} on {case.name}: " + "; ".join(problems) + "**")
                exit_code = max(exit_code, 1)
        line = case.lines[0].coordinates
        notes.append(
            f"{case.name}: {case.shape[0]} x {case.shape[1]} cells, river of {len(line)} vertices, "
            + (f"lake of {len(case.lakes[0].rings[0])} vertices at z {lake_zs[0]:g}" if case.lakes else "no lake")
        )
    meta = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "mode": "quick" if args.quick else f"full (seconds: median of {repeats})",
        "core": core_before if core_before == git_description() else f"{core_before}, then {git_description()}",
        "total wall": f"{time.perf_counter() - started:.0f} s",
        "load average (1 min) before / after": f"{load_before:.2f} / {os.getloadavg()[0]:.2f} (2 cores, shared)",
    }
    text = report(results, meta, notes)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(text)
    print(text)
    print(f"written {REPORT}; exit status {exit_code}", file=sys.stderr)
    return exit_code


if __name__ == "__main__":
    sys.exit(main())
