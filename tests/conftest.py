"""Shared test set-up and the fixtures of the plugin tests.

The checkout is the plugin folder, so the tests import it under its plugin name: at import time
this conftest links the repository root as ``dem_simplifier`` in a temporary folder put first on
``sys.path``, which makes ``import dem_simplifier.core`` and ``import dem_simplifier.plugin`` work
from any checkout directory name.  Nothing here imports qgis at module level, so the core tests
run without QGIS; the QGIS fixtures build on pytest-qgis's ``qgis_app`` and ``qgis_processing``.

The plugin fixtures live here rather than in tests/plugin/conftest.py: pytest keeps one module
named ``conftest`` at a time, and the core tests import constants from tests/core/conftest.py.
"""

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from installed_wheel import build_wheel
from osgeo import gdal
from process_checks import QGIS_PROCESS, plugin_environment
from sample_dems import FRONT_RANGE, TIDAL_MARSH

REPO = Path(__file__).resolve().parent.parent

_PACKAGE_PARENT = Path(tempfile.mkdtemp(prefix="dem_simplifier_tests_"))
(_PACKAGE_PARENT / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
sys.path.insert(0, str(_PACKAGE_PARENT))


# Leave no .aux.xml statistics files beside the bundled DEMs, here and in qgis_process runs.
os.environ["GDAL_PAM_ENABLED"] = "NO"


def pytest_unconfigure(config):
    shutil.rmtree(_PACKAGE_PARENT, ignore_errors=True)


# Folders whose every test runs QGIS: the algorithms, dialogs and qgis_process, and the screenshots.
QGIS_FOLDERS = (REPO / "tests" / "plugin", REPO / "tests" / "docs")
# The longest tests (with their parameters), measured with --durations: 4-10 s a fault plan for
# the fault injections, 16 s for the README's shell examples; `-m "not slow"` leaves them out.
SLOW_TESTS = {
    "tests/plugin/test_fault_injection.py::test_a_fault_leaves_the_old_file_or_a_complete_new_one",
    "tests/test_readme.py::test_the_readme_shell_examples_run_in_order",
}


def pytest_collection_modifyitems(config, items):
    """Mark ``qgis`` every test that needs QGIS and ``slow`` the longest ones (see pyproject.toml).

    A test needs QGIS when it is in a QGIS folder, asks for a fixture of pytest-qgis or of this
    file that starts QGIS or qgis_process (their names start with ``qgis_``, and the others here
    ask for ``qgis_app``), or calls the qgis_process binary itself (it names ``QGIS_PROCESS``).
    """
    for item in items:
        path = Path(item.fspath)
        function = getattr(item, "function", None)
        if (
            any(folder in path.parents for folder in QGIS_FOLDERS)
            or any(name.startswith("qgis_") for name in _requested_fixtures(item))
            or (function is not None and "QGIS_PROCESS" in function.__code__.co_names)
        ):
            item.add_marker(pytest.mark.qgis)
        if item.nodeid.split("[")[0] in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)


def _requested_fixtures(item):
    """The fixtures ``item`` asks for, directly or through the fixtures it asks for: not
    pytest-qgis's autouse ones (``qgis_show_map`` and what it needs), which every test gets."""
    info = getattr(item, "_fixtureinfo", None)
    requested, pending = set(), list(info.argnames if info is not None else ())
    while pending:
        name = pending.pop()
        if name not in requested:
            requested.add(name)
            pending.extend(
                argument for fixture in info.name2fixturedefs.get(name, ())[-1:] for argument in fixture.argnames
            )
    return requested


PROVIDER_ID = "demsimplifier"


@pytest.fixture(scope="session")
def provider(qgis_app, qgis_processing):
    """Register the DEM Simplifier provider for the session, remove it afterwards; yields its id.

    The id, not the provider object, is handed out: the registry owns the object and deletes it
    when a test takes the provider down (see ``unregistered_provider``).
    """
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.provider import DemSimplifierProvider

    registry = QgsApplication.processingRegistry()
    assert registry.addProvider(DemSimplifierProvider())
    yield PROVIDER_ID
    if registry.providerById(PROVIDER_ID) is not None:
        registry.removeProvider(PROVIDER_ID)


@pytest.fixture
def unregistered_provider(qgis_app, qgis_processing):
    """Take the session's provider registration down for a test that registers it itself.

    Yields the provider id; the registration is restored afterwards if there was one.
    """
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.provider import DemSimplifierProvider

    registry = QgsApplication.processingRegistry()
    was_registered = registry.providerById(PROVIDER_ID) is not None
    if was_registered:
        registry.removeProvider(PROVIDER_ID)
    yield PROVIDER_ID
    if was_registered and registry.providerById(PROVIDER_ID) is None:
        registry.addProvider(DemSimplifierProvider())


@pytest.fixture
def layer_tree_view(qgis_iface):
    """A real layer tree view of the project as ``iface.layerTreeView()``, as in the desktop.

    From QGIS 3.44 Processing's result loading (``handleAlgorithmResults``, ``runAndLoadResults``,
    the algorithm dialog) passes that view to C++, which refuses pytest-qgis's MagicMock stand-in.
    The view is destroyed at the test's end, in the main thread: left to Python's garbage
    collector it could go from whatever thread collects it, a Processing task's among them.
    """
    from qgis.core import QgsLayerTreeModel, QgsProject
    from qgis.gui import QgsLayerTreeView
    from qgis.PyQt import sip

    view = QgsLayerTreeView()
    view.setModel(QgsLayerTreeModel(QgsProject.instance().layerTreeRoot(), view))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(qgis_iface, "layerTreeView", lambda: view, raising=False)
        yield view
    sip.delete(view)  # with its model, a child of the view


@pytest.fixture
def front_range_layer(qgis_app):
    return _raster_layer(FRONT_RANGE)


@pytest.fixture
def tidal_marsh_layer(qgis_app):
    return _raster_layer(TIDAL_MARSH)


def _raster_layer(path):
    from qgis.core import QgsRasterLayer

    layer = QgsRasterLayer(str(path), path.stem, "gdal")
    assert layer.isValid(), f"QGIS cannot open {path}"
    return layer


@pytest.fixture
def make_geotiff(tmp_path):
    """Write a one-band Float32 GeoTIFF in ``tmp_path``; returns its path."""

    def make(name, values, geotransform=(0.0, 1.0, 0.0, 0.0, 0.0, -1.0), nodata=None, scale=None, offset=None):
        path = tmp_path / name
        values = np.asarray(values, dtype=np.float32)
        dataset = gdal.GetDriverByName("GTiff").Create(str(path), values.shape[1], values.shape[0], 1, gdal.GDT_Float32)
        dataset.SetGeoTransform(geotransform)
        band = dataset.GetRasterBand(1)
        if nodata is not None:
            band.SetNoDataValue(nodata)
        if scale is not None:
            band.SetScale(scale)
        if offset is not None:
            band.SetOffset(offset)
        band.WriteArray(values)
        dataset = None  # closes and flushes the file
        return path

    return make


@pytest.fixture
def recording_feedback(qgis_app):
    """A processing feedback that records what the algorithm reports."""
    from qgis.core import QgsProcessingFeedback

    class RecordingFeedback(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.infos, self.warnings, self.progress = [], [], []
            self.progressChanged.connect(self.progress.append)

        def pushInfo(self, info):
            self.infos.append(info)
            super().pushInfo(info)

        def pushWarning(self, warning):
            self.warnings.append(warning)
            super().pushWarning(warning)

    return RecordingFeedback()


def _project_context():
    from qgis.core import QgsProcessingContext, QgsProject

    context = QgsProcessingContext()
    context.setProject(QgsProject.instance())
    return context


def _release(context):
    """Remove the context's temporary layers now: a context left to the garbage collector may
    outlive QGIS, and deleting its layers then crashes Python at exit (seen with runs refused by
    their checks)."""
    context.temporaryLayerStore().removeAllMapLayers()


@pytest.fixture
def context(qgis_app):
    """A Processing context on the project, released at the test's end."""
    context = _project_context()
    yield context
    _release(context)


@pytest.fixture
def run(provider):
    """Run a Processing algorithm by id with ``processing.run`` (in a fresh context on the project
    unless one is given, released at the test's end); returns its results."""
    import processing
    from qgis.core import QgsProcessingFeedback

    made = []

    def run_algorithm(algorithm_id, parameters, feedback=None, context=None):
        if context is None:
            context = _project_context()
            made.append(context)
        return processing.run(algorithm_id, parameters, feedback=feedback or QgsProcessingFeedback(), context=context)

    yield run_algorithm
    for context in made:
        _release(context)


@pytest.fixture(scope="session")
def qgis_process(tmp_path_factory):
    """Run ``qgis_process run`` with the checkout enabled as plugin dem_simplifier.

    The plugin is linked into a throwaway profile, as `make demo` does.  Returns a function taking
    the algorithm id and ``NAME=value`` arguments and returning the completed process.
    """
    root = tmp_path_factory.mktemp("qgis_process")
    (root / "plugins").mkdir()
    (root / "plugins" / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    env = plugin_environment(root / "plugins", root / "profile")

    def run_qgis_process(algorithm_id, *arguments):
        return subprocess.run(
            [QGIS_PROCESS, "run", algorithm_id, "--json", "--", *arguments],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )

    return run_qgis_process


@pytest.fixture(scope="session")
def wheel(tmp_path_factory):
    """The library's wheel, built once a session by `make wheel`; install it with
    ``installed_wheel.install_wheel``."""
    return build_wheel(tmp_path_factory.mktemp("wheel"))
