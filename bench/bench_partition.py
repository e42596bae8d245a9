"""Benchmark of the partition engine: DP seconds and peak memory for n = 6..12 (plane fit and
red/blue) against the issue's targets, the same at the exact limits the help states, many red
points, the DP's size against the greedy cover and refinement (random points and DEM samples on a
grid), and Lemma 5.1's constant.

Each DP run is a fresh process (peak memory is its own).  Writes build/bench_partition.md and
prints the table.  ``--quick`` runs n = 6..9 only and skips the limits.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from checkout import import_checkout

REPO = Path(__file__).resolve().parents[1]
# The targets: seconds for n = 10 under plane fit and n = 12 under red/blue.
TARGETS = {"plane": (10, 60.0), "rb": (12, 60.0)}

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
from dem_simplifier.core.partition import Bichromatic, PlaneFit, compliant_partition
kind, n, n_red = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rng = np.random.default_rng(n)
xy = rng.random((n, 2))
if kind == "plane":
    z = np.sin(4 * xy[:, 0]) + xy[:, 1] ** 2
    constraint = PlaneFit.within(xy, z, 0.05)
else:
    constraint = Bichromatic(rng.random((n_red, 2)))
start = time.perf_counter()
result = compliant_partition(xy, constraint)
print(json.dumps({"seconds": time.perf_counter() - start, "size": result.size,
                  "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def run_child(parent, kind, n, n_red=None):
    args = [sys.executable, "-c", CHILD, str(parent), kind, str(n), str(n if n_red is None else n_red)]
    return json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)


def dem_window(size, first_row=40, stride=3):
    """x, y, z of a size x size window of the bundled DEM's cell centres (degrees, on a grid)."""
    from dem_simplifier.core.sampling import cell_centres, read_dem

    grid = read_dem(REPO / "resources" / "sample_dem" / "landlab_srtm_frontrange_CO.tif")
    rows, cols = np.meshgrid(np.arange(size) * stride + first_row, np.arange(size) * stride + 10, indexing="ij")
    x, y = cell_centres(grid.geotransform, rows.ravel(), cols.ravel())
    return x, y, grid.z[rows.ravel(), cols.ravel()].astype(np.float64)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()

    parent = import_checkout()
    from dem_simplifier.core.partition import Bichromatic, compliant_partition, greedy_cover, separable_from_partition
    from dem_simplifier.core.partition.bichromatic import EXACT_LIMIT as RED_BLUE_LIMIT
    from dem_simplifier.core.partition.separable import leaves
    from dem_simplifier.core.points import simplify_points
    from dem_simplifier.core.points.point_tin import EXACT_LIMIT as PLANE_LIMIT

    lines = [
        "| n | plane-fit DP s | plane-fit peak MiB | red/blue DP s | red/blue peak MiB |",
        "|---:|---:|---:|---:|---:|",
    ]
    measured = {}
    for n in range(6, 10) if args.quick else range(6, 13):
        plane, rb = run_child(parent, "plane", n), run_child(parent, "rb", n)
        measured[("plane", n)], measured[("rb", n)] = plane["seconds"], rb["seconds"]
        lines.append(
            f"| {n} | {plane['seconds']:.3f} | {plane['peak_mib']:.0f} | {rb['seconds']:.3f} | {rb['peak_mib']:.0f} |"
        )
    lines.append("")
    for kind, name in (("plane", "plane fit"), ("rb", "red/blue")):
        n, limit = TARGETS[kind]
        if (kind, n) in measured:
            verdict = "PASS" if measured[(kind, n)] <= limit else "FAIL"
            lines.append(f"Target {name}, n = {n} within {limit:.0f} s: {verdict} ({measured[(kind, n)]:.2f} s).")
    if not args.quick:
        lines += ["", "| at the exact limit | n | DP s | peak MiB |", "|---|---:|---:|---:|"]
        for kind, name, n in (("plane", "plane fit", PLANE_LIMIT), ("rb", "red/blue (n red)", RED_BLUE_LIMIT)):
            row = run_child(parent, kind, n)
            lines.append(f"| {name} | {n} | {row['seconds']:.1f} | {row['peak_mib']:.0f} |")
        lines += ["", "| red/blue, 12 blue | red points | DP s | peak MiB |", "|---|---:|---:|---:|"]
        for n_red in (1_000, 10_000, 100_000):
            row = run_child(parent, "rb", 12, n_red)
            lines.append(f"| random | {n_red} | {row['seconds']:.2f} | {row['peak_mib']:.0f} |")

    lines += [
        "",
        "| points | n | ε | exact vertices (pieces) | greedy cover vertices (pieces) | refinement vertices |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    cases = []
    for n in (8, 12) if args.quick else (8, 12, 16):
        rng = np.random.default_rng(n)
        xy = rng.random((n, 2))
        cases.append(("random", n, xy[:, 0], xy[:, 1], np.sin(4 * xy[:, 0]) + xy[:, 1] ** 2, 0.05))
    for size in (3, 4):
        cases.append(("DEM grid (degrees)", size * size, *dem_window(size), 5.0))
    for name, n, x, y, z, tolerance in cases:
        row = [simplify_points(x, y, z, tolerance, method=m) for m in ("exact", "greedy_cover", "refinement")]
        lines.append(
            f"| {name} | {n} | {tolerance:g} | {len(row[0].vertices)} ({row[0].n_pieces}) | "
            f"{len(row[1].vertices)} ({row[1].n_pieces}) | {len(row[2].vertices)} |"
        )
    lines += ["", "| points | n blue | DP pieces | greedy cover pieces |", "|---|---:|---:|---:|"]
    grid = np.array([[x, y] for y in range(4) for x in range(5)], dtype=float)
    black = grid.sum(axis=1) % 2 == 0
    rb_cases = []
    for n in (8, 12):
        rng = np.random.default_rng(100 + n)
        rb_cases.append(("random, n red", rng.random((n, 2)), rng.random((n, 2))))
    rb_cases.append(("checkerboard 5 x 4", grid[black], grid[~black]))
    for name, blue, red in rb_cases:
        lines.append(
            f"| {name} | {len(blue)} | {compliant_partition(blue, Bichromatic(red)).size} | "
            f"{len(greedy_cover(blue, Bichromatic(red)).pieces)} |"
        )

    sys.path.insert(0, str(REPO / "tests" / "core" / "partition"))
    from test_canonical import GRID, GRID_SIZE, grid_partition, random_partition

    lines += [
        "",
        "| Lemma 5.1 input | partitions | mean k | mean size / k | mean size / (k log₂ k) | max size / (k log₂ k) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    inputs = {
        "random strips, 16 trapezoids, 200 random points": lambda rng: (
            rng.random((200, 2)),
            random_partition(rng, 16),
        ),
        "bricks on a 6 x 6 grid (no trapezoid crosses), the grid's points (on the cuts)": lambda rng: (
            GRID,
            grid_partition(rng, GRID_SIZE, False),
        ),
        "the same bricks, 300 random points": lambda rng: (
            rng.random((300, 2)) * (GRID_SIZE - 1),
            grid_partition(rng, GRID_SIZE, False),
        ),
    }
    for name, make in inputs.items():
        ks, ratios, constants = [], [], []
        for seed in range(10 if args.quick else 30):
            points, partition = make(np.random.default_rng(seed))
            k = len([p for p in partition if p.contains(points[:, 0], points[:, 1]).any()])
            size = len(leaves(separable_from_partition(partition, points)))
            ks.append(k)
            ratios.append(size / k)
            constants.append(size / (k * np.log2(k)))
        lines.append(
            f"| {name} | {len(ks)} | {np.mean(ks):.1f} | {np.mean(ratios):.2f} | {np.mean(constants):.3f} | "
            f"{np.max(constants):.3f} |"
        )
    table = "\n".join(lines)
    (REPO / "build").mkdir(exist_ok=True)
    (REPO / "build" / "bench_partition.md").write_text(table + "\n")
    print(table)


if __name__ == "__main__":
    main()
