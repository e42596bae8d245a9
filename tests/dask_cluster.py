"""A real Dask cluster on this machine: a ``dask scheduler`` and ``dask worker`` processes on
127.0.0.1 at ports of the system's choosing, run by the Python of a venv with the library's wheel
installed (not the checkout), for the tests of tiled runs on Dask: :func:`wheel_cluster`.

Every process is started in a session of its own, so that killing a worker kills its nanny and the
process the nanny started together, as when a machine is lost.  The processes live at most as long
as the ``with`` block, which kills every session and checks that none of their processes is left;
should the test process itself be killed, the scheduler ends once idle (``--idle-timeout``) and the
workers once it is gone (``--death-timeout``).
"""

import json
import os
import signal
import subprocess
import sysconfig
import time
from contextlib import contextmanager
from pathlib import Path

from installed_wheel import install_wheel
from process_checks import is_running, session_members, still_running

# Seconds to wait for the scheduler's file, for the workers to join, and for a killed process to end.
START_SECONDS = 60
END_SECONDS = 15
# Bounds on the cluster's lifetime should nobody kill it: the scheduler ends after this long
# without work, the workers this long after losing the scheduler.
IDLE_TIMEOUT = "300s"
DEATH_TIMEOUT = "30s"


@contextmanager
def wheel_cluster(wheel, folder, **options):
    """A :class:`DaskCluster` (``options`` are its own) run by a fresh venv in ``folder`` with
    ``wheel`` installed; dask, distributed and numba come from this process's site-packages."""
    installed = install_wheel(wheel, Path(folder) / "venv", site_folders=[sysconfig.get_path("purelib")])
    with DaskCluster(installed, Path(folder) / "cluster", **options) as cluster:
        yield cluster


class DaskCluster:
    """A scheduler and ``n_workers`` single-threaded workers of ``memory_limit`` each, started by
    the venv ``installed`` (an :class:`installed_wheel.InstalledWheel`, as ``python -m dask``) in
    folder ``directory``, where their logs go; ``allowed_failures`` sets how often the scheduler
    retries a task whose worker died (Dask's default, 3, when None).

    Use as a context manager: ``address`` is the scheduler's, ``client`` a ``distributed.Client``
    of this process to watch the cluster with, and :meth:`kill_a_busy_worker` loses a worker.
    """

    def __init__(self, installed, directory, n_workers=2, memory_limit="1GiB", allowed_failures=None):
        self.installed, self.directory = installed, Path(directory)
        self.n_workers, self.memory_limit = n_workers, memory_limit
        # numba would compile its loops anew in each fresh venv (half a minute a worker on a busy
        # machine); the numpy loops give the same results.
        settings = {"DEM_SIMPLIFIER_COMPILED": "0"}
        if allowed_failures is not None:
            settings["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = str(allowed_failures)
        self.environment = installed.environment(**settings)
        self.killed = []
        self.scheduler_file = self.directory / "scheduler.json"
        self.processes = []
        self.address = self.client = None

    def __enter__(self):
        try:
            self._start()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _start(self):
        from distributed import Client

        self.directory.mkdir(parents=True, exist_ok=True)
        self.scheduler_file.unlink(missing_ok=True)  # a previous cluster's address is no longer served
        scheduler = self._launch(
            "scheduler",
            "scheduler",
            "--host=127.0.0.1",
            "--port=0",
            "--no-dashboard",
            f"--scheduler-file={self.scheduler_file}",
            f"--idle-timeout={IDLE_TIMEOUT}",
        )
        deadline = time.monotonic() + START_SECONDS
        while not self._scheduler_address():
            assert scheduler.poll() is None and time.monotonic() < deadline, (
                "the Dask scheduler did not start: " + self.log("scheduler")
            )
            time.sleep(0.1)
        self.address = self._scheduler_address()
        for _ in range(self.n_workers):
            self.start_worker()
        self.client = Client(self.address, timeout=START_SECONDS, set_as_default=False)
        self.wait_for_workers(self.n_workers)

    def _scheduler_address(self):
        try:
            return json.loads(self.scheduler_file.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not written yet, or half written
            return None

    def _launch(self, name, *arguments):
        with open(self.directory / f"{name}.log", "wb") as log:
            process = subprocess.Popen(
                [str(self.installed.python), "-m", "dask", *arguments],
                cwd=self.directory,
                env=self.environment,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.processes.append(process)
        return process

    def log(self, name):
        """The end of process ``name``'s log (``scheduler``, ``worker-0``, …)."""
        return (self.directory / f"{name}.log").read_text(errors="replace")[-3000:]

    def start_worker(self):
        """Start one more worker (a nanny and its worker process); returns its ``Popen``."""
        name = f"worker-{len(self.processes) - 1}"
        return self._launch(
            name,
            "worker",
            f"--scheduler-file={self.scheduler_file}",
            "--host=127.0.0.1",
            "--nworkers=1",
            "--nthreads=1",
            f"--memory-limit={self.memory_limit}",
            "--no-dashboard",
            f"--death-timeout={DEATH_TIMEOUT}",
            f"--local-directory={self.directory / name}",
            f"--name={name}",
        )

    def wait_for_workers(self, count):
        """Wait until exactly ``count`` workers are connected (joined, or lost ones removed)."""
        deadline = time.monotonic() + START_SECONDS
        while len(self.workers()) != count:
            assert time.monotonic() < deadline, (
                f"the cluster has {len(self.workers())} workers, not {count}: "
                + " ".join(self.log(f"worker-{index}") for index in range(len(self.processes) - 1))
            )
            time.sleep(0.1)

    def wait_until_idle(self):
        """Wait until the scheduler holds no task and no worker runs one (a run's tasks, once it
        ended, are either done, dropped or told to stop)."""
        deadline = time.monotonic() + START_SECONDS

        def running(dask_worker):
            return dask_worker.state.executing_count

        while self.client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)) or any(
            self.client.run(running).values()
        ):
            assert time.monotonic() < deadline, "the cluster still runs tasks of an ended run"
            time.sleep(0.1)

    def workers(self):
        """The workers' information by address, as the scheduler has it."""
        return self.client.scheduler_info(n_workers=-1)["workers"]

    def kill_a_busy_worker(self):
        """SIGKILL a worker with a task under way (any worker when none has one), its nanny with it
        (their session); returns its address."""
        pids = self.client.run(os.getpid)
        busy = [address for address, keys in self.client.processing().items() if keys and address in pids]
        address = (busy or sorted(pids))[0]
        session = os.getsid(pids[address])
        os.killpg(session, signal.SIGKILL)
        survivors = still_running(session_members(session), END_SECONDS)
        assert not survivors, f"processes {survivors} of the killed worker are still running"
        self.killed.append(address)
        return address

    def kill_scheduler(self):
        """SIGKILL the scheduler; the workers stay, without it."""
        os.killpg(self.processes[0].pid, signal.SIGKILL)
        self.processes[0].wait(timeout=END_SECONDS)

    def replace_killed_workers(self):
        """Start a worker for each one killed, once the scheduler has seen them go."""
        deadline = time.monotonic() + START_SECONDS
        while set(self.killed) & set(self.workers()):
            assert time.monotonic() < deadline, f"the scheduler still lists the killed workers {self.killed}"
            time.sleep(0.1)
        for _ in self.killed:
            self.start_worker()
        self.killed = []
        self.wait_for_workers(self.n_workers)

    def __exit__(self, *exc_info):
        if self.client is not None:
            self.client.close(timeout=END_SECONDS)
        sessions = [process.pid for process in self.processes]
        for session in sessions:
            try:
                os.killpg(session, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for process in self.processes:
            process.wait(timeout=END_SECONDS)
        left = still_running([pid for session in sessions for pid in session_members(session)], END_SECONDS)
        assert not left, f"cluster processes still running after the kill: {left}"
        assert not any(is_running(process.pid) for process in self.processes)
