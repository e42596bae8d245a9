"""The library's wheel (`make wheel`): what it holds, and that it works installed into a fresh venv
without QGIS, from outside the checkout."""

import configparser
import json
import subprocess
import sysconfig
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest
from gpkg_checks import default_styles, read_tin, shipped_style
from installed_wheel import install_wheel
from osgeo import ogr, osr
from packaging.requirements import Requirement
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE
from tin_checks import measure_tin

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "dem_simplifier"


def tracked(*paths):
    """The files git tracks under ``paths``."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--", *paths], cwd=REPO, capture_output=True, check=True, text=True
    )
    return set(listed.stdout.split("\0")) - {""}


def core_modules():
    """The tracked modules of core/ and its packages, by the names the plugin imports them with."""
    return {
        ".".join((PACKAGE, *Path(path).with_suffix("").parts)).removesuffix(".__init__")
        for path in tracked("core")
        if path.endswith(".py")
    }


@pytest.fixture(scope="module")
def archive(wheel):
    with zipfile.ZipFile(wheel) as opened:
        yield opened


@pytest.fixture(scope="module")
def dist_info(wheel, archive):
    """The wheel's dist-info files by name, as text."""
    folder = f"{PACKAGE}-{wheel.name.split('-')[1]}.dist-info/"
    return {name[len(folder) :]: archive.read(name).decode() for name in archive.namelist() if name.startswith(folder)}


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory):
    return install_wheel(wheel, tmp_path_factory.mktemp("wheel_venv") / "venv")


def test_the_version_is_the_plugins(wheel, dist_info):
    """pyproject.toml's version is metadata.txt's (a release changes both)."""
    metadata = configparser.ConfigParser(interpolation=None)
    metadata.read(REPO / "metadata.txt", encoding="utf-8")
    version = metadata["general"]["version"]

    assert wheel.name == f"{PACKAGE}-{version}-py3-none-any.whl"
    assert Parser().parsestr(dist_info["METADATA"])["Version"] == version


def test_the_wheel_holds_the_root_package_all_of_core_and_the_default_styles(archive):
    """The checkout's __init__.py, every tracked module of core/ and the styles of
    resources/styles (which core.styles stores with the outputs), under dem_simplifier; no plugin,
    tests, other resources or documentation, and nothing the build found lying around."""
    held = {name for name in archive.namelist() if not name.startswith(f"{PACKAGE}-")}
    code = {path for path in tracked("__init__.py", "core") if path.endswith(".py")}
    styles = tracked("resources/styles")

    assert styles and all(path.endswith(".qml") for path in styles)
    assert held == {f"{PACKAGE}/{path}" for path in code | styles}


def test_the_wheel_requires_numpy_scipy_and_gdal_and_offers_the_optional_packages(dist_info):
    metadata = Parser().parsestr(dist_info["METADATA"])
    requirements = [Requirement(line) for line in metadata.get_all("Requires-Dist")]

    def needed(extra):
        """What installing the extra (None: the wheel alone) adds, as (name, extras) pairs."""
        return {
            (requirement.name, tuple(sorted(requirement.extras)))
            for requirement in requirements
            if requirement.marker is None or (extra is not None and requirement.marker.evaluate({"extra": extra}))
        }

    assert needed(None) == {("numpy", ()), ("scipy", ()), ("GDAL", ())}
    assert set(metadata.get_all("Provides-Extra")) == {"numba", "clarabel", "dask", "all"}
    assert needed("numba") - needed(None) == {("numba", ())}
    assert needed("clarabel") - needed(None) == {("clarabel", ())}
    assert needed("dask") - needed(None) == {("dask", ("distributed",))}
    assert needed("all") - needed(None) == {("dem-simplifier", ("clarabel", "dask", "numba"))}
    assert metadata["License"] == "GPL-2.0-or-later"
    assert any(name.endswith("LICENSE") for name in dist_info)
    entry_points = configparser.ConfigParser()
    entry_points.read_string(dist_info["entry_points.txt"])
    assert dict(entry_points["console_scripts"]) == {"dem-simplifier": "dem_simplifier.core.cli:main"}


# Imports core (every module of it, if told) and says where each came from and what of qgis loaded.
IMPORT = """
import importlib, importlib.util, json, pkgutil, sys, sysconfig
import dem_simplifier.core
if sys.argv[1] == "all":
    for module in pkgutil.walk_packages(dem_simplifier.core.__path__, "dem_simplifier.core."):
        importlib.import_module(module.name)
print(json.dumps({
    "site_packages": sysconfig.get_path("purelib"),
    "modules": {name: module.__file__ for name, module in sys.modules.items() if name.startswith("dem_simplifier")},
    "qgis": [name for name in sys.modules if name.split(".")[0] == "qgis"],
    "plugin": importlib.util.find_spec("dem_simplifier.plugin") is not None,
}))
"""


def imported(venv, what, cwd):
    """What the IMPORT script reports in ``venv``, run in ``cwd`` (outside the checkout)."""
    completed = subprocess.run(
        [str(venv.python), "-c", IMPORT, what],
        cwd=cwd,
        env=venv.environment(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert completed.returncode == 0, completed.stderr
    report = json.loads(completed.stdout)
    installed = Path(report["site_packages"]) / PACKAGE
    assert all(installed in Path(file).parents for file in report["modules"].values()), report["modules"]
    assert report["qgis"] == []
    assert not report["plugin"]
    return set(report["modules"])


def test_the_installed_core_imports_without_qgis_or_the_optional_packages(venv, tmp_path):
    """From outside the checkout, dem_simplifier.core loads from the venv, not the checkout, with
    only the system's packages beside it; qgis stays unloaded and the plugin's glue is not there."""
    assert {PACKAGE, f"{PACKAGE}.core"} <= imported(venv, "core", tmp_path)


def test_every_installed_module_of_core_imports(wheel, tmp_path):
    """With the optional packages there (the test venv's), every module of core loads from the
    wheel: core needs nothing the wheel lacks."""
    venv = install_wheel(wheel, tmp_path / "venv", site_folders=[sysconfig.get_path("purelib")])

    assert imported(venv, "all", tmp_path) == {PACKAGE} | core_modules()


def test_the_installed_command_simplifies_a_dem_within_the_tolerance(venv, tmp_path):
    """The wheel's dem-simplifier script, with only the system's packages beside it: --help, then
    simplify with --json, whose GeoPackage is measured here with the tests' evaluator and holds
    the TIN's default style; and with a breakline."""
    command = venv.bin / "dem-simplifier"
    output = tmp_path / "tin.gpkg"

    def run(*arguments):
        return subprocess.run(
            [str(command), *arguments],
            cwd=tmp_path,
            env=venv.environment(),
            capture_output=True,
            text=True,
            timeout=600,
        )

    helped = run("--help")
    assert helped.returncode == 0, helped.stderr
    assert "simplify" in helped.stdout
    simplified = run("simplify", str(FRONT_RANGE), "-e", str(FRONT_RANGE_TOLERANCE), "-o", str(output), "--json")
    assert simplified.returncode == 0, simplified.stderr
    results = json.loads(simplified.stdout)  # progress and notes went to stderr
    corners, rows = read_tin(output)
    measured = measure_tin(FRONT_RANGE, corners, rows)

    assert measured.max_error <= FRONT_RANGE_TOLERANCE
    assert measured.n_outside_triangles == 0, "a valid cell is inside no triangle"
    assert results["TRIANGLE_COUNT"] == len(rows)
    assert results["MAX_ERROR"] == pytest.approx(measured.max_error, abs=1e-9)
    # The default style, read from the installed package's resources/styles.
    assert default_styles(output) == {"tin": shipped_style("tin_slope.qml")}

    # A breakline, read with the installed core's OGR reader: the run records its constrained edges.
    lines = tmp_path / "lines.gpkg"
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(lines))
    layer = dataset.CreateLayer("lines", osr.SpatialReference(osr.SRS_WKT_WGS84_LAT_LONG), ogr.wkbLineString)
    feature = ogr.Feature(layer.GetLayerDefn())
    feature.SetGeometry(ogr.CreateGeometryFromWkt("LINESTRING (-105.53 40.2, -105.4 40.12)"))
    layer.CreateFeature(feature)
    dataset = None
    constrained = run(
        "simplify", str(FRONT_RANGE), "-e", str(FRONT_RANGE_TOLERANCE), "-o", "c.gpkg", "--breaklines", f"{lines}:lines"
    )
    assert constrained.returncode == 0, constrained.stderr
    assert "TIN edges lie on the breaklines" in constrained.stderr
    assert any(row["constraint"] for row in read_tin(tmp_path / "c.gpkg")[1])
