"""Where the seam and tile tasks run: in this process, in a local pool of processes, or on a
Dask cluster; the caller's progress and cancel reach the tasks in every case.

Every pool maps one function over a list of tasks and yields ``(index, result)`` as results come
in, in any order (:meth:`SerialWorkers.map`).  A task's exception fails the whole map: the other
tasks are told to stop, and the exception is raised again, its message prefixed with the task's
name (a tile's rows and columns).  The local pool is :class:`concurrent.futures.ProcessPoolExecutor`
with the *spawn* start method (a fresh interpreter per worker, which also works inside QGIS); a
shared event is the workers' cancel flag and a queue carries their progress.  On Dask the tasks
are futures of a ``distributed.Client`` and the cancel flag is a ``distributed.Event``.

A local worker never outlives the process that started it: on Linux the kernel kills it when its
parent ends (``PR_SET_PDEATHSIG``), elsewhere a watchdog thread ends it when the parent's sentinel
closes (:func:`_die_with_parent`); once the workers are gone, multiprocessing's resource tracker
sees its pipe close, removes the run's semaphores and exits too.  Workers ignore SIGINT and
SIGTERM, which the parent turns into a cancel (:func:`terminate_as_cancel`), so that a signal to
the whole process group stops the run as cleanly as one to the parent alone.
"""

import ctypes
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
import uuid
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor, wait
from contextlib import contextmanager, suppress

from ..batching import set_threads, threads
from ..errors import Cancelled, InputError, InternalError, OutputError, check_cancelled
from .source import GDAL_CACHE_BYTES

# Seconds between polls of the caller's cancel and of the workers' progress.
POLL_SECONDS = 0.2
# Seconds between a task's progress reports, and between its checks of a Dask cancel event.
REPORT_SECONDS = 0.5
# Seconds to wait for a Dask scheduler.
CONNECT_SECONDS = 10
# prctl(2)'s option that sends the calling process a signal when its parent ends.
PR_SET_PDEATHSIG = 1


def named(error, name):
    """``error`` of a task as the library's error of its kind, its message starting with ``name``:
    an :class:`~..errors.OutputError` stays one, any other ``ValueError`` is an
    :class:`~..errors.InputError` and any other failure an :class:`~..errors.InternalError`."""
    if isinstance(error, Cancelled):
        return error
    if isinstance(error, OutputError):
        kind = OutputError
    elif isinstance(error, ValueError):
        kind = InputError
    else:
        kind = InternalError
    return kind(f"{name}: {error}")


class SerialWorkers:
    """Tasks run one after the other in this process."""

    count = 1

    def map(self, function, tasks, names, is_cancelled=None, progress=None):
        """Yield ``(index, function(task))`` for every task; ``progress(index, percent)`` gets the
        tasks' own progress."""
        for index, task in enumerate(tasks):
            check_cancelled(is_cancelled)
            report = None if progress is None else (lambda percent, index=index: progress(index, percent))
            try:
                result = function(task, is_cancelled=is_cancelled, progress=report)
            except Exception as error:
                raise named(error, names[index]) from error
            yield index, result

    def close(self):
        pass


class ProcessWorkers:
    """Tasks run on ``count`` local worker processes, started with *spawn*."""

    def __init__(self, count):
        self.count = count
        context = multiprocessing.get_context("spawn")
        executable = python_executable()
        if executable != sys.executable:
            context.set_executable(executable)
        self._cancel = context.Event()
        self._progress = context.Queue()
        self._pool = ProcessPoolExecutor(
            count,
            mp_context=context,
            initializer=_start_worker,
            # The workers share the cores: a worker's scans and fits run on its share of them.
            initargs=(self._cancel, self._progress, max(threads() // count, 1)),
        )

    def map(self, function, tasks, names, is_cancelled=None, progress=None):
        self._cancel.clear()
        futures = {self._pool.submit(_call, function, task, index): index for index, task in enumerate(tasks)}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
                self._drain(progress)
                check_cancelled(is_cancelled)
                # Popped, so that a result yielded is not kept alive here until the map ends.
                while done:
                    future = done.pop()
                    index = futures.pop(future)
                    try:
                        result = future.result()
                    except Exception as error:
                        raise named(error, names[index]) from error
                    yield index, result
        except BaseException:
            # Tell the running tasks to stop, drop the queued ones, and wait for the pool to be idle.
            self._cancel.set()
            for future in pending:
                future.cancel()
            wait(pending)
            raise

    def _drain(self, progress):
        while not self._progress.empty():
            try:
                index, percent = self._progress.get_nowait()
            except Exception:  # the queue emptied meanwhile
                return
            if progress is not None:
                progress(index, percent)

    def close(self):
        self._cancel.set()
        self._pool.shutdown(wait=True, cancel_futures=True)
        # Let the semaphores go now, not at exit: a failed run's traceback keeps this object.
        self._progress.close()
        self._pool = self._cancel = self._progress = None


def python_executable():
    """The Python interpreter to start workers with: this one when ``sys.executable`` is it; else
    (QGIS embeds Python, and its ``sys.executable`` may be QGIS itself or whichever ``python3``
    comes first on PATH) the interpreter of this process's installation, under ``sys.exec_prefix``."""
    version = f"{sys.version_info[0]}.{sys.version_info[1]}"
    prefix = os.path.realpath(sys.exec_prefix)
    executable = os.path.realpath(sys.executable) if sys.executable else ""
    if os.path.basename(executable).lower().startswith("python") and executable.startswith(prefix + os.sep):
        return sys.executable
    for candidate in (
        os.path.join(sys.exec_prefix, "bin", f"python{version}"),
        os.path.join(sys.exec_prefix, "bin", "python3"),
        os.path.join(sys.exec_prefix, "python.exe"),
    ):
        if os.path.exists(candidate):
            return candidate
    raise InputError(
        f"no Python interpreter found to start worker processes (this process is {sys.executable}); set WORKERS to 1"
    )


_worker: dict = {}


def _start_worker(cancel, progress, thread_count):
    from osgeo import gdal

    _die_with_parent()
    # The parent turns these into a cancel, which reaches the tasks through the cancel flag.
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, signal.SIG_IGN)
    _worker["cancel"], _worker["progress"] = cancel, progress
    gdal.SetCacheMax(GDAL_CACHE_BYTES)
    set_threads(thread_count)


def _die_with_parent():
    """End this worker process when its parent ends, however it ends (kill -9 included): a
    worker left behind would wait for tasks forever, holding its memory and the run's semaphores.

    On Linux the kernel sends SIGKILL when the parent ends (``PR_SET_PDEATHSIG``; the worker
    ends at once even inside compiled code); elsewhere a daemon thread waits on the sentinel of
    the parent (a pipe only it writes to, or its process handle) and exits when it closes.
    """
    parent = multiprocessing.parent_process()
    if _set_parent_death_signal():
        if os.getppid() != parent.pid:  # the parent ended before the signal was set
            os._exit(1)
        return
    threading.Thread(target=_exit_when_ready, args=(parent.sentinel,), name="parent watchdog", daemon=True).start()


def _set_parent_death_signal():
    """Ask Linux to SIGKILL this process when its parent ends; False where prctl is not there."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return False
    return prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0


def _exit_when_ready(sentinel):
    multiprocessing.connection.wait([sentinel])
    os._exit(1)


@contextmanager
def terminate_as_cancel(cancel=None):
    """Inside the block, SIGTERM asks for a cancel instead of ending the process at once: yields
    a function that says whether it came, for the run to poll, so that the run stops its workers
    and removes its partial outputs as a cancel does; ``cancel``, when given, is called too (a
    QGIS feedback's ``cancel``, which the run polls already).  The previous handler is restored
    when the block ends.  Signal handlers belong to the main thread: elsewhere (a QGIS background
    task) nothing is installed and the function always says False."""
    received = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield received.is_set
        return

    def terminated(number, frame):
        received.set()
        if cancel is not None:
            cancel()

    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        yield received.is_set
    finally:
        # None: the handler was not set from Python; the default is what Python started with.
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


def _call(function, task, index):
    """Run one task in a worker process, with the pool's cancel flag and progress queue."""
    cancel, queue = _worker["cancel"], _worker["progress"]
    last = [0.0]

    def report(percent):
        now = time.monotonic()
        if now - last[0] >= REPORT_SECONDS:
            last[0] = now
            queue.put((index, percent))

    return function(task, is_cancelled=cancel.is_set, progress=report)


class DaskWorkers:
    """Tasks run on a Dask cluster through ``client`` (a ``distributed.Client``).

    The workers open the raster themselves, so its path must be one they can reach (a shared
    folder, ``/vsicurl/…``), and the scheduler and the workers must import this package under its
    name, ``dem_simplifier``: the tasks travel pickled, by reference to its functions and classes
    (the wheel, ``pip install "dem-simplifier[dask]"``, of the same version).  A worker lost
    mid-run has its tasks retried on the others as often as the scheduler allows
    (``distributed.scheduler.allowed-failures``); past that the run fails naming the tile.
    """

    def __init__(self, client):
        """
        Raises
        ------
        InputError
            If the scheduler or a worker cannot import this package.
        """
        self.client = client
        self.count = max(len(client.scheduler_info().get("workers", {})), 1)
        self._check_imports()

    def _check_imports(self):
        """Refuse a cluster where this package cannot be imported, before any task is sent: the
        tasks would fail one by one, each with Dask's own account of the missing module."""
        lacking = []
        try:
            self.client.run_on_scheduler(_imported)
        except ImportError as error:  # the scheduler could not unpickle the call
            lacking.append(f"the scheduler ({error})")
        answers = self.client.run(_imported, on_error="return")
        lacking += [f"worker {address} ({answer})" for address, answer in answers.items() if answer is not True]
        if lacking:
            raise InputError(
                f"the Dask cluster cannot import dem_simplifier on {', '.join(lacking)}: install the library on "
                'the scheduler and every worker (`pip install "dem-simplifier[dask]"` from the wheel that `make '
                "wheel` builds, of this version), restart them, and run again"
            )

    @classmethod
    def connect(cls, address):
        """Workers of the scheduler at ``address``.

        Raises
        ------
        InputError
            If dask.distributed is not installed, the scheduler cannot be reached, or it or a
            worker cannot import this package.
        """
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "a Dask scheduler needs dask.distributed: install it with `python3 -m pip install "
                '"dask[distributed]"` in QGIS\'s Python, or leave the Dask scheduler empty to use local processes'
            ) from None
        try:
            client = Client(address, timeout=CONNECT_SECONDS, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as error:
            raise InputError(
                f"cannot reach the Dask scheduler at {address!r} ({error}); start it (e.g. `dask scheduler`) "
                "and check the address, or leave the Dask scheduler empty to use local processes"
            ) from None
        try:
            workers = cls(client)
        except BaseException:
            client.close()
            raise
        workers._owned = True
        return workers

    def map(self, function, tasks, names, is_cancelled=None, progress=None):
        from distributed import Event
        from distributed import wait as dask_wait

        run = uuid.uuid4().hex
        event = f"dem-simplifier-cancel-{run}"
        futures = [
            self.client.submit(_dask_call, function, task, event, key=f"dem-simplifier-{run}-{index}", pure=False)
            for index, task in enumerate(tasks)
        ]
        index_of = {future.key: index for index, future in enumerate(futures)}
        pending = set(futures)
        try:
            while pending:
                try:
                    # wait() takes the current client: this one, not whichever this process made last.
                    with self.client.as_current():
                        done, pending = dask_wait(list(pending), timeout=POLL_SECONDS, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                except CancelledError as error:
                    raise self._failure(error) from error
                pending = set(pending)
                check_cancelled(is_cancelled)
                for future in done:
                    index = index_of[future.key]
                    try:
                        result = future.result()
                    except Exception as error:
                        raise named(self._failure(error), names[index]) from error
                    future.release()
                    yield index, result
        except BaseException:
            # Tell the running tasks to stop and drop the queued ones, unless the scheduler is gone
            # (the client would wait for it to come back, only to fail).
            if self.client.status == "running":
                with suppress(OSError):
                    Event(event, client=self.client).set()
                    self.client.cancel(list(pending))
            raise

    def _failure(self, error):
        """``error`` of the cluster as an :class:`~..errors.InputError` when the cluster failed,
        not the task: the workers that ran it died more often than the scheduler retries
        (``distributed.KilledWorker``), or the scheduler dropped the run's tasks (it was lost or
        restarted); any other error as it is."""
        from distributed import KilledWorker

        if isinstance(error, KilledWorker):
            last = getattr(error.last_worker, "address", error.last_worker)
            tries = error.allowed_failures + 1
            return InputError(
                f"the Dask worker running it died ({tries} of {tries} tries, the last on {last}): see that "
                "worker's log (killed? out of memory?), give the workers more memory or set a lower memory limit "
                "for smaller tiles, and run again"
            )
        if isinstance(error, CancelledError):
            groups = getattr(error, "error_groups", None)
            reason = groups[0].reason if groups else getattr(error, "reason", "unknown")
            return InputError(
                f"the Dask scheduler at {self.client.scheduler.address} dropped the run's tasks ({reason}): "
                "check that it is running and reachable and was not restarted, then run again"
            )
        return error

    def close(self):
        if getattr(self, "_owned", False):
            self.client.close()


def _imported():
    """True, where this module could be imported to run it (a Dask scheduler's or worker's Python)."""
    return True


_dask_threads_lock = threading.Lock()
_dask_threads_shared = False


def _share_worker_threads():
    """Give each of the tasks a Dask worker runs at once its share of the threads (the parts of
    every task would otherwise take every core), once per worker process, before its first task's
    work starts."""
    from distributed import get_worker

    global _dask_threads_shared
    with _dask_threads_lock:
        if not _dask_threads_shared:
            set_threads(max(threads() // get_worker().state.nthreads, 1))
            _dask_threads_shared = True


def _dask_call(function, task, event):
    """Run one task on a Dask worker, with the run's cancel event checked now and then."""
    from distributed import Event
    from osgeo import gdal

    if gdal.GetCacheMax() > GDAL_CACHE_BYTES:
        gdal.SetCacheMax(GDAL_CACHE_BYTES)
    _share_worker_threads()
    flag = Event(event)
    last, state = [0.0], [False]

    def is_cancelled():
        now = time.monotonic()
        if not state[0] and now - last[0] >= REPORT_SECONDS:
            last[0] = now
            state[0] = flag.is_set()
        return state[0]

    return function(task, is_cancelled=is_cancelled)
