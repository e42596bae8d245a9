"""The local pool's processes and signals: SIGTERM during a run is a cancel, and a worker ends
with its parent even where the kernel cannot be asked to (the watchdog)."""

import os
import signal
import subprocess
import sys
import threading
import weakref

import numpy as np
import pytest
from process_checks import kill, still_running
from terrain import fractal_terrain

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.tiles import simplify_raster, workers
from dem_simplifier.core.tiles.workers import DaskWorkers, ProcessWorkers, terminate_as_cancel

GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)


@pytest.fixture
def sigterm_noted():
    """A SIGTERM handler of the test's own, which notes the signals it gets; restored after."""
    noted = []
    previous = signal.signal(signal.SIGTERM, lambda number, frame: noted.append(number))
    yield noted
    signal.signal(signal.SIGTERM, previous)


def test_sigterm_during_a_tiled_run_cancels_it_and_restores_the_handler(tmp_path, sigterm_noted):
    path = tmp_path / "dem.tif"
    write_geotiff(path, fractal_terrain(129, seed=1), GEOTRANSFORM)
    outputs = tmp_path / "out"
    outputs.mkdir()
    handler = signal.getsignal(signal.SIGTERM)
    sent = []

    def terminate_once():
        if not sent:
            sent.append(os.getpid())
            os.kill(os.getpid(), signal.SIGTERM)
        return False

    with pytest.raises(Cancelled):
        simplify_raster(
            path,
            1.0,
            tile_size=33,
            workers=2,
            output=outputs / "tin.gpkg",
            mesh_output=outputs / "tin.2dm",
            is_cancelled=terminate_once,
        )
    assert sent and sigterm_noted == []  # the run took the signal, not the handler it replaced
    assert signal.getsignal(signal.SIGTERM) is handler
    assert list(outputs.iterdir()) == []


def test_sigterm_is_left_alone_outside_the_main_thread(sigterm_noted):
    handler = signal.getsignal(signal.SIGTERM)
    seen = []

    def in_a_thread():
        with terminate_as_cancel() as terminated:
            seen.append((terminated(), signal.getsignal(signal.SIGTERM)))

    thread = threading.Thread(target=in_a_thread)
    thread.start()
    thread.join()
    assert seen == [(False, handler)]


ORPHAN_SCRIPT = """
import multiprocessing, os, sys, time
sys.path[:0] = {path!r}


def orphan(ready):
    from dem_simplifier.core.tiles import workers

    workers._set_parent_death_signal = lambda: False  # as on a system without prctl
    workers._die_with_parent()
    with open(ready + ".tmp", "w") as pid:
        pid.write(str(os.getpid()))
    os.replace(ready + ".tmp", ready)
    time.sleep(60)


if __name__ == "__main__":
    multiprocessing.get_context("spawn").Process(target=orphan, args=(sys.argv[1],)).start()
    deadline = time.monotonic() + 60
    while not os.path.exists(sys.argv[1]) and time.monotonic() < deadline:
        time.sleep(0.05)
    os._exit(0)  # once the worker watches, without multiprocessing's wait for its children
"""


def test_a_worker_without_the_parent_death_signal_ends_with_its_parent(tmp_path):
    script, ready = tmp_path / "parent.py", tmp_path / "ready"
    script.write_text(ORPHAN_SCRIPT.format(path=sys.path))
    errors = tmp_path / "stderr"
    with errors.open("w") as stderr:  # a file, which the worker inherits: a pipe would wait for it
        subprocess.run([sys.executable, str(script), str(ready)], stderr=stderr, check=True, timeout=120)
    assert ready.exists(), f"the worker did not start: {errors.read_text()}"
    survivors = still_running([int(ready.read_text())], 20)
    kill(survivors)
    assert survivors == []


def ones(count, is_cancelled=None, progress=None):
    return np.ones(count)


def test_the_local_pool_keeps_no_result_it_has_yielded():
    # The parent of a run of many tiles would otherwise hold every tile's TIN until the last one.
    pool = ProcessWorkers(2)
    try:
        yielded = []
        for _, result in pool.map(ones, [1000] * 12, [str(k) for k in range(12)]):
            yielded.append(weakref.ref(result))
            del result
            assert [ref() for ref in yielded[:-1]] == [None] * (len(yielded) - 1)
    finally:
        pool.close()


def worker_threads(task, is_cancelled=None, progress=None):
    from dem_simplifier.core import batching

    return batching.threads()


@pytest.mark.parametrize("count", [1, 2])
def test_the_workers_share_the_threads(monkeypatch, count):
    # Each worker's scans and fits run on its share of the cores, so that the workers do not
    # start more threads than there are cores.
    monkeypatch.setattr("dem_simplifier.core.batching.THREADS", 4)
    pool = ProcessWorkers(count)
    try:
        assert (
            sorted(result for _, result in pool.map(worker_threads, [0] * 4, ["a", "b", "c", "d"])) == [4 // count] * 4
        )
    finally:
        pool.close()


def test_the_tasks_a_dask_worker_runs_at_once_share_its_threads(monkeypatch):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    monkeypatch.setattr("dem_simplifier.core.batching.THREADS", 4)
    monkeypatch.setattr(workers, "_dask_threads_shared", False)
    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        shares = [result for _, result in DaskWorkers(client).map(worker_threads, [0] * 4, ["a", "b", "c", "d"])]
    assert shares == [2] * 4
