"""The optional pip packages, and installing them into the Python that QGIS runs.

The plugin works without them; each makes something faster or possible
(:data:`OPTIONAL_PACKAGES`).  Whether one is installed is looked up without importing it
(:func:`is_installed`).  Installing needs the Python interpreter that QGIS embeds, which is not
``sys.executable`` inside QGIS on Windows and macOS (:func:`qgis_python`), and a pip command line
that suits it (:func:`pip_command`): ``--user`` outside a virtual environment, so that no
administrator rights are needed, plus ``--break-system-packages`` where the Python belongs to
the system's package manager (PEP 668, e.g. Debian 12).  :func:`install_packages` runs that
command, streaming pip's output, and can be cancelled.  A package installed while QGIS runs is
imported only after QGIS restarts.
"""

import importlib.util
import json
import os
import queue
import re
import shlex
import subprocess
import sys
import threading
from dataclasses import dataclass

from .errors import InputError

# Where the plugin's dialog for these packages sits in QGIS's menus; the plugin builds its menu from these.
PLUGIN_MENU = "DEM Simplifier"
DIALOG_ACTION = "Optional packages…"
DIALOG_PATH = f"Plugins ▸ {PLUGIN_MENU} ▸ {DIALOG_ACTION}"

# Seconds between two looks at the cancel flag while pip runs, and given to pip to stop.
POLL_SECONDS = 0.1
STOP_SECONDS = 5
# Seconds for an interpreter to say what it is.
INSPECT_SECONDS = 60
# Windows: run the interpreter without opening a console window.
_NO_WINDOW = getattr(subprocess, "CREATE_NO_WINDOW", 0)

# sys.executable is a Python interpreter (python, python3, python3.11, python.exe), not QGIS's own program.
_PYTHON_NAME = re.compile(r"python(\d+(\.\d+)?)?(\.exe)?", re.IGNORECASE)

# Run by the interpreter to install into: what decides the pip command line.  A venv is never
# externally managed (PEP 668), though it shares the managed Python's standard library.
_FACTS_SCRIPT = (
    "import importlib.util, json, os, sys, sysconfig; print(json.dumps({"
    "'version': sys.version_info[:2], 'in_venv': sys.prefix != sys.base_prefix, "
    "'externally_managed': sys.prefix == sys.base_prefix "
    "and os.path.isfile(os.path.join(sysconfig.get_path('stdlib'), 'EXTERNALLY-MANAGED')), "
    "'has_pip': importlib.util.find_spec('pip') is not None}))"
)


@dataclass(frozen=True)
class OptionalPackage:
    """An optional pip package.

    Attributes
    ----------
    name : str
        As users know it, and as :func:`optional_package` finds it.
    requirement : str
        What pip installs.
    module : str
        The module it provides, whose presence means it is installed.
    purpose : str
        What it is for.
    without : str
        What happens while it is missing.
    """

    name: str
    requirement: str
    module: str
    purpose: str
    without: str


OPTIONAL_PACKAGES = (
    OptionalPackage(
        "numba",
        "numba",
        "numba",
        "compiles the ε-TIN's loops: Simplify DEM to TIN runs 2-3× faster",
        "the TIN is computed 2-3× slower",
    ),
    OptionalPackage(
        "clarabel",
        "clarabel",
        "clarabel",
        "the cone solver of the realism objectives smallest surface area and least maximum steepness",
        "the realism objectives smallest surface area and least maximum steepness cannot run",
    ),
    OptionalPackage(
        "dask",
        "dask[distributed]",
        "distributed",
        "tiled runs on a Dask cluster (the Dask scheduler parameter)",
        "tiled runs use local processes only",
    ),
)


@dataclass(frozen=True)
class Interpreter:
    """What decides how pip installs into a Python interpreter (see :func:`inspect_interpreter`)."""

    path: str
    version: tuple
    in_venv: bool
    externally_managed: bool
    has_pip: bool


@dataclass(frozen=True)
class InstallResult:
    """How :func:`install_packages` ended: ``succeeded``, or ``cancelled``; the ``command`` run and
    every line of its ``log`` (the command first, then pip's output)."""

    succeeded: bool
    cancelled: bool
    command: tuple
    log: tuple


def optional_package(name):
    """The :class:`OptionalPackage` called ``name``."""
    for package in OPTIONAL_PACKAGES:
        if package.name == name:
            return package
    names = ", ".join(package.name for package in OPTIONAL_PACKAGES)
    raise InputError(f"no optional package is called {name!r}: choose one of {names}")


def is_installed(package):
    """Whether this Python can import the module of the :class:`OptionalPackage` ``package``; it
    is looked up, not imported."""
    return importlib.util.find_spec(package.module) is not None


def install_hint(package):
    """One line saying how to install the pip requirement ``package`` by hand, for a Python
    without the plugin's dialog (headless runs)."""
    if not re.fullmatch(r"[\w.-]+", package):  # dask[distributed]: quoted as both cmd.exe and sh read it
        package = f'"{package}"'
    return (
        f"python -m pip install {package} in QGIS's Python, then restart QGIS (Windows: in the "
        f"OSGeo4W Shell; macOS: /Applications/QGIS.app/Contents/MacOS/bin/python3 -m pip install --user {package}; "
        f"Debian/Ubuntu: python3 -m pip install --user --break-system-packages {package})"
    )


def install_advice(name):
    """Where to install the optional package ``name``: the plugin's dialog, or by hand."""
    return f"{DIALOG_PATH} installs it, or headless: {install_hint(optional_package(name).requirement)}"


def missing_note(name):
    """One line for the log: the optional package ``name`` is missing, what that costs, and
    where to install it."""
    package = optional_package(name)
    return f"{package.name} is not installed: {package.without}; {install_advice(name)}."


def qgis_python():
    """The Python interpreter that QGIS runs on, as a path.

    ``sys.executable`` when it is a Python interpreter inside ``sys.prefix`` (a plain Python,
    a venv); otherwise the interpreter beside QGIS's Python library: on Windows (OSGeo4W and
    the standalone installer) ``python.exe`` in ``sys.exec_prefix``; in the macOS app bundle
    ``bin/python3`` in ``sys.prefix`` or in ``Contents/MacOS``; on Linux and elsewhere
    ``bin/python3.X`` or ``bin/python3`` in ``sys.prefix``, then in ``/usr``.  Inside QGIS,
    ``sys.executable`` is the QGIS program, or whichever ``python3`` comes first on the PATH
    (a pyenv shim, an activated venv), which is not QGIS's Python.

    Raises
    ------
    InputError
        If none of these exists.
    """
    executable = sys.executable or ""
    if _PYTHON_NAME.fullmatch(os.path.basename(executable)) and _inside_prefix(executable):
        return executable
    versioned = "python{}.{}".format(*sys.version_info[:2])
    if sys.platform == "win32":
        candidates = [os.path.join(sys.exec_prefix, name) for name in ("python.exe", "python3.exe")]
    else:
        candidates = [os.path.join(sys.prefix, "bin", name) for name in (versioned, "python3")]
        if sys.platform == "darwin":  # QGIS.app/Contents/MacOS/QGIS beside Contents/MacOS/bin/python3
            candidates.append(os.path.join(os.path.dirname(executable), "bin", "python3"))
        else:
            candidates += [os.path.join("/usr/bin", name) for name in (versioned, "python3")]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    raise InputError(
        f"cannot find the Python interpreter QGIS runs on (QGIS is {executable or 'an unnamed program'}, "
        f"its Python is in {sys.exec_prefix}; none of {', '.join(candidates)} exists): install the optional "
        "packages with pip in that Python by hand"
    )


def _inside_prefix(path):
    """Whether the file ``path``, as given or with symlinks resolved, is in this Python's
    ``sys.prefix`` or ``sys.exec_prefix`` (as given or resolved)."""
    forms = (os.path.abspath, os.path.realpath)
    prefixes = (sys.prefix, sys.exec_prefix)
    folders = {os.path.normcase(form(folder)).rstrip(os.sep) + os.sep for folder in prefixes for form in forms}
    files = {os.path.normcase(form(path)) for form in forms}
    return any(file.startswith(folder) for file in files for folder in folders)


def inspect_interpreter(python):
    """The :class:`Interpreter` at ``python``, as it reports itself.

    Raises
    ------
    InputError
        If it cannot be run.
    """
    try:
        completed = subprocess.run(
            [python, "-c", _FACTS_SCRIPT],
            capture_output=True,
            text=True,
            timeout=INSPECT_SECONDS,
            stdin=subprocess.DEVNULL,
            creationflags=_NO_WINDOW,
        )
        facts = json.loads(completed.stdout)
    except (OSError, subprocess.SubprocessError, ValueError) as error:
        raise InputError(
            f"cannot run the Python interpreter {python} ({error}): check that it exists and runs"
        ) from None
    return Interpreter(python, tuple(facts["version"]), facts["in_venv"], facts["externally_managed"], facts["has_pip"])


def pip_command(requirements, interpreter):
    """The command line installing the pip ``requirements`` into the :class:`Interpreter`
    ``interpreter``: ``python -m pip install``, with ``--user`` outside a virtual environment
    (where a user site-packages exists and needs no administrator rights), and
    ``--break-system-packages`` where the system's package manager owns that Python; the
    user's site-packages is the user's own, and pip leaves alone the system's packages that
    already satisfy a requirement.

    Raises
    ------
    InputError
        If the interpreter has no pip, saying how to get it.
    """
    if not interpreter.has_pip:
        raise InputError(
            f"the Python interpreter {interpreter.path} has no pip: install pip for it (Debian/Ubuntu: "
            "sudo apt install python3-pip; OSGeo4W: the python3-pip package in the OSGeo4W installer; elsewhere: "
            f"{interpreter.path} -m ensurepip --upgrade), then install again"
        )
    command = [interpreter.path, "-m", "pip", "install"]
    if not interpreter.in_venv:
        command.append("--user")
        if interpreter.externally_managed:
            command.append("--break-system-packages")
    return command + list(requirements)


def install_command(requirements, python=None):
    """The pip command line installing ``requirements`` into ``python`` (QGIS's interpreter,
    :func:`qgis_python`, by default).

    Raises
    ------
    InputError
        If installing there is not possible: no interpreter found, it does not run, has no pip,
        or is another Python version than this one, so that this Python would not find what it
        installs.
    """
    interpreter = inspect_interpreter(qgis_python() if python is None else python)
    running = sys.version_info[:2]
    if interpreter.version != running:
        raise InputError(
            "the Python interpreter {} is Python {}.{}, but QGIS runs Python {}.{}, which would not find the packages "
            "installed there: install with QGIS's own Python".format(interpreter.path, *interpreter.version, *running)
        )
    return pip_command(requirements, interpreter)


def install_packages(requirements, python=None, on_line=None, is_cancelled=None):
    """Install the pip ``requirements`` into ``python`` (see :func:`install_command`).

    Parameters
    ----------
    requirements : list of str
    python : str, optional
        The interpreter; QGIS's (:func:`qgis_python`) by default.
    on_line : callable(str), optional
        Called with each line of the log as it comes: the command, then pip's output.
    is_cancelled : callable() -> bool, optional
        Polled while pip runs; True stops pip, and the install fails.

    Returns
    -------
    InstallResult

    Raises
    ------
    InputError
        If installing into ``python`` is not possible (:func:`install_command`).
    """
    command = install_command(requirements, python)
    log = []

    def record(line):
        log.append(line)
        if on_line is not None:
            on_line(line)

    record(shlex.join(command))
    # No prompts and no progress bars, in a pipe; no nagging about pip's own version.
    environment = dict(
        os.environ,
        PIP_NO_INPUT="1",
        PIP_PROGRESS_BAR="off",
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        PYTHONIOENCODING="utf-8",
        PYTHONUNBUFFERED="1",
    )
    try:
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            encoding="utf-8",
            errors="replace",
            env=environment,
            creationflags=_NO_WINDOW,
        )
    except OSError as error:
        raise InputError(f"cannot run {command[0]} ({error}): check that it exists and runs") from None
    # A thread reads the pipe, so that a silent pip (a slow download) does not hold up the cancel check.
    lines = queue.Queue()
    threading.Thread(target=_forward_lines, args=(process.stdout, lines), daemon=True).start()
    cancelled = False
    while True:
        try:
            line = lines.get(timeout=POLL_SECONDS)
        except queue.Empty:
            line = ""
        if line is None:
            break
        if line:
            record(line.rstrip("\r\n"))
        if not cancelled and is_cancelled is not None and is_cancelled():
            cancelled = True
            _stop(process)
        if cancelled and process.poll() is not None:  # pip's children may hold the pipe open
            break
    returncode = process.wait()
    if cancelled:
        record("Cancelled: pip was stopped.")
    return InstallResult(returncode == 0 and not cancelled, cancelled, tuple(command), tuple(log))


def _forward_lines(stream, lines):
    """Put each line of ``stream`` into the queue ``lines``, then None at its end."""
    with stream:
        for line in stream:
            lines.put(line)
    lines.put(None)


def _stop(process):
    """Terminate ``process``; kill it if it does not end within ``STOP_SECONDS``."""
    process.terminate()
    try:
        process.wait(STOP_SECONDS)
    except subprocess.TimeoutExpired:
        process.kill()
