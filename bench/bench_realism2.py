"""Benchmark: realistic TIN elevations for coplanar patches, surface area and steepness (Lubiw &
Stroud #2-#4), and the REALISM option of simplifydem on real DEMs.

Run from the repository root (``make bench BENCHES=realism2``)::

    .venv/bin/python bench/bench_realism2.py           # every DEM
    .venv/bin/python bench/bench_realism2.py --quick   # the bundled DEMs, fewer small cases

Targets.  A 20 000-vertex ε-TIN (simplifydem's optimized method on a 513² fractal terrain,
refined to 0.75 ε, its slack for ε as the intervals): every objective of
``choose_elevations`` (geometry, checks and the measures before and after included) in at most
``TARGET_SECONDS``, PASS or FAIL.

REALISM.  For every DEM (the bundled ones and ../shared/data/dems/*.tif) at ε = 1 % of its relief:
the vertex count at ε and at (1 - r) ε with r = 0.25 (the reserve's cost), then for each
objective the objective before and after the choice inside the slack for ε, its seconds, and the
largest error measured by the independent evaluator (it must stay within ε).

Agreement.  The cone programs against generic solvers on small random TINs: smallest area
against L-BFGS-B with bounds, least steepness against SLSQP (largest relative difference).

Strips.  Theorem 5's strip algorithm against brute force over the flat-edge sets (bends ratio),
and the region-growing heuristic against brute force (patches gap) on small Delaunay TINs.

Tiles.  On the 20 000-vertex TIN: the share of the one-program improvement of the area that
overlapping tiles of 10 000 triangles keep, and their seconds.

Every target of the issue closes the report as a PASS / FAIL row: the 20 000-vertex seconds,
agreement within ``AREA_AGREEMENT`` and ``STEEPNESS_AGREEMENT``, every strip within 5 × its
brute-force optimum, REALISM within ε and better than the refined TIN on every bundled DEM (and
on every DEM), and the reserve's vertex cost.

The Markdown report is printed and written to ``build/bench_realism2.md``.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from checkout import import_checkout

REPO = Path(__file__).resolve().parents[1]
SHARED_DEMS = REPO.parent / "shared" / "data" / "dems"
BUNDLED_DEMS = REPO / "resources" / "sample_dem"
REPORT = REPO / "build" / "bench_realism2.md"
TARGET_SECONDS = 10.0
TARGET_VERTICES = 20_000
TOLERANCE_FRACTION = 0.01
RESERVE = 0.25
OBJECTIVES = ("extrema", "patches", "area", "steepness")
# Agreement with the generic solvers counts as reached within these relative differences (the
# tests' tolerances: SLSQP stops near the optimum, the second steepness level may add 1e-7).
AREA_AGREEMENT = 1e-6
STEEPNESS_AGREEMENT = 1e-5


def import_project():
    """``dem_simplifier`` and the test helpers importable (:func:`checkout.import_checkout`),
    realism_brute among them."""
    import_checkout("", "core/realism")


def target_tin():
    """A simplifydem TIN of about TARGET_VERTICES vertices on a fractal terrain, and its ε."""
    from terrain import fractal_terrain

    from dem_simplifier.core.sampling import grid_from_array
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    grid = grid_from_array(fractal_terrain(513, seed=0), (0.0, 10.0, 0.0, 5130.0, 0.0, -10.0))
    low, high = 0.5, 20.0  # ε bracket, in the terrain's z units (relief 1000)
    for _ in range(12):
        epsilon = np.sqrt(low * high)
        tin = simplify_grid(grid, 0.75 * epsilon)
        if abs(len(tin.vertices) - TARGET_VERTICES) <= 0.03 * TARGET_VERTICES:
            break
        low, high = (epsilon, high) if len(tin.vertices) > TARGET_VERTICES else (low, epsilon)
    return grid, tin, epsilon


def choose(tin, epsilon, objective, geographic=False, **options):
    from dem_simplifier.core.realism.elevation_choice import choose_elevations
    from dem_simplifier.core.realism.graph import tin_graph
    from dem_simplifier.core.realism.intervals import slack_intervals

    z = tin.vertices[:, 2]
    intervals = slack_intervals(z, tin.triangles, tin.triangle_max_error, epsilon)
    started = time.perf_counter()
    choice = choose_elevations(
        tin_graph(len(z), tin.triangles),
        intervals,
        objective,
        reference=z,
        triangles=tin.triangles,
        xy=tin.vertices[:, :2],
        geographic=geographic,
        **options,
    )
    return choice, time.perf_counter() - started


def target_rows(tin, epsilon):
    rows = []
    for objective in OBJECTIVES:
        choice, seconds = choose(tin, epsilon, objective)
        rows.append((objective, choice, seconds))
        print(f"target {objective}: {seconds:.2f} s", flush=True)
    return rows


def tile_study(tin, epsilon):
    from dem_simplifier.core.realism.area import smallest_area
    from dem_simplifier.core.realism.intervals import slack_intervals
    from dem_simplifier.core.realism.triangles import triangle_gradients

    z = tin.vertices[:, 2]
    intervals = slack_intervals(z, tin.triangles, tin.triangle_max_error, epsilon)
    gradients = triangle_gradients(tin.vertices[:, :2], tin.triangles)
    before = gradients.surface(z).sum()
    runs = {}
    for label, size in (("one program", 10**9), ("tiles of 10 000", 10_000)):
        started = time.perf_counter()
        result = smallest_area(gradients, intervals.lo, intervals.hi, z, max_tile_elements=size)
        runs[label] = (result, time.perf_counter() - started)
    whole = runs["one program"][0].area
    return before, whole, runs


def dem_rows(paths):
    from dem_simplifier.core.realism.refine_and_choose import realistic_tin, refinement_tolerance
    from dem_simplifier.core.sampling import read_dem
    from dem_simplifier.core.tin.grid_tin import simplify_grid

    rows = []
    for path in paths:
        grid = read_dem(path)
        relief = float(np.ptp(grid.z[grid.valid]))
        if relief <= 0:
            continue
        epsilon = TOLERANCE_FRACTION * relief
        geographic = abs(grid.geotransform[1]) < 0.1  # degrees
        plain = len(simplify_grid(grid, epsilon).vertices)
        tin = simplify_grid(grid, refinement_tolerance(epsilon, RESERVE))
        for objective in OBJECTIVES:
            started = time.perf_counter()
            result, choice = realistic_tin(grid, tin, epsilon, objective, geographic=geographic)
            seconds = time.perf_counter() - started
            rows.append((path.stem, epsilon, plain, len(tin.vertices), objective, choice, seconds, result.max_error))
            print(f"{path.stem} {objective}: {choice.before:.6g} -> {choice.after:.6g} in {seconds:.2f} s", flush=True)
    return rows


def agreement(count):
    from scipy.optimize import minimize
    from scipy.spatial import Delaunay

    from dem_simplifier.core.realism.area import smallest_area
    from dem_simplifier.core.realism.steepness import least_steep
    from dem_simplifier.core.realism.triangles import triangle_gradients

    rng = np.random.default_rng(0)
    area_gaps, steep_gaps = [], []
    for _ in range(count):
        n = int(rng.integers(8, 16))
        xy = rng.random((n, 2)) * 10
        gradients = triangle_gradients(xy, Delaunay(xy).simplices)
        z = rng.normal(size=n) * 3
        half = rng.random(n) * 2
        lo, hi = z - half, z + half
        area = smallest_area(gradients, lo, hi, z).area
        generic = min(
            minimize(
                lambda v, gradients=gradients: gradients.surface(v).sum(),
                np.clip(z + rng.normal(size=n), lo, hi),
                method="L-BFGS-B",
                bounds=list(zip(lo, hi)),
                options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 5000},
            ).fun
            for _ in range(3)
        )
        area_gaps.append((area - generic) / generic)
        steep = least_steep(gradients, lo, hi, z).max_steepness
        constraint = {
            "type": "ineq",
            "fun": lambda v, gradients=gradients: v[-1] - np.sqrt(np.sum(gradients.of(v[:-1]) ** 2, axis=1) + 1e-18),
        }
        result = minimize(
            lambda v: v[-1],
            np.r_[z, gradients.steepness(z).max() * 1.01],
            method="SLSQP",
            bounds=list(zip(lo, hi)) + [(0, None)],
            constraints=[constraint],
            options={"ftol": 1e-13, "maxiter": 2000},
        )
        reached = gradients.steepness(np.clip(result.x[:n], lo, hi)).max()
        steep_gaps.append((steep - reached) / reached)
    return np.array(area_gaps), np.array(steep_gaps)


def strip_study(count):
    from realism_brute import coplanar_optimum, roof_strip_case, two_plane_tin_case

    from dem_simplifier.core.realism.coplanar import count_patches, fewest_bends_strip, flat_tolerance, grow_patches
    from dem_simplifier.core.realism.triangles import triangle_adjacency

    rng = np.random.default_rng(1)
    strips, gaps = [], []
    for _ in range(count):
        xy, triangles, lo, hi = roof_strip_case(rng)
        chosen = fewest_bends_strip(xy, triangles, lo, hi)
        _, bends = count_patches(len(triangles), triangle_adjacency(xy, triangles), chosen, flat_tolerance(lo, hi))
        strips.append((bends, coplanar_optimum(xy, triangles, lo, hi)))
    for _ in range(max(count // 2, 4)):
        xy, triangles, z, lo, hi = two_plane_tin_case(rng, n_max=8)
        adjacency = triangle_adjacency(xy, triangles)
        tolerance = flat_tolerance(lo, hi)
        chosen = grow_patches(xy, triangles, adjacency, lo, hi, z, tolerance)
        patches, _ = count_patches(len(triangles), adjacency, chosen, tolerance)
        gaps.append(patches - coplanar_optimum(xy, triangles, lo, hi, key="patches"))
    return np.array(strips), np.array(gaps)


def number(value):
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def report(target, target_epsilon, tin_vertices, tiles, dems, agree, strips, gaps):
    lines = ["# Realistic elevations, part 2: patches, area, steepness, and REALISM in simplifydem", ""]
    lines += [
        f"## Targets: a {tin_vertices}-vertex TIN (fractal 513², refined to 0.75 ε, slack for ε = "
        f"{target_epsilon:.3g})",
        "",
    ]
    lines += [
        "| objective | before | after | exact | method | seconds | target | result |",
        "|---|---:|---:|---|---|---:|---:|---|",
    ]
    for objective, choice, seconds in target:
        lines.append(
            f"| {objective} | {number(choice.before)} | {number(choice.after)} | {choice.exact} | {choice.method} | "
            f"{seconds:.2f} | ≤ {TARGET_SECONDS:g} s | {'PASS' if seconds <= TARGET_SECONDS else 'FAIL'} |"
        )
    before, whole, runs = tiles
    lines += [
        "",
        "Tiles (area): "
        + "; ".join(
            f"{label}: {result.n_tiles} program(s), {seconds:.2f} s, keeps "
            f"{100 * (before - result.area) / (before - whole):.5f} % "
            "of the one program's improvement"
            for label, (result, seconds) in runs.items()
        )
        + ".",
        "",
    ]
    lines += [f"## REALISM on the DEMs: ε = {100 * TOLERANCE_FRACTION:g} % of relief, reserve r = {RESERVE}", ""]
    lines += [
        "Vertices: at ε without REALISM, and refined to (1 - r) ε with it (the reserve's cost). Max error: "
        "the independent evaluator after the choice (≤ ε always). Area in squared map units (m² on "
        "geographic DEMs), slope in degrees.",
        "",
    ]
    lines += [
        "| dem | ε | vertices at ε | at (1 - r) ε | cost | objective | before | after | seconds | max error |",
        "|---|---:|---:|---:|---:|---|---:|---:|---:|---:|",
    ]
    for name, epsilon, plain, reserved, objective, choice, seconds, error in dems:
        lines.append(
            f"| {name} | {epsilon:.3g} | {plain} | {reserved} | +{100 * (reserved - plain) / plain:.0f} % | "
            f"{objective} | {number(choice.before)} | {number(choice.after)} | {seconds:.2f} | {error:.4g} |"
        )
    area_gaps, steep_gaps = agree
    lines += ["", "## Agreement with generic solvers", ""]
    lines.append(
        f"- smallest area vs L-BFGS-B with bounds, {len(area_gaps)} TINs of 8-15 vertices: cone program minus "
        f"generic, relative: largest {area_gaps.max():.2e}, smallest {area_gaps.min():.2e};"
    )
    lines.append(
        f"- least steepness vs SLSQP, same TINs: largest {steep_gaps.max():.2e}, smallest {steep_gaps.min():.2e} "
        "(negative: the cone program is less steep)."
    )
    with_bends = strips[strips[:, 1] > 0]
    ratios = with_bends[:, 0] / with_bends[:, 1]
    lines += ["", "## Coplanar patches against brute force", ""]
    lines.append(
        f"- Theorem 5 on {len(strips)} random strips of 6-10 vertices: bends / fewest bends mean {ratios.mean():.2f}, "
        f"largest {ratios.max():.2f} (bound 5); optimal in {np.mean(strips[:, 0] == strips[:, 1]) * 100:.0f} %;"
    )
    counts = np.bincount(gaps)
    misses = "".join(f", +{k} in {c}" for k, c in enumerate(counts) if k and c)
    lines.append(
        f"- region growing on {len(gaps)} Delaunay TINs of 6-8 vertices: optimal in {counts[0]} "
        f"({100 * counts[0] / len(gaps):.0f} %){misses}; mean gap {gaps.mean():.2f} patches."
    )
    lines += ["", "## Targets of the issue", ""] + target_table(target, dems, agree, strips)
    return "\n".join(lines) + "\n"


def target_table(target, dems, agree, strips):
    """The issue's targets as a table of PASS / FAIL rows."""
    rows = ["| target | measured | result |", "|---|---|---|"]

    def row(name, measured, passed):
        rows.append(f"| {name} | {measured} | {'PASS' if passed else 'FAIL'} |")

    for objective, _, seconds in target:
        row(
            f"{objective} on the {TARGET_VERTICES}-vertex TIN ≤ {TARGET_SECONDS:g} s",
            f"{seconds:.2f} s",
            seconds <= TARGET_SECONDS,
        )
    area_gaps, steep_gaps = agree
    row(
        f"smallest area = L-BFGS-B's within {AREA_AGREEMENT:g} (relative)",
        f"largest difference {np.abs(area_gaps).max():.2e}",
        np.abs(area_gaps).max() <= AREA_AGREEMENT,
    )
    row(
        f"least steepness = SLSQP's within {STEEPNESS_AGREEMENT:g} (relative)",
        f"largest difference {np.abs(steep_gaps).max():.2e}",
        np.abs(steep_gaps).max() <= STEEPNESS_AGREEMENT,
    )
    within = int(np.sum(strips[:, 0] <= 5 * strips[:, 1]))
    row(
        "strip algorithm within 5 × the fewest bends (brute force)",
        f"{within} of {len(strips)} strips",
        within == len(strips),
    )
    bundled = {p.stem for p in BUNDLED_DEMS.glob("*.tif")}
    for scope, names in (("bundled DEMs", bundled), ("every DEM", {r[0] for r in dems})):
        chosen = [r for r in dems if r[0] in names]
        kept = sum(r[7] <= r[1] for r in chosen)
        improved = sum(r[5].after < r[5].before for r in chosen)
        row(f"REALISM keeps ε (independent evaluator), {scope}", f"{kept} of {len(chosen)} runs", kept == len(chosen))
        row(f"REALISM improves its objective, {scope}", f"{improved} of {len(chosen)} runs", improved == len(chosen))
    costs = sorted({(r[0], (r[3] - r[2]) / r[2]) for r in dems}, key=lambda item: item[1])
    if costs:
        rows.append(
            f"| the reserve's vertex cost reported (r = {RESERVE}) | +{100 * costs[0][1]:.0f} % ({costs[0][0]}) "
            f"to +{100 * costs[-1][1]:.0f} % ({costs[-1][0]}), median "
            f"+{100 * float(np.median([c for _, c in costs])):.0f} % | reported |"
        )
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    import_project()
    _, tin, epsilon = target_tin()
    target = target_rows(tin, epsilon)
    tiles = tile_study(tin, epsilon)
    paths = sorted(BUNDLED_DEMS.glob("*.tif"))
    if not args.quick and SHARED_DEMS.is_dir():
        paths += [p for p in sorted(SHARED_DEMS.glob("*.tif")) if p.name not in {q.name for q in paths}]
    dems = dem_rows(paths)
    agree = agreement(10 if args.quick else 40)
    strips, gaps = strip_study(12 if args.quick else 40)
    text = report(target, epsilon, len(tin.vertices), tiles, dems, agree, strips, gaps)
    REPORT.parent.mkdir(exist_ok=True)
    REPORT.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
