"""A tiled simplifydem run through qgis_process, killed while its workers run: kill -9 leaves no
worker, no resource tracker and no semaphore behind; SIGTERM is a cancel (exit 1, nothing
written, nothing left running)."""

import os
import signal
import threading
import time

import pytest
from process_checks import children, command_line, kill, still_running
from terrain import fractal_terrain

ALGORITHM = "demsimplifier:simplifydem"
GEOTRANSFORM = (300000.0, 5.0, 0.0, 5000000.0, 0.0, -5.0)
WORKERS = 2
# Seconds to wait for the workers to start, and for the run's processes to end once signalled.
START_SECONDS = 120
END_SECONDS = 10


@pytest.fixture
def dem(make_geotiff):
    """A DEM whose tiled run below takes about 10 s on two workers, far longer than it takes to
    start them."""
    return make_geotiff("dem.tif", fractal_terrain(1025, seed=2), GEOTRANSFORM)


def semaphores(pid):
    """Named POSIX semaphores that process ``pid`` has mapped."""
    with open(f"/proc/{pid}/maps") as maps:
        return {line.split()[-1] for line in maps if "/dev/shm/sem." in line}


def signal_once_workers_run(number, seen):
    """Find the qgis_process child of this process, wait until its workers and resource tracker
    run, note them and its semaphores in ``seen``, send it signal ``number``, and note in
    ``seen["survivors"]`` those of its processes still running ``END_SECONDS`` later (then end
    them, so that the run's pipes close: the workers first, which lets the tracker remove the
    semaphores and exit)."""
    deadline = time.monotonic() + START_SECONDS
    try:
        while time.monotonic() < deadline:
            runs = [pid for pid in children(os.getpid()) if "qgis_process" in command_line(pid)]
            if runs:
                parent = seen["parent"] = runs[0]
                started = children(parent)
                workers = [pid for pid in started if "spawn_main" in command_line(pid)]
                trackers = [pid for pid in started if "resource_tracker" in command_line(pid)]
                if len(workers) == WORKERS and trackers and semaphores(parent):
                    break
            time.sleep(0.05)
        else:
            raise AssertionError(f"the run's {WORKERS} workers did not start within {START_SECONDS} s")
        seen["workers"], seen["trackers"], seen["semaphores"] = workers, trackers, semaphores(parent)
        os.kill(parent, number)
        seen["survivors"] = still_running(workers + trackers, END_SECONDS)
    except Exception as error:  # reported by the test, not lost in this thread
        seen["error"] = error
        kill([seen["parent"]] if "parent" in seen else [])
    kill(seen.get("workers", []))
    kill(still_running(seen.get("trackers", []), END_SECONDS))


def run_signalled(qgis_process, dem, output, number):
    """Run the tiled simplifydem on ``dem`` and send it ``number`` once its workers run; returns
    the completed process and what :func:`signal_once_workers_run` saw."""
    seen = {}
    watcher = threading.Thread(target=signal_once_workers_run, args=(number, seen), daemon=True)
    watcher.start()
    completed = qgis_process(
        ALGORITHM,
        f"INPUT={dem}",
        "BAND=1",
        "TOLERANCE=0.5",
        "TILE_SIZE=200",
        f"WORKERS={WORKERS}",
        f"OUTPUT={output / 'tin.gpkg'}",
        f"OUTPUT_MESH={output / 'tin.2dm'}",
    )
    watcher.join()
    if "error" in seen:
        raise seen["error"]
    return completed, seen


def test_kill_9_of_qgis_process_ends_its_workers_and_resource_tracker(qgis_process, tmp_path, dem):
    output = tmp_path / "out"
    output.mkdir()
    completed, seen = run_signalled(qgis_process, dem, output, signal.SIGKILL)
    assert completed.returncode == -signal.SIGKILL, "the run ended before it was killed"
    assert seen["survivors"] == []
    # The tracker removed the semaphores the killed run left.
    assert seen["semaphores"] and not any(os.path.exists(path) for path in seen["semaphores"])


def test_sigterm_cancels_the_tiled_run_and_leaves_nothing(qgis_process, tmp_path, dem):
    output = tmp_path / "out"
    output.mkdir()
    completed, seen = run_signalled(qgis_process, dem, output, signal.SIGTERM)
    assert completed.returncode == 1, completed.stderr[-2000:]
    assert "Cancelled: no output was written" in completed.stdout + completed.stderr
    assert seen["survivors"] == []
    assert not any(os.path.exists(path) for path in seen["semaphores"])
    assert "leaked semaphore" not in completed.stderr
    assert list(output.iterdir()) == []
