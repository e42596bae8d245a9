"""Benchmark: the partition method at DEM scale (``core.patches``) side by side with refinement
(``simplify_grid``, method optimized) and pydelatin, in one run.

Run from the repository root::

    .venv/bin/python bench/bench_patches.py            # everything (about 20 minutes)
    .venv/bin/python bench/bench_patches.py --quick    # no 4097 x 4097 terrain, no ablation
    .venv/bin/python bench/bench_patches.py --only goteborg --only city

For every DEM (the bundled ones, ``../shared/data/dems/*.tif``, and synthetic ones made by
``tests/terrain.py``: a town of gabled roofs on a slope and a terraced hillside) and every
ε = 0.2, 1 and 3 % of its relief, five methods run, each in a fresh Python process (its peak
memory is its own): pydelatin, refinement (``simplify_grid``, method optimized),
refinement with decimation (method smallest), ``partition`` (``simplify_patches``: every planar
patch kept) and ``auto`` (patches kept where they need fewer vertices than refinement, measured
tile by tile).  Every mesh is checked by the rasterizing evaluator of ``bench_tin.py``, which
shares nothing with ``core``.  The 4097 x 4097 fractal terrain runs at ε = 1 % only, the
partition method three times (the median is its time; once when it fails or takes more than
twice the target).  The fresh-process runs, the peak-memory reading, the evaluator, pydelatin's run and the loading
of DEMs are ``bench_tin.py``'s.

Targets (issue "The partition method at DEM scale"): on the urban DSM
(umep_goteborg_kronenhuset_DSM_1m) and the synthetic town at every ε, partition <= 0.6 x
pydelatin's vertices; on every other shared DEM, auto <= 1.05 x refinement's vertices (optimized,
and smallest's too); on the 4097 x 4097 terrain at 1 %, partition within 60 s and 2 GB.  The
report is printed and written to ``build/bench_patches.md``; the exit status is 1 when a mesh of
ours exceeds ε or leaves a valid cell uncovered, 3 when one of ours fails to run, else 0 (missed
targets are reported, not fatal).
"""

import argparse
import atexit
import importlib.util
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
REPORT = REPO / "build" / "bench_patches.md"

FRACTIONS = (0.002, 0.01, 0.03)
METHODS = ("delatin", "optimized", "smallest", "partition", "auto")
URBAN = ("umep_goteborg_kronenhuset_DSM_1m", "city512")
TARGET_URBAN_RATIO = 0.6  # partition / pydelatin vertices
TARGET_AUTO_RATIO = 1.05  # auto / refinement vertices
SCALE_DEM, SCALE_FRACTION = "fractal4097", 0.01
TARGET_SCALE_SECONDS, TARGET_SCALE_MB = 60.0, 2048.0
SCALE_RUNS = 3
# Contributions of the DP's breakline cuts and of corner merging, on these DEMs at 1 %.
ABLATION = ("umep_goteborg_kronenhuset_DSM_1m", "city512", "fractal_terrace257")
CHILD_TIMEOUT = 1800


def _bench_tin():
    """bench_tin.py as a module: its loaders, evaluator, child runner and pydelatin run."""
    spec = importlib.util.spec_from_file_location("bench_tin", HERE / "bench_tin.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


bench = _bench_tin()


def run_patches(grid, eps, measured=False, cuts=True, merge_corners=True):
    """simplify_patches, timed, as bench_tin's runners return their meshes."""
    from dem_simplifier.core.patches.patch_tin import simplify_patches

    t0 = time.perf_counter()
    tin = simplify_patches(grid, eps, measured=measured, cuts=cuts, merge_corners=merge_corners)
    seconds = time.perf_counter() - t0
    peak = bench.proc_status_mb("VmHWM")
    checks = {
        "self_max_error": float(tin.max_error),
        "within_tolerance": bool(tin.within_tolerance),
        "patches": int(tin.n_patches),
        "patch_triangles": int(np.count_nonzero(tin.triangle_patch >= 0)),
        "stats": {k: v for k, v in tin.stats.items() if k != "plane_fits"},
        "_coverable": bench.coverable_cells(grid.valid, tin.nodata_mode),
    }
    mesh = (tin.vertex_row.astype(np.int64), tin.vertex_col.astype(np.int64), tin.vertices[:, 2], tin.triangles)
    return mesh, seconds, peak, checks


PATCH_METHODS = {
    "partition": run_patches,
    "auto": lambda grid, eps: run_patches(grid, eps, measured=True),
    "partition_no_cuts": lambda grid, eps: run_patches(grid, eps, cuts=False),
    "partition_no_merging": lambda grid, eps: run_patches(grid, eps, merge_corners=False),
}


def discover(workdir, quick, only):
    """The DEMs of the table: bundled and shared GeoTIFFs, then the synthetic ones."""
    wanted = lambda name: not only or any(n.lower() in name.lower() for n in only)  # noqa: E731
    dems, seen = [], set()
    for folder, source in ((bench.BUNDLED_DEMS, "bundled"), (bench.SHARED_DEMS, "shared")):
        for path in sorted(folder.glob("*.tif")) if folder.is_dir() else ():
            if path.name not in seen and wanted(path.stem):
                seen.add(path.name)
                # A bundled DEM that is also a shared one counts among the shared DEMs' targets.
                shared = source == "shared" or (bench.SHARED_DEMS / path.name).is_file()
                dems.append(
                    {"name": path.stem, "kind": "tif", "path": str(path), "source": "shared" if shared else source}
                )
    terrain = bench.import_terrain()
    synthetic = [
        ("city512", lambda: terrain.synthetic_city(512, seed=0)),
        ("fractal_terrace257", lambda: terrain.terraced_terrain(257, seed=0)),
    ]
    if not quick:
        synthetic.append((SCALE_DEM, lambda: terrain.fractal_terrain(4097, seed=0)))
    for name, make in synthetic:
        if wanted(name):
            path = os.path.join(workdir, f"{name}.npy")
            np.save(path, make())
            dems.append({"name": name, "kind": "npy", "path": path, "source": "synthetic"})
    return dems


def _cases(dem, quick):
    """(fraction, methods, runs) to measure on one DEM."""
    if dem["name"] == SCALE_DEM:
        return [(SCALE_FRACTION, METHODS, {"partition": SCALE_RUNS})]
    cases = [(fraction, METHODS, {}) for fraction in FRACTIONS]
    if not quick and dem["name"] in ABLATION:
        cases.append((0.01, ("partition_no_cuts", "partition_no_merging"), {}))
    return cases


def _problem(result, eps):
    """Why a mesh of ours fails the guarantee, or None."""
    verify = result["verify"]
    if verify["max_error"] > eps * (1 + bench.REL_SLACK):
        return f"verified error {verify['max_error']:.6g} > ε {eps:.6g}"
    if verify["uncovered"]:
        return f"{verify['uncovered']} valid cells uncovered"
    if not result.get("within_tolerance", True):
        return "within_tolerance False"
    return None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the 4097 x 4097 terrain and the ablation")
    parser.add_argument("--only", action="append", metavar="NAME", help="DEMs whose name contains NAME (repeatable)")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        bench.METHODS.update(PATCH_METHODS)
        bench.child_main(*args.child)
        return 0

    started = time.perf_counter()
    workdir = tempfile.mkdtemp(prefix="dem_bench_patches_")
    atexit.register(shutil.rmtree, workdir, True)
    dems = discover(workdir, args.quick, args.only)
    results, notes, exit_code = {}, [], 0
    for dem in dems:
        grid = bench.load_grid(dem)
        values = grid.z[grid.valid]
        dem.update(
            rows=grid.shape[0],
            cols=grid.shape[1],
            voids=int(grid.valid.size - values.size),
            relief=float(values.max() - values.min()),
        )
        del grid, values
        for fraction, methods, runs in _cases(dem, args.quick):
            eps = fraction * dem["relief"]
            entry = results.setdefault((dem["name"], fraction), {"eps": eps})
            for method in methods:
                for run in range(runs.get(method, 1)):
                    spec = {
                        "method": method,
                        "dem": dem,
                        "eps": eps,
                        "fraction": fraction,
                        "run": run,
                        "verify": run == 0,
                    }
                    result = bench.run_child(spec, workdir, timeout=CHILD_TIMEOUT, script=__file__)
                    entry.setdefault(method + "_runs", []).append(result)
                    if run == 0:
                        entry[method] = result
                    status = (
                        f"V={result['vertices']} {result['seconds']:.2f}s {result['peak_mb']:.0f}MiB"
                        if result.get("ok")
                        else result.get("error")
                    )
                    print(f"{dem['name']} {fraction * 100:g}% {method}: {status}", file=sys.stderr, flush=True)
                    if not result.get("ok") or result["seconds"] > 2 * TARGET_SCALE_SECONDS:
                        break  # a median cannot bring it within the target: no repeats
                if method == "delatin":
                    continue
                result = entry[method]
                if not result.get("ok"):
                    notes.append(f"{method} FAILED on {dem['name']} at {fraction * 100:g} %: {result.get('error')}")
                    exit_code = 3
                elif _problem(result, eps):
                    notes.append(
                        f"{method} EXCEEDS the guarantee on {dem['name']} at {fraction * 100:g} %: "
                        f"{_problem(result, eps)}"
                    )
                    exit_code = max(exit_code, 1) if exit_code != 3 else 3
    report = build_report(dems, results, notes, time.perf_counter() - started, args.quick)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(report)
    print(report)
    print(f"written {REPORT}; exit status {exit_code}", file=sys.stderr)
    return exit_code


def _vertices(entry, method):
    result = entry.get(method)
    return result["vertices"] if result and result.get("ok") else None


def _seconds(entry, method):
    runs = [r["seconds"] for r in entry.get(method + "_runs", []) if r.get("ok")]
    return float(np.median(runs)) if runs else None


def _ratio(a, b):
    return a / b if a is not None and b else None


def _fmt(value, digits=3):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}g}" if abs(value) < 10**digits else f"{value:.0f}"


def _verified(entry, method):
    result = entry.get(method)
    if not result or not result.get("ok"):
        return "FAILED"
    error = result["verify"]["max_error"] / entry["eps"]
    return f"{error:.3f}ε" + (" **uncovered**" if result["verify"]["uncovered"] else "")


def build_report(dems, results, notes, total_seconds, quick):
    lines = [
        "# Partition method at DEM scale: benchmark",
        "",
        f"- date {time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} CPUs, numpy {np.__version__}, "
        f"total {total_seconds:.0f} s{', --quick' if quick else ''}",
        "- V: vertices; s: wall seconds of the call (ours include core's independent check); "
        "MiB: peak resident memory of the fresh process; R = refinement (simplify_grid, optimized), "
        "S = refinement and decimation (smallest), P = partition, A = auto, D = pydelatin; "
        "err: the benchmark's own evaluator over every valid "
        "cell, as a fraction of ε (P, A). † DEM with nodata (pydelatin gets nearest-value filled voids).",
        "",
        "| dem | ε (% relief) | D V | R V | S V | P V | A V | P/D | A/D | A/R | P/R | A/S "
        "| D s | R s | S s | P s | A s "
        "| P MiB | P err | A err | patches P / A |",
        "|---|---|" + "---:|" * 19,
    ]
    for dem in dems:
        for fraction in FRACTIONS:
            entry = results.get((dem["name"], fraction))
            if entry is None or "delatin" not in entry:
                continue
            v = {m: _vertices(entry, m) for m in METHODS}
            p, a = entry.get("partition") or {}, entry.get("auto") or {}
            name = f"{dem['name']} {dem['rows']}×{dem['cols']}" + (" †" if dem["voids"] else "")
            lines.append(
                "| "
                + " | ".join(
                    [
                        name,
                        f"{_fmt(entry['eps'], 4)} ({fraction * 100:g} %)",
                        *(str(v[m]) if v[m] is not None else "FAILED" for m in METHODS),
                        *(
                            _fmt(_ratio(x, y))
                            for x, y in (
                                (v["partition"], v["delatin"]),
                                (v["auto"], v["delatin"]),
                                (v["auto"], v["optimized"]),
                                (v["partition"], v["optimized"]),
                                (v["auto"], v["smallest"]),
                            )
                        ),
                        *(_fmt(_seconds(entry, m)) for m in METHODS),
                        _fmt(p.get("peak_mb"), 4),
                        _verified(entry, "partition"),
                        _verified(entry, "auto"),
                        f"{p.get('patches', '–')} / {a.get('patches', '–')}",
                    ]
                )
                + " |"
            )
    lines += ["", "## Targets", "", "| target | case | measured | result |", "|---|---|---|---|"]
    for dem in dems:
        for fraction in FRACTIONS:
            entry = results.get((dem["name"], fraction))
            if entry is None or "delatin" not in entry:
                continue
            case = f"{dem['name']} {fraction * 100:g} %"
            if dem["name"] in URBAN:
                r = _ratio(_vertices(entry, "partition"), _vertices(entry, "delatin"))
                lines.append(
                    f"| partition ≤ {TARGET_URBAN_RATIO} × pydelatin | {case} | {_fmt(r)} | "
                    f"{'–' if r is None else ('PASS' if r <= TARGET_URBAN_RATIO else 'FAIL')} |"
                )
            elif dem["source"] == "shared":
                for label, method in (("refinement", "optimized"), ("refinement and decimation", "smallest")):
                    r = _ratio(_vertices(entry, "auto"), _vertices(entry, method))
                    lines.append(
                        f"| auto ≤ {TARGET_AUTO_RATIO} × {label} | {case} | {_fmt(r)} | "
                        f"{'–' if r is None else ('PASS' if r <= TARGET_AUTO_RATIO else 'FAIL')} |"
                    )
    scale = results.get((SCALE_DEM, SCALE_FRACTION))
    if scale is not None:
        seconds, peak = _seconds(scale, "partition"), (scale.get("partition") or {}).get("peak_mb")
        times = ", ".join(f"{r['seconds']:.1f}" for r in scale.get("partition_runs", []) if r.get("ok"))
        lines.append(
            f"| partition ≤ {TARGET_SCALE_SECONDS:g} s | {SCALE_DEM} 1 % | median {_fmt(seconds)} s ({times}) | "
            f"{'–' if seconds is None else ('PASS' if seconds <= TARGET_SCALE_SECONDS else 'FAIL')} |"
        )
        lines.append(
            f"| partition ≤ 2 GB | {SCALE_DEM} 1 % | {_fmt(peak, 4)} MiB | "
            f"{'–' if peak is None else ('PASS' if peak <= TARGET_SCALE_MB else 'FAIL')} |"
        )
    ablation = [(dem, results.get((dem["name"], 0.01))) for dem in dems]
    ablation = [(dem, entry) for dem, entry in ablation if entry and "partition_no_cuts" in entry]
    if ablation:
        lines += [
            "",
            "## What each technique contributes (ε = 1 %)",
            "",
            "| dem | refinement V | partition V | without breakline cuts | without corner merging "
            "| DP pieces with / without cuts |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for dem, entry in ablation:
            pieces = [(entry.get(m) or {}).get("stats", {}).get("pieces") for m in ("partition", "partition_no_cuts")]
            lines.append(
                f"| {dem['name']} | {_vertices(entry, 'optimized')} | {_vertices(entry, 'partition')} | "
                f"{_vertices(entry, 'partition_no_cuts')} | {_vertices(entry, 'partition_no_merging')} | "
                f"{pieces[0]} / {pieces[1]} |"
            )
    if notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in notes]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
