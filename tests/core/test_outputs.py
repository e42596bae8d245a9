"""Outputs that are never lost: staged beside the destination, moved into place together, locked,
checked (a full disk is an error, not a truncated file), and given the user's umask."""

import errno
import os
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from immutable_files import immutable
from osgeo import gdal

import dem_simplifier
from dem_simplifier.core.errors import OutputError
from dem_simplifier.core.outputs import OutputSet, atomic_path, write_geotiff
from dem_simplifier.core.tin.mesh2dm import write_2dm

GEOTRANSFORM = (0.0, 1.0, 0.0, 0.0, 0.0, -1.0)
PACKAGE_PARENT = str(Path(dem_simplifier.__path__[0]).parent)


def old_file(path, content=b"the good old result\n"):
    path.write_bytes(content)
    return content


def test_outputs_move_into_place_together_and_only_at_commit(tmp_path):
    first, second = tmp_path / "a.txt", tmp_path / "b.txt"
    old = old_file(first)
    with OutputSet() as outputs:
        for path in (first, second):
            Path(outputs.stage(path)).write_text(f"new {path.name}")
        assert first.read_bytes() == old and not second.exists()
    assert first.read_text() == "new a.txt" and second.read_text() == "new b.txt"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]  # no temporary, no lock left


@pytest.mark.parametrize("failure", [RuntimeError, KeyboardInterrupt])
def test_a_failure_of_a_later_output_leaves_every_destination_as_it_was(tmp_path, failure):
    first = tmp_path / "a.txt"
    old = old_file(first)
    with pytest.raises(failure):
        with OutputSet() as outputs:
            Path(outputs.stage(first)).write_text("new")
            Path(outputs.stage(tmp_path / "b.txt")).write_text("half")
            raise failure()
    assert first.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_a_missing_folder_is_refused_before_anything_moves(tmp_path):
    first = tmp_path / "a.txt"
    old = old_file(first)
    with pytest.raises(OutputError, match="does not exist: create it"):
        with OutputSet() as outputs:
            Path(outputs.stage(first)).write_text("new")
            outputs.stage(tmp_path / "missing" / "b.txt")
    assert first.read_bytes() == old and [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_an_output_that_was_not_written_fails_the_commit(tmp_path):
    first = tmp_path / "a.txt"
    old = old_file(first)
    with pytest.raises(OutputError, match="was not written"):
        with OutputSet() as outputs:
            Path(outputs.stage(first)).write_text("new")
            outputs.stage(tmp_path / "b.txt")
    assert first.read_bytes() == old


def test_a_second_writer_of_the_same_file_is_refused_and_the_first_completes(tmp_path):
    path = tmp_path / "tin.gpkg"
    with OutputSet() as first:
        Path(first.stage(path)).write_text("first")
        with pytest.raises(OutputError, match="another run is writing .*tin.gpkg: wait for it"):
            with OutputSet() as second:
                second.stage(path)
    assert path.read_text() == "first"
    with OutputSet() as third:  # the lock went with the first run
        Path(third.stage(path)).write_text("third")
    assert path.read_text() == "third"


def test_two_outputs_of_one_run_cannot_write_one_file(tmp_path):
    outputs = OutputSet()
    outputs.stage(tmp_path / "t.txt")
    with pytest.raises(OutputError, match="two outputs of this run write"):
        outputs.stage(tmp_path / "." / "t.txt")
    outputs.abort()
    assert list(tmp_path.iterdir()) == []


def test_a_symlinked_destination_replaces_the_file_it_points_to(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "t.txt"
    old_file(target)
    (tmp_path / "link.txt").symlink_to(target)
    with atomic_path(tmp_path / "link.txt") as temporary:
        Path(temporary).write_text("new")
    assert (tmp_path / "link.txt").is_symlink() and target.read_text() == "new"


def test_a_killed_run_leaves_the_old_file_and_the_next_run_removes_its_remains(tmp_path):
    path = tmp_path / "t.txt"
    old = old_file(path)
    script = (
        "import os, sys; from pathlib import Path; from dem_simplifier.core.outputs import OutputSet\n"
        "outputs = OutputSet(); Path(outputs.stage(sys.argv[1])).write_text('partial'); os.kill(os.getpid(), 9)\n"
    )
    subprocess.run([sys.executable, "-c", script, str(path)], env=dict(os.environ, PYTHONPATH=PACKAGE_PARENT))
    assert path.read_bytes() == old
    assert any(p.name.endswith(".tmp") for p in tmp_path.iterdir())  # what the kill left
    with atomic_path(path) as temporary:
        Path(temporary).write_text("new")
    assert [p.name for p in tmp_path.iterdir()] == ["t.txt"] and path.read_text() == "new"


def test_a_protected_destination_is_refused_before_the_work(tmp_path):
    path = tmp_path / "t.txt"
    old = old_file(path)
    with immutable(path), pytest.raises(OutputError, match="protected"), OutputSet() as outputs:
        outputs.stage(path)
    assert path.read_bytes() == old


def write_in_a_full_disk(writer, path, limit=64 << 10):
    """Run ``writer`` (Python source using ``path``) in a process whose files cannot grow past
    ``limit`` bytes, as on a full disk: SIGXFSZ ignored, so writes fail with EFBIG."""

    def full_disk():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run(
        [sys.executable, "-c", writer, str(path)],
        env=dict(os.environ, PYTHONPATH=PACKAGE_PARENT),
        preexec_fn=full_disk,
        capture_output=True,
        text=True,
    )


def test_a_geotiff_on_a_full_disk_raises_and_leaves_the_old_file(tmp_path):
    path = tmp_path / "dem.tif"
    write_geotiff(path, np.arange(100.0).reshape(10, 10), GEOTRANSFORM)
    old = path.read_bytes()
    completed = write_in_a_full_disk(
        "import sys, numpy as np\n"
        "from dem_simplifier.core.outputs import write_geotiff\n"
        "rng = np.random.default_rng(0)\n"
        "try:\n"
        "    write_geotiff(sys.argv[1], rng.normal(size=(600, 600)), (0, 1, 0, 0, 0, -1))\n"
        "except ValueError as error:\n"
        "    print(error); sys.exit(3)\n",
        path,
    )
    assert completed.returncode == 3, completed.stderr
    assert "cannot write" in completed.stdout and "space" in completed.stdout
    assert path.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == ["dem.tif"]


def test_a_2dm_mesh_on_a_full_disk_raises_and_leaves_the_old_file(tmp_path):
    path = tmp_path / "tin.2dm"
    old = old_file(path)
    completed = write_in_a_full_disk(
        "import sys, numpy as np\n"
        "from dem_simplifier.core.tin.mesh2dm import write_2dm\n"
        "try:\n"
        "    write_2dm(sys.argv[1], np.random.default_rng(0).normal(size=(30_000, 3)), np.zeros((30_000, 3), int))\n"
        "except ValueError as error:\n"
        "    print(error); sys.exit(3)\n",
        path,
    )
    assert completed.returncode == 3, completed.stderr
    assert "full" in completed.stdout
    assert path.read_bytes() == old and [p.name for p in tmp_path.iterdir()] == ["tin.2dm"]


def test_write_geotiff_refuses_another_format_s_extension(tmp_path):
    with pytest.raises(ValueError, match=r"give it the extension \.tif"):
        write_geotiff(tmp_path / "o.asc", np.zeros((3, 3)), GEOTRANSFORM)
    assert list(tmp_path.iterdir()) == []


def test_a_read_only_folder_is_a_clear_error(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        if os.access(folder, os.W_OK):
            pytest.skip("the user writes in read-only folders (root)")
        with pytest.raises(OutputError, match="cannot write .*permission denied"):
            write_geotiff(folder / "o.tif", np.zeros((3, 3)), GEOTRANSFORM)
    finally:
        folder.chmod(0o755)


@pytest.mark.parametrize("umask", [0o022, 0o002])
def test_outputs_get_the_user_s_umask(tmp_path, umask):
    previous = os.umask(umask)
    try:
        write_2dm(tmp_path / "tin.2dm", np.zeros((3, 3)), np.array([[0, 1, 2]]))
        write_geotiff(tmp_path / "dem.tif", np.zeros((3, 3)), GEOTRANSFORM)
    finally:
        os.umask(previous)
    for name in ("tin.2dm", "dem.tif"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~umask
    assert gdal.Open(str(tmp_path / "dem.tif")).RasterXSize == 3


def test_what_belonged_to_the_old_file_goes_with_it(tmp_path):
    path = tmp_path / "dem.tif"
    write_geotiff(path, np.zeros((3, 3)), GEOTRANSFORM)
    (tmp_path / "dem.tif.aux.xml").write_text("<PAMDataset>the old file's statistics</PAMDataset>")
    (tmp_path / "dem.tif.ovr").write_bytes(b"the old file's overviews")
    write_geotiff(path, np.ones((3, 3)), GEOTRANSFORM)
    assert [p.name for p in tmp_path.iterdir()] == ["dem.tif"]
    dataset = gdal.Open(str(path))
    assert dataset.GetRasterBand(1).ComputeRasterMinMax() == (1.0, 1.0)


def test_companions_by_format():
    from dem_simplifier.core.outputs import companions

    assert companions("/x/tin.gpkg") == ["tin.gpkg-journal", "tin.gpkg-wal", "tin.gpkg-shm"]
    assert {"tin.dbf", "tin.shx", "tin.qix"} <= set(companions("tin.shp"))
    assert companions("dem.tif")[0] == "dem.tif.aux.xml"


@pytest.mark.parametrize("staged", [False, True])
def test_a_failed_write_names_its_output_and_leaves_the_old_file(tmp_path, staged):
    # A write's OSError (a full disk) carries no file name: atomic_path names the output it was for.
    path = tmp_path / "mesh.obj"
    path.write_text("old")
    with pytest.raises(OutputError, match=r"cannot write .*mesh\.obj: the disk .* is full: free space in "):
        with OutputSet() as outputs, atomic_path(path, outputs if staged else None) as temporary:
            with open(temporary, "w") as file:
                file.write("new")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert path.read_text() == "old"


def folder_content(folder):
    """Every file under ``folder`` by relative path, with its text."""
    return {str(p.relative_to(folder)): p.read_text() for p in sorted(Path(folder).rglob("*")) if p.is_file()}


def write_folder(folder, version):
    """A folder output of two files, one in a subfolder; the old one has a file the new lacks."""
    (Path(folder) / "sub").mkdir(parents=True, exist_ok=True)
    (Path(folder) / "sub" / "data.txt").write_text(f"{version} data")
    (Path(folder) / f"only_{version}.txt").write_text(version)


def test_a_folder_output_replaces_the_old_folder_whole(tmp_path):
    from dem_simplifier.core.outputs import atomic_folder

    destination = tmp_path / "out"
    write_folder(destination, "old")
    with atomic_folder(destination) as staged:
        write_folder(staged.path, "new")
        (Path(staged.folder) / "scratch").mkdir()  # the writer's work files, beside the output
        (Path(staged.folder) / "scratch" / "level.tif").write_text("work")
        assert folder_content(destination) == {"only_old.txt": "old", "sub/data.txt": "old data"}
    assert folder_content(destination) == {"only_new.txt": "new", "sub/data.txt": "new data"}
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no private folder, old folder, scratch or lock


def test_a_failed_folder_output_leaves_the_old_folder(tmp_path):
    from dem_simplifier.core.outputs import atomic_folder

    destination = tmp_path / "out"
    write_folder(destination, "old")
    with pytest.raises(RuntimeError), atomic_folder(destination) as staged:
        write_folder(staged.path, "new")
        raise RuntimeError("the writer failed")
    assert folder_content(destination) == {"only_old.txt": "old", "sub/data.txt": "old data"}
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_folder_output_is_refused_on_a_file_or_a_folder_it_would_not_replace(tmp_path):
    from dem_simplifier.core.outputs import atomic_folder

    (tmp_path / "file").write_text("mine")
    with pytest.raises(OutputError, match="file: it is a file, not a folder"), atomic_folder(tmp_path / "file"):
        pass

    def only_outputs(folder):
        if not (Path(folder) / "only_old.txt").exists():
            raise OutputError(f"{folder} holds other files")

    write_folder(tmp_path / "out", "old")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "n.txt").write_text("mine")
    with pytest.raises(OutputError, match="notes holds other files"), atomic_folder(tmp_path / "notes", only_outputs):
        pass
    with atomic_folder(tmp_path / "out", only_outputs) as staged:
        write_folder(staged.path, "new")
    assert (tmp_path / "notes" / "n.txt").read_text() == "mine"
    assert folder_content(tmp_path / "out") == {"only_new.txt": "new", "sub/data.txt": "new data"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "notes", "out"]


def test_a_second_writer_of_the_same_folder_is_refused(tmp_path):
    from dem_simplifier.core.outputs import atomic_folder

    with atomic_folder(tmp_path / "out") as first:
        write_folder(first.path, "first")
        with pytest.raises(OutputError, match="another run is writing .*out: wait"), atomic_folder(tmp_path / "out"):
            pass
    assert folder_content(tmp_path / "out") == {"only_first.txt": "first", "sub/data.txt": "first data"}


class Killed(BaseException):
    """A kill -9, which no cleanup sees."""


# The moments a run writing a folder output can be killed at, and the folder the destination holds then.
WRITING = "while writing"
MARKED = "after the publishing marker, before the old folder moves aside"
ASIDE = "after the old folder moved aside, before the new one moves in"
MOVED_IN = "after the new folder moved in, before the private folder is removed"
KILL_MOMENTS = {WRITING: "old", MARKED: "old", ASIDE: None, MOVED_IN: "new"}


def killed_folder_output(monkeypatch, destination, moment):
    """Leave what a run writing the folder ``destination`` killed at ``moment`` leaves: its private
    folder as it was then (with a scratch folder) and its lock file, which the kernel unlocks."""
    from dem_simplifier.core import outputs

    replace, rmtree = os.replace, shutil.rmtree

    def dying_replace(source, target):
        if str(destination) == os.fspath({MARKED: source, ASIDE: target}.get(moment, "")):
            raise Killed()
        replace(source, target)

    def dying_rmtree(path, *args, **kwargs):
        if moment == MOVED_IN and os.fspath(path).endswith(".tmp"):
            raise Killed()
        rmtree(path, *args, **kwargs)

    def kernel_unlocks(self):
        for descriptor, _ in self._locks.values():
            os.close(descriptor)
        self._locks = {}

    with monkeypatch.context() as patch, pytest.raises(Killed):
        patch.setattr(outputs.OutputSet, "abort", kernel_unlocks)
        patch.setattr(os, "replace", dying_replace)
        patch.setattr(shutil, "rmtree", dying_rmtree)
        with outputs.atomic_folder(destination) as staged:
            write_folder(staged.path, "new")
            (Path(staged.folder) / "scratch").mkdir()
            if moment == WRITING:
                raise Killed()


@pytest.mark.parametrize("moment", list(KILL_MOMENTS))
@pytest.mark.parametrize("next_run", ["cancelled", "successful"])
def test_a_run_killed_at_any_moment_leaves_the_old_or_the_new_folder_to_the_next_run(
    tmp_path, monkeypatch, moment, next_run
):
    from dem_simplifier.core.outputs import OutputSet

    destination = tmp_path / "out"
    write_folder(destination, "old")
    killed_folder_output(monkeypatch, destination, moment)
    left = KILL_MOMENTS[moment]
    if left is None:
        assert not destination.exists()
    else:
        assert folder_content(destination) == {f"only_{left}.txt": left, "sub/data.txt": f"{left} data"}
    assert len(list(tmp_path.iterdir())) > 1  # what the kill left: the private folder, the lock file
    outputs = OutputSet()
    staged = outputs.stage_folder(destination)  # the next run locks the destination
    if next_run == "cancelled":
        outputs.abort()
        expected = "old" if moment == WRITING else "new"
    else:
        write_folder(staged.path, "third")
        outputs.commit()
        expected = "third"
    assert folder_content(destination) == {f"only_{expected}.txt": expected, "sub/data.txt": f"{expected} data"}
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
