"""Processes seen through /proc (Linux): a process's children, command line and state, for the
tests that kill runs and look for what survived them; :func:`launched`, to start a run without
waiting for it; and :func:`plugin_environment`, a headless qgis_process with the plugin enabled."""

import os
import shutil
import signal
import subprocess
import time
from contextlib import contextmanager

QGIS_PROCESS = shutil.which("qgis_process.bin") or shutil.which("qgis_process")


def children(pid):
    """Pids of the children of process ``pid`` (of any of its threads)."""
    found = []
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{task}/children") as listed:
                found += [int(child) for child in listed.read().split()]
        except OSError:  # the thread ended meanwhile
            pass
    return found


def command_line(pid):
    """The command line of ``pid``, arguments joined by spaces; empty once it has ended."""
    try:
        with open(f"/proc/{pid}/cmdline") as cmdline:
            return cmdline.read().replace("\0", " ")
    except OSError:
        return ""


def session_members(session):
    """Pids of the processes of session ``session`` (a run started with ``setsid``): what it
    started stays in it, reparented or not, unless it made a session of its own."""
    members = []
    for entry in os.listdir("/proc"):
        try:
            with open(f"/proc/{entry}/stat") as stat:
                if int(stat.read().rsplit(")", 1)[1].split()[3]) == session:
                    members.append(int(entry))
        except (OSError, ValueError):  # not a process, or one that ended meanwhile
            pass
    return members


def is_running(pid):
    """True while ``pid`` exists and is not a zombie (which PID 1 of a container may not reap)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def still_running(pids, seconds):
    """Those of ``pids`` still running once all have ended or ``seconds`` have passed."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(map(is_running, pids)):
        time.sleep(0.05)
    return [pid for pid in pids if is_running(pid)]


def kill(pids):
    """SIGKILL each of ``pids`` that still exists."""
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@contextmanager
def launched(preexec_fn=None):
    """Have the ``qgis_process`` fixture start its run (a ``Popen``) instead of waiting for it."""
    run = subprocess.run

    def start(command, env, capture_output, text, timeout):
        return subprocess.Popen(
            command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=text, preexec_fn=preexec_fn
        )

    subprocess.run = start
    try:
        yield
    finally:
        subprocess.run = run


def plugin_environment(plugins, profile, **variables):
    """The environment of a headless ``qgis_process`` that loads plugins from folder ``plugins``
    into the throwaway profile ``profile``, with plugin dem_simplifier enabled there; ``variables``
    are set on top of this process's environment."""
    assert QGIS_PROCESS, "qgis_process is not installed: run `make deps`"
    env = dict(
        os.environ,
        QT_QPA_PLATFORM="offscreen",
        QGIS_CUSTOM_CONFIG_PATH=str(profile),
        QGIS_OPTIONS_PATH=str(profile),
        QGIS_PLUGINPATH=str(plugins),
        **variables,
    )
    enabled = subprocess.run(
        [QGIS_PROCESS, "plugins", "enable", "dem_simplifier"], env=env, capture_output=True, text=True
    )
    assert enabled.returncode == 0, enabled.stdout + enabled.stderr
    return env
