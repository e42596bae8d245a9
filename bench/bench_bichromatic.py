"""Benchmark of the red/blue partition (Theorem 6.4): the two scalable methods (rectangles, the
Delaunay merge) against the exact partition on small sets (triangles, median and worst ratio), and
their seconds and size on 10⁴ and 10⁵ points against the target (10⁴ points within 10 s).

Writes build/bench_bichromatic.md and prints the table.  ``--quick`` uses fewer and smaller small
sets and skips 10⁵ points.
"""

import argparse
import time
from pathlib import Path

import numpy as np
from checkout import import_checkout

REPO = Path(__file__).resolve().parents[1]
# The target: seconds for 10⁴ points with the scalable method.
TARGET = (10_000, 10.0)


def small_sets(sizes, seeds):
    """(name, blue, red) of random sets (as many red as blue points) and 4 x 4 grid colourings."""
    for n in sizes:
        for seed in range(seeds):
            rng = np.random.default_rng(1000 * n + seed)
            yield f"random, {n} blue + {n} red", rng.random((n, 2)), rng.random((n, 2))
    grid = np.array([[x, y] for y in range(4) for x in range(4)], dtype=float)
    for seed in range(seeds):
        blue = np.random.default_rng(seed).random(len(grid)) < 0.5
        blue[0] = True
        yield "4 x 4 grid, half blue", grid[blue], grid[~blue]


def large_sets(quick):
    """(name, blue, red): classes from a smooth field, so that blue comes in regions."""
    for n in (10_000,) if quick else (10_000, 100_000):
        xy = np.random.default_rng(n).random((n, 2)) * 1000 + [5e5, 4.4e6]
        field = np.sin(xy[:, 0] / 90) + np.cos(xy[:, 1] / 70)
        yield f"random at UTM offsets, {n} points", xy[field > 0.3], xy[field <= 0.3]
    side = 100
    grid = np.array([[x, y] for y in range(side) for x in range(side)], dtype=float)
    field = np.sin(grid[:, 0] / 9) + np.cos(grid[:, 1] / 7)
    yield f"{side} x {side} grid, {side * side} points", grid[field > 0.3], grid[field <= 0.3]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()

    import_checkout()
    from dem_simplifier.core.partition import bichromatic_partition

    scalable = ("rectangles", "delaunay_merge")
    rows = {}
    sizes, seeds = ((6, 10, 12), 5) if args.quick else ((6, 10, 14, 16), 8)
    for name, blue, red in small_sets(sizes, seeds):
        exact = len(bichromatic_partition(red, blue, method="exact").triangles)
        counts = [len(bichromatic_partition(red, blue, method=m).triangles) for m in scalable]
        rows.setdefault(name, []).append([exact] + counts)
    lines = [
        "| small sets: triangles / exact's | sets | exact triangles (mean) | rectangles median | rectangles worst | "
        "Delaunay merge median | Delaunay merge worst |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, values in rows.items():
        values = np.array(values, dtype=float)
        ratios = values[:, 1:] / values[:, :1]
        cells = " | ".join(f"{np.median(r):.2f} | {r.max():.2f}" for r in ratios.T)
        lines.append(f"| {name} | {len(values)} | {values[:, 0].mean():.1f} | {cells} |")

    lines += [
        "",
        "| large sets | method | blue | red | seconds | triangles | pieces | triangles per blue point |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    measured = {}
    for name, blue, red in large_sets(args.quick):
        for method in scalable:
            start = time.perf_counter()
            result = bichromatic_partition(red, blue, method=method)
            seconds = time.perf_counter() - start
            n = len(blue) + len(red)
            measured[(method, n)] = max(seconds, measured.get((method, n), 0.0))
            lines.append(
                f"| {name} | {method} | {len(blue)} | {len(red)} | {seconds:.2f} | {len(result.triangles)} | "
                f"{result.n_pieces} | {len(result.triangles) / len(blue):.3f} |"
            )
    n, limit = TARGET
    lines.append("")
    for method in scalable:
        seconds = measured[(method, n)]
        verdict = "PASS" if seconds <= limit else "FAIL"
        lines.append(
            f"Target {method}: {n} points within {limit:.0f} s: {verdict} (slowest {seconds:.2f} s, "
            "independent check included)."
        )
    table = "\n".join(lines)
    (REPO / "build").mkdir(exist_ok=True)
    (REPO / "build" / "bench_bichromatic.md").write_text(table + "\n")
    print(table)


if __name__ == "__main__":
    main()
