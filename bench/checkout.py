"""The checkout importable as the package ``dem_simplifier`` from a benchmark script.

The checkout's folder is the plugin, whatever its name: a temporary folder holding a link named
``dem_simplifier`` to it goes first on ``sys.path`` (as tests/conftest.py does for the tests).
"""

import atexit
import shutil
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
_FOLDER = None


def import_checkout(*test_folders):
    """Make ``import dem_simplifier`` find the checkout (once per process), and the test helper
    modules of ``test_folders`` (paths under tests/, e.g. ``""`` for tests/ itself) importable;
    returns the folder holding the link, for child processes to put on their path."""
    global _FOLDER
    if _FOLDER is None:
        _FOLDER = Path(tempfile.mkdtemp(prefix="dem_bench_pkg_"))
        atexit.register(shutil.rmtree, _FOLDER, True)
        (_FOLDER / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
        sys.path.insert(0, str(_FOLDER))
    for folder in test_folders:
        path = str(REPO / "tests" / folder)
        if path not in sys.path:
            sys.path.insert(1, path)
    return _FOLDER
