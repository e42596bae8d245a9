"""`make package` builds a zip the QGIS plugin repository accepts, and the plugin runs from that
zip alone: unzipped into a plugin folder of a fresh profile, qgis_process lists and runs it."""

import configparser
import re
import subprocess
import zipfile
from pathlib import Path, PurePosixPath

import pytest
from osgeo import ogr
from process_checks import QGIS_PROCESS, plugin_environment

REPO = Path(__file__).resolve().parents[2]
PLUGIN = "dem_simplifier"

# What plugins.qgis.org requires of metadata.txt and recommends, less the fields below.
REQUIRED_METADATA = ("name", "qgisMinimumVersion", "description", "about", "version", "author")
RECOMMENDED_METADATA = ("changelog", "tags", "icon")
# Required (email, repository, tracker) or recommended (homepage) by the plugin repository, but
# only the maintainers can give them: each stays out until it is filled in, then it is checked.
AWAITING_MAINTAINERS = ("email", "repository", "tracker", "homepage")

# An address the repository links to: https, a host, path segments, no trailing slash or query.
WELL_FORMED_URL = re.compile(r"https://[A-Za-z0-9-]+(\.[A-Za-z0-9-]+)+(/[\w.~-]*[\w~-])*")
WELL_FORMED_EMAIL = re.compile(r"[\w.+-]+@[A-Za-z0-9-]+(\.[A-Za-z0-9-]+)+")

# Markdown in the zip: the README, the changelog and the sample DEMs' sources and licences.
SHIPPED_MARKDOWN = {"README.md", "CHANGELOG.md", "resources/sample_dem/README.md"}
LEFT_OUT_FOLDERS = ("tests/", "docs/", "bench/", "resources/doc/")
LEFT_OUT_SUFFIXES = (".pyc", ".nbi", ".nbc", ".aux.xml")
FORBIDDEN_FOLDERS = {"__pycache__", ".git", "__MACOSX"}  # the plugin repository refuses these


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    """Build the package into a temporary folder; returns the zip's path and what make printed."""
    folder = tmp_path_factory.mktemp("package")
    built = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "-C",
            str(REPO),
            "package",
            f"BUILD_DIR={folder / 'build'}",
            f"DIST_DIR={folder}",
        ],
        capture_output=True,
        text=True,
    )
    assert built.returncode == 0, built.stdout + built.stderr
    return folder / f"{PLUGIN}-{checkout_metadata()['version']}.zip", built.stdout


@pytest.fixture(scope="module")
def archive(package):
    with zipfile.ZipFile(package[0]) as opened:
        yield opened


@pytest.fixture(scope="module")
def files(archive):
    """The zip's files (folders left out), relative to its plugin folder."""
    return {name[len(PLUGIN) + 1 :] for name in archive.namelist() if not name.endswith("/")}


def checkout_metadata():
    metadata = configparser.ConfigParser(interpolation=None)
    metadata.read(REPO / "metadata.txt", encoding="utf-8")
    return metadata["general"]


def zip_metadata(archive):
    """metadata.txt of the zip, parsed as QGIS and the plugin repository's validator parse it:
    with configparser's interpolation, so a lone % in a value fails here as it fails there."""
    metadata = configparser.ConfigParser()
    metadata.optionxform = str
    metadata.read_string(archive.read(f"{PLUGIN}/metadata.txt").decode("utf-8"))
    return dict(metadata.items("general"))


def test_make_reports_the_zip_and_its_size(package, files):
    path, printed = package
    reported = re.fullmatch(r"(\S+): (\d+) files, (\d+) KiB\n", printed)

    assert reported, printed
    assert Path(reported[1]) == path
    assert int(reported[2]) == len(files)
    assert int(reported[3]) == path.stat().st_size // 1024


def test_zip_holds_one_plugin_folder(archive, files):
    assert archive.testzip() is None
    assert {name.split("/")[0] for name in archive.namelist()} == {PLUGIN}
    assert PLUGIN.isidentifier()  # the plugin repository asks this of a new plugin's folder
    for required in (
        "metadata.txt",
        "__init__.py",
        "LICENSE",
        "README.md",
        "CHANGELOG.md",
        "plugin/provider.py",
        "plugin/simplify_dem.py",
        "plugin/sample_dem.py",
        "plugin/compat.py",
        "core/tin/grid_tin.py",
        "core/sampling.py",
        "resources/icons/dem_simplifier.svg",
        "resources/models/steep_triangles.model3",
        "resources/sample_dem/landlab_srtm_frontrange_CO.tif",
        "resources/sample_dem/README.md",
    ):
        assert required in files


def test_zip_holds_tracked_files_only_and_all_the_code(files):
    tracked = set(
        subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split(
            "\0"
        )
    ) - {""}
    code = {name for name in tracked if name.startswith(("plugin/", "core/")) and name.endswith(".py")}

    assert files <= tracked, sorted(files - tracked)
    assert code <= files, sorted(code - files)


def test_zip_leaves_out_caches_tests_and_documentation(archive, files):
    for name in archive.namelist():
        parts = PurePosixPath(name).parts
        assert ".." not in parts and not name.startswith("/"), name
        assert not FORBIDDEN_FOLDERS & set(parts), name
        assert not any(part.startswith(".") for part in parts), name
    for name in files:
        assert not name.startswith(LEFT_OUT_FOLDERS), name
        assert not name.endswith(LEFT_OUT_SUFFIXES), name
        assert not name.endswith(".md") or name in SHIPPED_MARKDOWN, name


def test_zip_metadata(package, archive, files):
    general = zip_metadata(archive)

    for key in REQUIRED_METADATA + RECOMMENDED_METADATA:
        assert general.get(key, "").strip(), f"metadata.txt needs {key}"
    for key in AWAITING_MAINTAINERS:
        if key in general:
            pattern = WELL_FORMED_EMAIL if key == "email" else WELL_FORMED_URL
            assert pattern.fullmatch(general[key]), f"{key}={general[key]} is not well formed"
    assert general["name"] == "DEM Simplifier"
    assert general["qgisMinimumVersion"] == "3.22"
    assert general["qgisMaximumVersion"] == "4.99"
    assert general["supportsQt6"] == "True"  # kept by tests/plugin/test_scoped_enums.py
    assert general["hasProcessingProvider"] == "yes"
    assert re.fullmatch(r"\d+\.\d+\.\d+", general["version"])
    assert package[0].name == f"{PLUGIN}-{general['version']}.zip"
    assert "/" not in general["author"]
    for flag in ("experimental", "deprecated", "server"):
        assert general[flag] in ("True", "False")
    assert general["icon"] in files


def changelog_versions(markdown):
    """CHANGELOG.md's versions, newest first: (version, date, sections), sections being
    (kind, items) pairs with each item's wrapped lines joined."""
    versions = []
    for block in re.split(r"^## ", markdown, flags=re.M)[1:]:
        heading, *lines = block.strip().splitlines()
        version, date = re.fullmatch(r"\[(\d+\.\d+\.\d+)\] - (\d{4}-\d{2}-\d{2})", heading).groups()
        sections = []
        for line in filter(str.strip, lines):
            if line.startswith("### "):
                sections.append((line[4:], []))
            elif line.startswith("- "):
                sections[-1][1].append(line[2:])
            else:
                assert line.startswith("  "), f"{version}: {line!r} is no item, nor its continuation"
                sections[-1][1][-1] += " " + line.strip()
        versions.append((version, date, sections))
    return versions


def test_changelog_keeps_a_changelog(archive):
    versions = changelog_versions(archive.read(f"{PLUGIN}/CHANGELOG.md").decode("utf-8"))
    numbers = [tuple(map(int, version.split("."))) for version, _, _ in versions]

    assert versions[0][0] == zip_metadata(archive)["version"]
    assert numbers == sorted(numbers, reverse=True) and len(set(numbers)) == len(numbers)
    assert [date for _, date, _ in versions] == sorted((date for _, date, _ in versions), reverse=True)
    for version, _, sections in versions:
        assert sections, f"{version} says nothing"
        for kind, items in sections:
            assert kind in ("Added", "Changed", "Deprecated", "Removed", "Fixed", "Security"), kind
            assert items, f"{version}: {kind} is empty"


def test_metadata_changelog_mirrors_the_latest_entry(archive):
    """metadata's changelog is the latest entry as plain text: "0.2.0 - date", then each section
    as "Added:" and its items (a "### " line would be a comment to configparser)."""
    version, date, sections = changelog_versions(archive.read(f"{PLUGIN}/CHANGELOG.md").decode("utf-8"))[0]
    mirror = [f"{version} - {date}"]
    for kind, items in sections:
        mirror += [f"{kind}:"] + [f"- {item}" for item in items]

    assert " ".join(zip_metadata(archive)["changelog"].split()) == " ".join(" ".join(mirror).split())


def test_zip_python_compiles(archive):
    for name in archive.namelist():
        if name.endswith(".py"):
            compile(archive.read(name), name, "exec")


def test_plugin_runs_from_the_zip_alone(package, provider, tmp_path):
    """The unzipped copy, enabled in a fresh profile, lists the algorithms the checkout registers
    and samples the DEM it ships; every module Python compiles on the way is the copy's own."""
    from qgis.core import QgsApplication

    plugins = tmp_path / "plugins"
    with zipfile.ZipFile(package[0]) as opened:
        opened.extractall(plugins)
    # Bytecode mirrored under one prefix records the path of every module imported from source.
    bytecode = tmp_path / "bytecode"
    env = plugin_environment(
        plugins, tmp_path / "profile", PYTHONPYCACHEPREFIX=str(bytecode), PYTHONDONTWRITEBYTECODE=""
    )

    def qgis_process(*arguments):
        completed = subprocess.run(
            [QGIS_PROCESS, *arguments], env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600
        )
        assert completed.returncode == 0, completed.stdout + completed.stderr
        return completed

    listing = qgis_process("list")
    listed = set(re.findall(r"^\t(demsimplifier:[^\t]+)\t", listing.stdout, flags=re.M))
    registered = QgsApplication.processingRegistry().providerById(provider).algorithms()
    # A plugin that fails to load lists nothing; QGIS's traceback is on stderr.
    assert listed == {algorithm.id() for algorithm in registered}, listing.stderr

    output = tmp_path / "samples.gpkg"
    dem = plugins / PLUGIN / "resources" / "sample_dem" / "landlab_srtm_frontrange_CO.tif"
    qgis_process("run", "demsimplifier:sampledem", "--", f"INPUT={dem}", "BAND=1", "STRIDE=16", f"OUTPUT={output}")
    # 144 x 240 cells, no nodata: rows 0, 16, ..., 128 and the last, 143; columns 0, ..., 224 and 239.
    assert ogr.Open(str(output)).GetLayer(0).GetFeatureCount() == 10 * 16

    copy = (plugins / PLUGIN).resolve()
    sources = {
        Path("/", path.parent.relative_to(bytecode), path.name.split(".")[0] + ".py")
        for path in bytecode.rglob("*.pyc")
    }
    assert copy / "plugin" / "sample_dem.py" in sources and copy / "core" / "sampling.py" in sources
    reaching_back = [
        source
        for source in sources
        if (PLUGIN in source.parts or REPO in source.parents) and copy not in source.parents
    ]
    assert not reaching_back, reaching_back
