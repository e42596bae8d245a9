"""Fault injection through qgis_process: every kind of output, with a good old file at its
destination, meets kill -9, SIGTERM or a full disk (``RLIMIT_FSIZE`` with SIGXFSZ ignored, and,
where this process may mount one, a tmpfs with little space left) at a random moment of the run.

After each fault the destination holds the old file byte-identical or a complete new one, read
back independently (a GeoPackage passes SQLite's integrity check and holds the new rows, its
R-tree as many; a GeoTIFF gives the new checksum; a 2DM mesh parses whole; a shapefile's .shp,
.shx and .dbf agree; JSON and HTML are whole), and a run that reports success has replaced them
all.  No process of the run is left (it runs in a session of its own, which its workers inherit).
A killed run leaves only its hidden staging folders and lock files (and, in a GeoPackage it was
adding a layer to, SQLite's journal of the transaction, which the next reader rolls back), and the
next run writing the same files removes them (docs/design.md, "Nothing is lost"), or finishes moving the
files of an output the killed run had begun to move into place; SIGTERM is a cancel (exit 1,
"Cancelled") and leaves nothing, nor does a full disk.  A GeoPackage a layer is added to holds,
after any fault, exactly its old layers or the old ones and the complete new one: no staged layer.

Before each injection the old files are put back, and what a killed run left is kept, so that
every injection starts from the old files and is also the next run of the one before.  The
moments and sizes are drawn from a seeded RNG: a failure replays with the same
``DEM_SIMPLIFIER_FAULT_SEED``; ``DEM_SIMPLIFIER_FAULTS`` sets the number of injections (by default
each scenario meets each fault once), e.g. ``DEM_SIMPLIFIER_FAULTS=200`` for a soak (add ``-s``
to see each injection's outcome).
"""

import hashlib
import json
import os
import re
import resource
import shutil
import signal
import sqlite3
import struct
import subprocess
import sys
import threading
import time
from collections import Counter
from contextlib import closing

import numpy as np
import pytest
from osgeo import gdal, ogr
from process_checks import kill, launched, session_members, still_running
from sample_dems import FRONT_RANGE
from test_bichromaticpartition import coloured_points, write_coloured

SEED = int(os.environ.get("DEM_SIMPLIFIER_FAULT_SEED", "21"))
FAULTS = ("kill -9", "SIGTERM", "full disk")
# Where this process may mount one (root, as in a container), half the full disks are a full file system
# for real: the outputs' folder is a tmpfs of TMPFS_SIZE, shrunk for the run to what it holds plus a drawn size.
FULL_TMPFS = "full tmpfs"
TMPFS_SIZE = "1g"
# Seconds for the run's processes to end once it has ended or been killed (its workers die with it).
END_SECONDS = 10
# The share of kill -9 and SIGTERM that strike at any moment of the run, QGIS's start-up included;
# the others strike while the outputs are written, from the moment the run's first lock file or staging
# folder appears.
ANYWHERE = 0.25
# File size limits of the full disk (free space of the full tmpfs), drawn log-uniformly from this many
# bytes up to LARGEST_LIMIT times the largest output (which lets some runs through).
SMALLEST_LIMIT = 8 << 10
LARGEST_LIMIT = 3
# Faults in the writes strike up to this many times the measured time from the first lock file to the end
# of the run, so that some land while the files are moved into place, or after.
WRITES_SPAN = 1.5
# What a killed run may leave beside a destination: its staging folder and its lock file.
KILLED_RUN_LEFTOVER = re.compile(r"\.(?P<destination>.+)\.(?:[A-Za-z0-9_]{8}\.tmp|lock)")
STAGED_LAYER = re.compile(r"__staged_[0-9a-f]{8}$")


# Independent checks: each reads a complete file back and returns what identifies its content, or fails.


def digest(blobs):
    return hashlib.sha256(b"".join(blobs)).hexdigest()


def geopackage_content(path, writable=False):
    """Per layer: its rows counted and its geometries hashed in any order (a tiled run's workers
    finish in any order), after SQLite's integrity check and a check that the R-tree indexes every
    row.  ``writable`` lets SQLite roll back what a killed transaction left in the file, as any
    reader of it would."""
    uri = f"{path.as_uri()}?mode={'rw' if writable else 'ro'}"
    with closing(sqlite3.connect(uri, uri=True)) as db:
        assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)], f"{path} is damaged"
        content = {}
        layers = db.execute("SELECT table_name, column_name FROM gpkg_geometry_columns ORDER BY table_name").fetchall()
        for table, column in layers:
            name, column = (identifier.replace('"', '""') for identifier in (table, column))
            geometries = sorted(blob for (blob,) in db.execute(f'SELECT "{column}" FROM "{name}"'))
            (indexed,) = db.execute(f'SELECT count(*) FROM "rtree_{name}_{column}"').fetchone()
            assert indexed == len(geometries), (
                f"the R-tree of {table} in {path} indexes {indexed} of {len(geometries)} rows"
            )
            content[table] = (len(geometries), digest(geometries))
    return content


def staged_layers(path):
    dataset = ogr.Open(str(path))
    return [layer.GetName() for layer in dataset if STAGED_LAYER.search(layer.GetName())]


def geotiff_content(path):
    gdal.ErrorReset()
    dataset = gdal.Open(str(path))
    checksum = dataset.GetRasterBand(1).Checksum()
    assert gdal.GetLastErrorType() < gdal.CE_Failure and checksum >= 0, f"{path} does not read back"
    return dataset.RasterXSize, dataset.RasterYSize, checksum


def mesh_content(path):
    """Node and element counts of a whole MESH2D file: ids numbered from 1, every element's nodes there."""
    text = path.read_text()
    assert text.startswith("MESH2D\n") and text.endswith("\n"), f"{path} is cut short"
    elements = np.array([line.split()[1:5] for line in text.splitlines() if line.startswith("E3T ")], np.int64)
    nodes = [line.split() for line in text.splitlines() if line.startswith("ND ")]
    node_ids = np.array([node[1] for node in nodes], np.int64)
    assert all(len(node) == 5 for node in nodes), f"{path} has a node cut short"
    assert np.array_equal(node_ids, np.arange(1, len(nodes) + 1)), f"{path}'s nodes are not numbered 1 to n"
    assert np.array_equal(elements[:, 0], np.arange(1, len(elements) + 1)), f"{path}'s elements are not numbered"
    assert elements[:, 1:].min() >= 1 and elements[:, 1:].max() <= len(nodes), f"{path} misses nodes"
    return len(nodes), len(elements)


def shapefile_content(path):
    """The feature count of a whole shapefile, on which its .shp, .shx and .dbf agree, and its
    geometries hashed in any order."""
    shp, shx, dbf = (path.with_suffix(suffix).read_bytes() for suffix in (".shp", ".shx", ".dbf"))
    count = (len(shx) - 100) // 8
    assert struct.unpack(">i", shp[24:28])[0] * 2 == len(shp), f"{path} is cut short"
    if count:  # the .shx's last record (offset and length in 16-bit words, past its header) ends the .shp
        offset, length = struct.unpack(">ii", shx[-8:])
        assert (offset + 4 + length) * 2 == len(shp), f"{path}'s .shx does not index its .shp"
    records, header, width = struct.unpack("<IHH", dbf[4:12])
    assert records == count and len(dbf) in (header + records * width, header + records * width + 1), (
        f"{path}'s .dbf holds {records} records, its .shx {count}"
    )
    dataset = ogr.Open(str(path))
    geometries = sorted(bytes(feature.GetGeometryRef().ExportToIsoWkb()) for feature in dataset.GetLayer(0))
    assert len(geometries) == count
    return count, digest(geometries)


def json_content(path):
    return json.loads(path.read_text())


def html_content(path):
    text = path.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") and text.rstrip().endswith("</html>"), (
        f"{path} is cut short"
    )
    return hashlib.sha256(text.encode()).hexdigest()


class Output:
    """One output of a scenario: the file ``name`` in the run's folder, read back by ``content``;
    ``agrees(content, results)`` says whether the content is what the run reported."""

    def __init__(self, name, content, agrees=lambda content, results: True):
        self.name, self.content, self.agrees = name, content, agrees

    def files(self, folder):
        """The files that make up the output: a shapefile's sidecars too."""
        if self.name.endswith(".shp"):
            stem = self.name[: -len(".shp")]
            return sorted(p for p in folder.iterdir() if p.is_file() and p.name.startswith(f"{stem}."))
        return [folder / self.name] if (folder / self.name).exists() else []

    def state(self, folder):
        """What "the old file, byte-identical" compares: the bytes of its files."""
        return {p.name: p.read_bytes() for p in self.files(folder)}

    def read(self, folder):
        return self.content(folder / self.name)


class AddedLayer(Output):
    """A layer added to an existing GeoPackage: the file is updated in place, so its state is
    its layers' content (the other layers must stay as they are, byte for byte in their rows)."""

    def state(self, folder):
        return geopackage_content(folder / self.name, writable=True)

    def read(self, folder):
        return self.state(folder)


def count_is(key, layer=None):
    """``agrees`` for a GeoPackage whose layer (the only one, or ``layer``) holds results[key] rows."""

    def agrees(content, results):
        counts = [content[layer][0]] if layer else [count for count, _ in content.values()]
        return counts == [results[key]]

    return agrees


class Scenario:
    """A run of ``algorithm`` with ``old`` parameters (in-process, writing the old files) and
    ``new`` parameters (through qgis_process, hit by the faults), both functions of the output
    folder and the inputs."""

    def __init__(self, name, algorithm, old, new, outputs):
        self.name, self.algorithm, self.old, self.new, self.outputs = name, algorithm, old, new, outputs

    def __repr__(self):
        return self.name


def ogr_layer(path, table):
    return f"ogr:dbname='{path}' table=\"{table}\" (geom)"


SCENARIOS = [
    Scenario(
        "simplifydem",
        "demsimplifier:simplifydem",
        lambda out, inputs: [
            dict(
                INPUT=inputs["dem"],
                BAND=1,
                TOLERANCE=20,
                OUTPUT=out / "tin.gpkg",
                OUTPUT_VERTICES=out / "vertices.gpkg",
                OUTPUT_MESH=out / "tin.2dm",
            )
        ],
        lambda out, inputs: dict(
            INPUT=inputs["dem"],
            BAND=1,
            TOLERANCE=0.5,
            OUTPUT=out / "tin.gpkg",
            OUTPUT_VERTICES=out / "vertices.gpkg",
            OUTPUT_MESH=out / "tin.2dm",
        ),
        [
            Output("tin.gpkg", geopackage_content, count_is("TRIANGLE_COUNT")),
            Output("vertices.gpkg", geopackage_content, count_is("VERTEX_COUNT")),
            Output(
                "tin.2dm",
                mesh_content,
                lambda content, results: content == (results["VERTEX_COUNT"], results["TRIANGLE_COUNT"]),
            ),
        ],
    ),
    Scenario(
        "simplifydem tiled, a layer added and a shapefile",
        "demsimplifier:simplifydem",
        lambda out, inputs: [
            dict(INPUT=inputs["dem"], BAND=1, TOLERANCE=20, OUTPUT=out / "multi.gpkg"),
            dict(
                INPUT=inputs["dem"],
                BAND=1,
                TOLERANCE=10,
                OUTPUT=ogr_layer(out / "multi.gpkg", "second"),
                OUTPUT_VERTICES=out / "vertices.shp",
                OUTPUT_MESH=out / "tiled.2dm",
            ),
        ],
        lambda out, inputs: dict(
            INPUT=inputs["dem"],
            BAND=1,
            TOLERANCE=1,
            TILE_SIZE=64,
            WORKERS=2,
            OUTPUT=ogr_layer(out / "multi.gpkg", "second"),
            OUTPUT_VERTICES=out / "vertices.shp",
            OUTPUT_MESH=out / "tiled.2dm",
        ),
        [
            AddedLayer("multi.gpkg", None, count_is("TRIANGLE_COUNT", "second")),
            Output("vertices.shp", shapefile_content, lambda content, results: content[0] == results["VERTEX_COUNT"]),
            Output(
                "tiled.2dm",
                mesh_content,
                lambda content, results: content == (results["VERTEX_COUNT"], results["TRIANGLE_COUNT"]),
            ),
        ],
    ),
    Scenario(
        "tinerror",
        "demsimplifier:tinerror",
        lambda out, inputs: [
            dict(
                DEM=inputs["dem"],
                BAND=1,
                TIN=inputs["coarse tin"],
                OUTPUT_ERROR=out / "error.tif",
                OUTPUT_HTML=out / "report.html",
            )
        ],
        lambda out, inputs: dict(
            DEM=inputs["dem"],
            BAND=1,
            TIN=inputs["fine tin"],
            TOLERANCE=1,
            OUTPUT_ERROR=out / "error.tif",
            OUTPUT_HTML=out / "report.html",
        ),
        [Output("error.tif", geotiff_content), Output("report.html", html_content)],
    ),
    Scenario(
        "removeextrema",
        "demsimplifier:removeextrema",
        lambda out, inputs: [dict(INPUT=inputs["dem"], BAND=1, UNCERTAINTY=5, OUTPUT=out / "realistic.tif")],
        lambda out, inputs: dict(INPUT=inputs["dem"], BAND=1, UNCERTAINTY=0.5, MODE=2, OUTPUT=out / "realistic.tif"),
        [Output("realistic.tif", geotiff_content)],
    ),
    Scenario(
        "bichromaticpartition",
        "demsimplifier:bichromaticpartition",
        lambda out, inputs: [
            dict(
                INPUT=inputs["old points"],
                BLUE_EXPRESSION="\"colour\" = 'blue'",
                OUTPUT=out / "partition.shp",
                OUTPUT_TREE=out / "tree.json",
            )
        ],
        lambda out, inputs: dict(
            INPUT=inputs["new points"],
            BLUE_EXPRESSION="\"colour\" = 'blue'",
            OUTPUT=out / "partition.shp",
            OUTPUT_TREE=out / "tree.json",
        ),
        [
            Output(
                "partition.shp", shapefile_content, lambda content, results: content[0] == results["TRIANGLE_COUNT"]
            ),
            Output("tree.json", json_content),
        ],
    ),
]


def injection_counts():
    """Injections per scenario: DEM_SIMPLIFIER_FAULTS spread evenly, by default each fault once."""
    total = int(os.environ.get("DEM_SIMPLIFIER_FAULTS", str(len(SCENARIOS) * len(FAULTS))))
    return [total // len(SCENARIOS) + (index < total % len(SCENARIOS)) for index in range(len(SCENARIOS))]


@pytest.fixture
def outputs_folder(tmp_path):
    """The scenario's output folder, and whether it is a tmpfs of its own (see FULL_TMPFS)."""
    folder = tmp_path / "out"
    folder.mkdir()
    mounted = (
        os.geteuid() == 0
        and shutil.which("mount") is not None
        and subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={TMPFS_SIZE}", "tmpfs", str(folder)], capture_output=True
        ).returncode
        == 0
    )
    yield folder, mounted
    if mounted:
        subprocess.run(["umount", str(folder)], check=True)


def resize_tmpfs(folder, size):
    subprocess.run(["mount", "-o", f"remount,size={size}", str(folder)], check=True, capture_output=True)


def used_bytes(folder):
    stats = os.statvfs(folder)
    return (stats.f_blocks - stats.f_bfree) * stats.f_frsize


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, provider):
    """The runs' inputs, in a folder of their own: a copy of the Front Range DEM, a coarse and a
    fine TIN of it, and two sets of 3000 coloured points (partitioned by rectangles, with a tree)."""
    import processing

    folder = tmp_path_factory.mktemp("inputs")
    dem = folder / "dem.tif"
    shutil.copyfile(FRONT_RANGE, dem)
    found = {"dem": dem}
    for name, tolerance in (("coarse tin", 20), ("fine tin", 2)):
        found[name] = folder / f"{name.replace(' ', '_')}.gpkg"
        processing.run(
            "demsimplifier:simplifydem",
            {"INPUT": str(dem), "BAND": 1, "TOLERANCE": tolerance, "OUTPUT": str(found[name])},
        )
    for name, seed in (("old points", 2), ("new points", 1)):
        found[name] = write_coloured(folder / f"{name.replace(' ', '_')}.gpkg", *coloured_points(seed, 3000))
    return found


def leftovers(folder):
    """Hidden files and folders (staging folders, locks) and SQLite journals in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".") or p.name.endswith("-journal"))


def new_hidden(folder, before):
    """The lock files and staging folders of a run that ``before`` did not list."""
    return [name for name in leftovers(folder) if name.startswith(".") and name not in before]


class Fault:
    """A fault to inject: ``kind`` one of FAULTS or FULL_TMPFS; ``seconds`` after the start of the
    run (or after its first lock file or staging folder appears, when ``in_writes``), or a file
    size ``limit`` (the bytes left free on the tmpfs)."""

    def __init__(self, kind, seconds=None, in_writes=False, limit=None):
        self.kind, self.seconds, self.in_writes, self.limit = kind, seconds, in_writes, limit

    def __repr__(self):
        if self.limit is not None:
            return f"{self.kind} with {self.limit} bytes {'free' if self.kind == FULL_TMPFS else 'a file'}"
        return f"{self.kind} {self.seconds:.3f} s after {'the first lock' if self.in_writes else 'the start'}"

    @classmethod
    def draw(cls, kind, rng, measured, largest, on_tmpfs):
        """A fault of ``kind`` at a moment of a run timed as ``measured``, or a file size limit
        (or free space, ``on_tmpfs``) about as large as ``largest``, the size of the largest output."""
        if kind == "full disk":
            if on_tmpfs and rng.random() < 0.5:
                kind = FULL_TMPFS
            return cls(kind, limit=int(np.exp(rng.uniform(np.log(SMALLEST_LIMIT), np.log(LARGEST_LIMIT * largest)))))
        if measured.locked_at is None:  # the writes took less than a poll: any moment, up to past the end
            return cls(kind, rng.uniform(0.0, WRITES_SPAN * measured.seconds))
        if rng.random() < ANYWHERE:
            return cls(kind, rng.uniform(0.0, measured.seconds))
        return cls(kind, rng.uniform(0.0, WRITES_SPAN * (measured.seconds - measured.locked_at)), in_writes=True)


class Run:
    """A qgis_process run in a session of its own, with a fault injected: its exit code, output,
    the moment its first lock file or staging folder appeared (None if none was seen), its
    duration, and its processes still running ``END_SECONDS`` after it ended (then killed)."""

    def __init__(self, qgis_process, algorithm, parameters, folder, fault=None):
        limit = fault.limit if fault is not None and fault.kind == "full disk" else None

        def own_session():
            os.setsid()
            if limit is not None:
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

        before = leftovers(folder)
        with launched(own_session):
            process = qgis_process(algorithm, *(f"{key}={value}" for key, value in parameters.items()))
        started = time.monotonic()
        streams = []
        reader = threading.Thread(target=lambda: streams.extend(process.communicate()), daemon=True)
        reader.start()
        self.locked_at = None
        signalled = fault is None or fault.kind not in ("kill -9", "SIGTERM")
        while reader.is_alive():
            now = time.monotonic() - started
            if self.locked_at is None and new_hidden(folder, before):
                self.locked_at = now
            if not signalled:
                since = self.locked_at if fault.in_writes else 0.0
                if since is not None and now - since >= fault.seconds:
                    process.send_signal(signal.SIGKILL if fault.kind == "kill -9" else signal.SIGTERM)
                    signalled = True
            reader.join(0.005)
        self.seconds = time.monotonic() - started
        self.returncode = process.returncode
        self.stdout, self.stderr = streams
        self.survivors = still_running(session_members(process.pid), END_SECONDS)
        kill(self.survivors)

    @property
    def results(self):
        return json.loads(self.stdout)["results"]

    def says(self, pattern):
        return re.search(pattern, self.stdout + self.stderr) is not None


def put_back(outputs, old, pristine, folder):
    """The old files back at the destinations that do not hold them; what a killed run left
    beside them, or inside a GeoPackage it was adding a layer to, stays."""
    for output in outputs:
        if output.state(folder) == old[output.name]:
            continue
        for path in output.files(folder):
            path.unlink()
        for path in output.files(pristine):
            shutil.copy2(path, folder / path.name)


def check_outcome(scenario, fault, run, folder, old, new, reported, before, added_layers):
    """The checks after a fault (``old`` states, ``new`` contents and ``reported`` results of the
    run without a fault, ``before`` leftovers, the GeoPackages ``added_layers`` adds layers to);
    returns, per output, "kept" or "replaced"."""
    assert run.survivors == [], f"{fault}: processes of the run survived"
    assert not run.says("Traceback"), run.stderr[-3000:]
    killed = run.returncode == -signal.SIGKILL
    if fault.kind == "kill -9":
        assert run.returncode in (0, -signal.SIGKILL), run.stderr[-3000:]
    elif fault.kind == "SIGTERM":
        assert run.returncode in (0, -signal.SIGTERM) or (run.returncode == 1 and run.says("Cancelled")), run.stderr[
            -3000:
        ]
    else:
        assert run.returncode == 0 or (run.returncode == 1 and run.says("full|space left")), run.stderr[-3000:]
    outcome = {}
    for output in scenario.outputs:
        if output.state(folder) == old[output.name]:
            outcome[output.name] = "kept"
        else:
            assert output.read(folder) == new[output.name], (
                f"{fault}: {output.name} is neither the old file nor a complete new one"
            )
            outcome[output.name] = "replaced"
    if run.returncode == 0:
        assert set(outcome.values()) == {"replaced"}, f"{fault}: the run succeeded, yet {outcome}"
        assert run.results == reported
    elif run.returncode == 1:
        assert set(outcome.values()) == {"kept"}, f"{fault}: the run failed, yet {outcome}"
    left = leftovers(folder)
    if killed:
        # Its staging folders and locks, and the journal of a transaction it left in a GeoPackage it was adding to.
        destinations = {output.name for output in scenario.outputs}
        journals = {f"{output.name}-journal" for output in scenario.outputs if isinstance(output, AddedLayer)}
        stray = [
            name
            for name in left
            if name not in before
            and name not in journals
            and not ((match := KILLED_RUN_LEFTOVER.fullmatch(name)) and match["destination"] in destinations)
        ]
        assert stray == [], f"{fault}: the killed run left {stray} outside its staging folders"
    else:
        assert set(left) <= set(before), f"{fault}: the run left {sorted(set(left) - set(before))}"
    for path in added_layers:
        assert staged_layers(path) == [], f"{fault}: the run left a staged layer in {path.name}"
    return outcome


@pytest.mark.parametrize("index", range(len(SCENARIOS)), ids=[scenario.name for scenario in SCENARIOS])
def test_a_fault_leaves_the_old_file_or_a_complete_new_one(
    run, qgis_process, inputs, tmp_path, outputs_folder, index, capsys
):
    scenario = SCENARIOS[index]
    rng = np.random.default_rng([SEED, index])
    (folder, on_tmpfs), pristine = outputs_folder, tmp_path / "old"
    for parameters in scenario.old(folder, inputs):
        run(scenario.algorithm, {key: str(value) for key, value in parameters.items()})
    old = {output.name: output.state(folder) for output in scenario.outputs}
    shutil.copytree(folder, pristine)
    new_parameters = scenario.new(folder, inputs)

    measured = Run(qgis_process, scenario.algorithm, new_parameters, folder)
    assert measured.returncode == 0 and measured.survivors == [], measured.stderr[-3000:]
    new = {output.name: output.read(folder) for output in scenario.outputs}
    for output in scenario.outputs:
        assert new[output.name] != output.read(pristine), f"{output.name}: the old and new files are alike"
        assert output.agrees(new[output.name], measured.results), f"{output.name} is not what the run reported"
    assert leftovers(folder) == []
    largest = max(path.stat().st_size for output in scenario.outputs for path in output.files(folder))

    added_layers = [folder / output.name for output in scenario.outputs if isinstance(output, AddedLayer)]
    tally = Counter()
    for number in range(injection_counts()[index]):
        fault = Fault.draw(FAULTS[(index + number) % len(FAULTS)], rng, measured, largest, on_tmpfs)
        put_back(scenario.outputs, old, pristine, folder)
        before = leftovers(folder)
        if fault.kind == FULL_TMPFS:
            resize_tmpfs(folder, used_bytes(folder) + fault.limit)
        injected = Run(qgis_process, scenario.algorithm, new_parameters, folder, fault)
        if fault.kind == FULL_TMPFS:
            resize_tmpfs(folder, TMPFS_SIZE)
        outcome = check_outcome(scenario, fault, injected, folder, old, new, measured.results, before, added_layers)
        tally[fault.kind, injected.returncode, tuple(sorted(set(outcome.values())))] += 1
        with capsys.disabled():
            print(f"\n{scenario.name}: {fault}: exit {injected.returncode}, {outcome}", end="")

    if leftovers(folder):
        # The next run writing the same files removes what a killed run left.
        final = Run(qgis_process, scenario.algorithm, new_parameters, folder)
        assert final.returncode == 0, final.stderr[-3000:]
        assert {output.name: output.read(folder) for output in scenario.outputs} == new
    assert leftovers(folder) == []
    with capsys.disabled():
        print(f"\n{scenario.name}: {dict(tally)}", end="")


@pytest.mark.parametrize("moment", ["Simplifying", "Writing"])
def test_sigterm_cancels_a_run_that_is_not_tiled_and_the_handler_is_restored(run, inputs, tmp_path, moment):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    class TerminatedAt(QgsProcessingFeedback):
        """Sends this process SIGTERM when the run's step ``moment`` begins."""

        def setProgressText(self, text):
            super().setProgressText(text)
            if text.startswith(moment):
                os.kill(os.getpid(), signal.SIGTERM)

    path = tmp_path / "tin.gpkg"
    shutil.copyfile(inputs["coarse tin"], path)
    old = path.read_bytes()
    noted = []

    def noting(number, frame):  # the handler the run must restore, and which must not see its signal
        noted.append(number)

    previous = signal.signal(signal.SIGTERM, noting)
    try:
        with pytest.raises(QgsProcessingException, match="Cancelled: no output was written"):
            run(
                "demsimplifier:simplifydem",
                {
                    "INPUT": str(inputs["dem"]),
                    "BAND": 1,
                    "TOLERANCE": 2.0,
                    "OUTPUT": str(path),
                    "OUTPUT_MESH": str(tmp_path / "tin.2dm"),
                },
                feedback=TerminatedAt(),
            )
        handler = signal.getsignal(signal.SIGTERM)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert handler is noting and noted == []
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tin.gpkg"]


KILLED_WHILE_PUBLISHING = """
import os, signal, sys
sys.path[:0] = {path!r}
from osgeo import ogr
from dem_simplifier.core.outputs import OutputSet, companions


def write_points(path, count):
    dataset = ogr.GetDriverByName("ESRI Shapefile").CreateDataSource(path)
    layer = dataset.CreateLayer("points", None, ogr.wkbPoint)
    layer.CreateField(ogr.FieldDefn("n", ogr.OFTInteger))
    for n in range(count):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POINT ({{n}} {{n}})"))
        feature.SetField("n", n)
        layer.CreateFeature(feature)


destination = {destination!r}
write_points(destination, 3)
open(destination[:-4] + ".qix", "w").write("the old shapefile's index")


def replace_but_die_before_the_shp(source, target, replace=os.replace):
    if target.endswith(".shp"):
        os.kill(os.getpid(), signal.SIGKILL)
    replace(source, target)


with OutputSet() as outputs:
    write_points(outputs.stage(destination, companions=companions(destination)), 5)
    os.replace = replace_but_die_before_the_shp
"""


def test_a_run_killed_while_moving_a_shapefile_into_place_has_the_move_finished_by_the_next(tmp_path):
    from dem_simplifier.core.outputs import OutputSet

    destination = tmp_path / "points.shp"
    script = tmp_path / "killed.py"
    script.write_text(KILLED_WHILE_PUBLISHING.format(path=sys.path, destination=str(destination)))
    killed = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    with pytest.raises(AssertionError, match="does not index"):  # the new sidecars beside the old .shp
        shapefile_content(destination)
    with OutputSet() as next_run:
        next_run.lock(destination)
    assert shapefile_content(destination)[0] == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["killed.py", "points.dbf", "points.shp", "points.shx"]
