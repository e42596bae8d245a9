"""A pyramid run killed (SIGKILL) at any moment leaves the old pyramid or the new one at its folder
once the next run writing that folder has locked it, and nothing else beside it: not the killed
run's private folder, nor its levels' rasters, nor the old pyramid it had moved aside."""

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from sample_dems import FRONT_RANGE

import dem_simplifier
from dem_simplifier.core import outputs
from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.terrain_tiles import write_pyramid

PACKAGE_PARENT = str(Path(dem_simplifier.__path__[0]).parent)
# One level from the DEM (the levels below are ancestors on the ellipsoid): a run of a second.
LEVELS = {"min_zoom": 8, "max_zoom": 8, "workers": 1}
OLD_TOLERANCE, NEW_TOLERANCE = 40.0, 20.0

# The moments of a run writing a pyramid, and the pyramid its folder holds if the run is killed then.
WRITING = "while writing tiles"
MARKED = "after the publishing marker, before the old pyramid moves aside"
ASIDE = "after the old pyramid moved aside, before the new one moves in"
MOVED_IN = "after the new pyramid moved in, before its private folder is removed"
KILL_MOMENTS = {WRITING: "old", MARKED: "old", ASIDE: None, MOVED_IN: "new"}

KILLED_RUN = f"""
import os, shutil, signal, sys
from dem_simplifier.core.terrain_tiles import write_pyramid

dem, destination, tolerance, moment = sys.argv[1], os.path.realpath(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
replace, rmtree = os.replace, shutil.rmtree


def die():
    os.kill(os.getpid(), signal.SIGKILL)


def dying_replace(source, target):
    if destination == os.fspath({{{MARKED!r}: source, {ASIDE!r}: target}}.get(moment, "")):
        die()
    replace(source, target)


def dying_rmtree(path, *args, **kwargs):
    if moment == {MOVED_IN!r} and os.fspath(path).endswith(".tmp"):
        die()
    rmtree(path, *args, **kwargs)


def progress(percent):
    if moment == {WRITING!r} and percent > 50:
        die()


os.replace, shutil.rmtree = dying_replace, dying_rmtree
write_pyramid(dem, destination, tolerance, progress=progress, **{LEVELS!r})
"""


def pyramid_files(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in Path(folder).rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def pyramids(tmp_path_factory):
    """The files of the old pyramid and of the new one, each written by an uninterrupted run."""
    folder = tmp_path_factory.mktemp("pyramids")
    written = {}
    for version, tolerance in (("old", OLD_TOLERANCE), ("new", NEW_TOLERANCE)):
        write_pyramid(FRONT_RANGE, folder / version, tolerance, **LEVELS)
        written[version] = pyramid_files(folder / version)
    assert written["old"] != written["new"] and "layer.json" in written["old"]
    return folder, written


def killed_run(destination, moment):
    """Write the new pyramid into ``destination`` in a process killed at ``moment``."""
    killed = subprocess.run(
        [sys.executable, "-c", KILLED_RUN, str(FRONT_RANGE), str(destination), str(NEW_TOLERANCE), moment],
        env=dict(os.environ, PYTHONPATH=PACKAGE_PARENT),
        capture_output=True,
        text=True,
    )
    assert killed.returncode == -signal.SIGKILL, killed.stderr


@pytest.mark.parametrize("moment", list(KILL_MOMENTS))
def test_a_killed_run_leaves_the_old_or_the_new_pyramid_once_the_next_run_locks_the_folder(tmp_path, pyramids, moment):
    folder, written = pyramids
    destination = tmp_path / "tiles"
    shutil.copytree(folder / "old", destination)
    killed_run(destination, moment)
    left = KILL_MOMENTS[moment]
    if left is None:  # the one moment the folder is missing: the old pyramid is in the private folder
        assert not destination.exists()
    else:
        assert pyramid_files(destination) == written[left]
    assert any(p.name.startswith(".tiles.") and p.name.endswith(".tmp") for p in tmp_path.iterdir())
    with pytest.raises(Cancelled):  # any run writing the folder puts the killed run's right
        write_pyramid(FRONT_RANGE, destination, OLD_TOLERANCE, is_cancelled=lambda: True, **LEVELS)
    assert pyramid_files(destination) == written["old" if moment == WRITING else "new"]
    assert [p.name for p in tmp_path.iterdir()] == ["tiles"]


def test_the_run_after_a_run_killed_while_writing_removes_its_staging_and_levels_rasters(tmp_path, pyramids):
    folder, written = pyramids
    destination = tmp_path / "tiles"
    shutil.copytree(folder / "old", destination)
    killed_run(destination, WRITING)
    (staging,) = [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    levels, pyramid = sorted(p.name for p in staging.iterdir())  # the levels' rasters are inside it
    assert levels.startswith(".levels.") and pyramid == "tiles"
    write_pyramid(FRONT_RANGE, destination, NEW_TOLERANCE, **LEVELS)
    assert pyramid_files(destination) == written["new"]
    assert [p.name for p in tmp_path.iterdir()] == ["tiles"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="syncfs(2) is Linux's")
def test_a_pyramid_is_flushed_by_one_syncfs_not_an_fsync_a_tile(tmp_path, pyramids, monkeypatch):
    """Flushing each tile took ~4 ms, minutes for a large pyramid: on Linux the whole folder is
    flushed by one syncfs of its file system (only the renames' folder is fsynced after it);
    without syncfs every file is fsynced, as before."""
    written = pyramids[1]
    fsynced = []
    fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda descriptor: fsynced.append(descriptor) or fsync(descriptor))
    write_pyramid(FRONT_RANGE, tmp_path / "tiles", NEW_TOLERANCE, **LEVELS)
    assert pyramid_files(tmp_path / "tiles") == written["new"]
    assert len(fsynced) == 1, "the tiles were fsynced one by one"
    fsynced.clear()
    monkeypatch.setattr(outputs, "_sync_file_system", lambda folder: False)
    write_pyramid(FRONT_RANGE, tmp_path / "again", NEW_TOLERANCE, **LEVELS)
    assert len(fsynced) > len(written["new"])
