"""Benchmark: a 50 000² raster on one machine (issue 25) — peak memory, wall time and throughput
of a whole ``qgis_process`` run under MEMORY_LIMIT=2048 at ε = 1 % of relief, against the 12 000²
DEM of the same terrain at the same ε fraction, both TINs verified independently.

Run from the repository root (``make bench BENCHES=huge``; not in a plain ``make bench``)::

    .venv/bin/python bench/bench_huge.py                  # 12 000² and 50 000² (about an hour)
    .venv/bin/python bench/bench_huge.py --sizes 3000 6000 --cache /tmp/dems   # a quick try

The DEMs are made once by ``bench_tiles.make_dem`` (block by block: 10 GB at 50 000², so 10 GB of
disk) into a cache folder (``--cache``, by default ``$XDG_CACHE_HOME/dem_simplifier``, else
``~/.cache/dem_simplifier``; outside the checkout, so ``make clean`` keeps them) and reused
while their stamp says they are complete.  Both are at the 12 000² DEM's scale: the larger one
continues the same terrain (the coarse fractal mirrored), with the 12 000² DEM's lake every
12 000 cells and one lake 6 000 cells across (whole tiles of nodata), so that its cost per cell
can be compared.  They are tiled GeoTIFFs of 512² blocks, uncompressed: a codec would cost CPU
in every read on a shared 2-core machine, and the file's size is then known, to check.

Each DEM is simplified by a fresh ``qgis_process run demsimplifier:simplifydem`` (MEMORY_LIMIT,
ε = 1 % of the DEM's relief, the TIN streamed to a GeoPackage), its peak memory sampled as
``bench_tiles`` samples it (qgis_process and all its worker processes), with the load averages
before and after (the machine is shared); its TIN is then checked window by window by
``bench_tiles.verify``, independently of ``core``.  Throughput is cells per second of the whole
run, of CPU time (all its processes, user and system: the target, as the wall time of a shared
machine is also the others' load) and of wall time.

The report is printed and written to ``build/bench_huge.md``; exit status 1 when a verified TIN
breaks ε, coverage or conformity.
"""

import argparse
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
import bench_tiles  # noqa: E402

WORK = REPO / "build" / "bench_huge"
REPORT = REPO / "build" / "bench_huge.md"
SIZES = (12000, 50000)
MEMORY_LIMIT = 2048  # MiB
TOLERANCE_SHARE = 0.01  # of the DEM's relief
TARGET_PEAK_MIB = 3072
# The larger DEM's cells a second at least this share of the smaller one's: cost linear in cells.
TARGET_THROUGHPUT_RATIO = 0.8
# Both DEMs are at the 12 000² DEM's scale, so the larger continues the same terrain (mirrored).
SCALE = bench_tiles.terrain_scale(12000)
CREATION_OPTIONS = ("TILED=YES", "BLOCKXSIZE=512", "BLOCKYSIZE=512", "BIGTIFF=YES")
PERIOD = 12000  # the 12 000² DEM's lake recurs every PERIOD cells


def lakes(size):
    """The 12 000² DEM's lake every PERIOD cells, and in a larger DEM one lake of a few tiles."""
    ((row, col, radius),) = bench_tiles.default_lakes(PERIOD)
    found = [(row + i, col + j, radius) for i in range(0, size, PERIOD) for j in range(0, size, PERIOD)]
    if size > PERIOD:
        found += bench_tiles.default_lakes(size)
    return [lake for lake in found if lake[0] < size and lake[1] < size]


def default_cache():
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "dem_simplifier"


def make_dem(cache, size):
    """The cached size² DEM (made when missing or incomplete): its path, relief and the seconds
    spent making it (None when reused)."""
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"bench_huge_dem{size}.tif"
    needed = size * size * 4
    free = shutil.disk_usage(cache).free
    started = time.perf_counter()
    if not path.with_suffix(".json").exists() and free < needed * 1.05:
        raise SystemExit(
            f"{cache} has {free / 2**30:.1f} GiB free, the {size}² DEM needs {needed / 2**30:.1f} GiB: "
            "free some space or give another --cache"
        )
    relief, made = bench_tiles.make_dem(path, size, SCALE, lakes(size), CREATION_OPTIONS)
    return path, relief, time.perf_counter() - started if made else None


def machine():
    memory = next(line.split()[1] for line in open("/proc/meminfo") if line.startswith("MemTotal:"))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
    edited = subprocess.run(
        ["git", "status", "--porcelain", "core", "plugin"], cwd=REPO, capture_output=True, text=True
    ).stdout.strip()
    return (
        f"{platform.node()}: {os.cpu_count()} cores, {int(memory) / 2**20:.1f} GiB, {platform.platform()}; "
        f"commit {commit.stdout.strip()}{' with uncommitted edits in core/ or plugin/' if edited else ''}"
    )


def loads(load):
    return "/".join(f"{value:.1f}" for value in load)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cache", type=Path, default=default_cache(), help="folder of the generated DEMs")
    parser.add_argument("--sizes", type=int, nargs=2, default=SIZES, help="the two DEM sides (default 12000 50000)")
    options = parser.parse_args()
    bench_tin, tile_checks = bench_tiles.import_project()
    WORK.mkdir(parents=True, exist_ok=True)
    profile = bench_tiles.plugin_profile()
    lines, notes, runs, failed = [], [], {}, False

    def report(*new_lines):
        """Print the lines and rewrite the report with them, so a long run shows each row when measured."""
        lines.extend(new_lines)
        REPORT.write_text("\n".join(lines) + "\n")
        print("\n".join(new_lines), flush=True)

    small, large = options.sizes
    report(
        f"# A {large:,}² raster on one machine (issue 25), ε = {TOLERANCE_SHARE:.0%} of relief, "
        f"MEMORY_LIMIT={MEMORY_LIMIT}",
        "",
        machine(),
        "",
        "| target | measured | result |",
        "| --- | --- | --- |",
    )
    try:
        for size in (small, large):
            dem, relief, made = make_dem(options.cache, size)
            tolerance = TOLERANCE_SHARE * relief
            out = WORK / f"tin{size}.gpkg"
            out.unlink(missing_ok=True)
            run = bench_tiles.qgis_process(
                [f"INPUT={dem}", "BAND=1", f"TOLERANCE={tolerance}", f"MEMORY_LIMIT={MEMORY_LIMIT}", f"OUTPUT={out}"],
                profile,
            )
            started = time.perf_counter()
            checked = bench_tiles.verify(dem, out, bench_tin, tile_checks, tolerance)
            checking = time.perf_counter() - started
            runs[size] = run
            failed |= checked["bad"]
            results = run.results
            vertices = float(results["VERTEX_COUNT"])
            if size == large:
                report(
                    f"| peak RSS of the whole run, {size:,}², ≤ {TARGET_PEAK_MIB / 1024:g} GiB | "
                    f"{run.peak_mib:.0f} MiB (qgis_process alone {run.own_peak_mib:.0f} MiB) | "
                    f"{'PASS' if run.peak_mib <= TARGET_PEAK_MIB else 'FAIL'} |"
                )
            report(
                f"| {size:,}² independent check: every valid cell within ε = {tolerance:.2f} m, none uncovered, "
                f"no overlap, no T-junction, no repeated vertex | {checked['max_error']:.4f} m, "
                f"{checked['outside_triangles']} uncovered, {checked['overlap_cells']} overlaps, "
                f"{checked['t_junctions']} T-junctions, {checked['repeated_vertices']} repeated vertices | "
                f"{'FAIL' if checked['bad'] else 'PASS'} |"
            )
            tiled = "; ".join(line.strip() for line in run.log.splitlines() if "Tiled run" in line)
            origin = "reused" if made is None else f"made in {made:.0f} s"
            notes += [
                f"{size:,}²: DEM {origin} ({dem}, relief {relief:.1f} m); "
                f"{run.seconds:.0f} s wall, {run.cpu_seconds:.0f} s CPU, {size * size / run.seconds / 1e6:.2f} M "
                f"cells/s, peak {run.peak_mib:.0f} MiB "
                f"(qgis_process alone {run.own_peak_mib:.0f} MiB), load average {loads(run.load_before)} before, "
                f"{loads(run.load_after)} after (1/5/15 min); {vertices:.0f} vertices "
                f"(one per {size * size / vertices:.0f} cells), {float(results['TRIANGLE_COUNT']):.0f} triangles, "
                f"GeoPackage {out.stat().st_size / 2**20:.0f} MiB; checked in {checking:.0f} s. {tiled}",
                f"{size:,}² checks: {checked}",
            ]
        # The cost is the CPU time: wall time on a shared machine is also the others' load.
        for name, seconds, verdict in (("CPU", "cpu_seconds", True), ("wall", "seconds", False)):
            rate = {size: size * size / getattr(runs[size], seconds) for size in runs}
            ratio = rate[large] / rate[small]
            passed = "PASS" if ratio >= TARGET_THROUGHPUT_RATIO else "FAIL"
            report(
                f"| cost linear in cells: {large:,}²'s cells per {name} second ≥ {TARGET_THROUGHPUT_RATIO:g} × "
                f"{small:,}²'s | {rate[large] / 1e6:.2f} M / {rate[small] / 1e6:.2f} M = {ratio:.2f} × "
                f"({getattr(runs[large], seconds):.0f} s / {getattr(runs[small], seconds):.0f} s; load average "
                f"{loads(runs[large].load_before)} / {loads(runs[small].load_before)} before) | "
                f"{passed if verdict else f'reference ({passed.lower()})'} |"
            )
    finally:
        shutil.rmtree(profile, ignore_errors=True)
        report("", *notes)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
