"""The library as pip installs it: the wheel `make wheel` builds, in a fresh venv, without QGIS.

tests/test_wheel.py checks the wheel itself. A test whose processes must run the installed library
instead of the checkout (Dask workers, the dem-simplifier command) takes the session fixture
``wheel`` (tests/conftest.py) and installs it with :func:`install_wheel`.
"""

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

from throwaway_python import make_venv

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class InstalledWheel:
    """A venv with the wheel installed: its interpreter and its scripts' folder (dem-simplifier)."""

    python: Path
    bin: Path

    def environment(self, **variables):
        """This process's environment with the venv's scripts first on PATH and no PYTHONPATH
        (which could lead back to a checkout), plus ``variables``."""
        environment = _without_pythonpath()
        path = os.pathsep.join([str(self.bin), environment.get("PATH", os.defpath)])
        return {**environment, "PATH": path, "VIRTUAL_ENV": str(self.bin.parent), **variables}


def build_wheel(folder):
    """Build the wheel with `make wheel` into ``folder`` (offline, from the checkout's tracked
    files); returns its path."""
    folder = Path(folder)
    built = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "-C",
            str(REPO),
            "wheel",
            f"BUILD_DIR={folder / 'build'}",
            f"DIST_DIR={folder}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert built.returncode == 0, built.stdout + built.stderr
    wheel = Path(built.stdout.strip().splitlines()[-1])
    assert wheel.parent == folder and wheel.is_file(), built.stdout
    return wheel


def install_wheel(wheel, folder, site_folders=()):
    """A fresh venv in ``folder`` (``--system-site-packages``, for GDAL, numpy and scipy) with
    ``wheel`` installed offline; returns it as an :class:`InstalledWheel`.

    pip installs without an index, so the wheel's requirements must be met by the system's
    packages. ``site_folders`` are added after the venv's own site-packages by a .pth file, e.g.
    the test venv's (``sysconfig.get_path("purelib")``) for dask, distributed and numba; the venv
    is checked to import dem_simplifier from the wheel, not from a checkout one of them holds.
    """
    folder = Path(folder)
    # pip is the system's (Debian's python3-pip), seen through the system site packages.
    python = make_venv(folder, with_pip=False, system_site_packages=True)
    site_packages = Path(_ask(python, "import sysconfig; print(sysconfig.get_path('purelib'))"))
    if site_folders:
        (site_packages / "dem_simplifier_tests_site_folders.pth").write_text(
            "".join(f"{Path(site_folder).resolve()}\n" for site_folder in site_folders)
        )
    installed = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-index", "--disable-pip-version-check", "--quiet", str(wheel)],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert installed.returncode == 0, installed.stdout + installed.stderr
    imported = Path(_ask(python, "import dem_simplifier; print(dem_simplifier.__file__)"))
    assert imported == site_packages / "dem_simplifier" / "__init__.py", f"dem_simplifier is imported from {imported}"
    return InstalledWheel(python=python, bin=python.parent)


def _ask(python, code):
    """What ``python -c code`` prints, run outside the checkout and without PYTHONPATH."""
    completed = subprocess.run(
        [str(python), "-c", code],
        cwd=python.parent,
        env=_without_pythonpath(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert completed.returncode == 0, completed.stderr
    return completed.stdout.strip()


def _without_pythonpath():
    return {name: value for name, value in os.environ.items() if name != "PYTHONPATH"}
