"""Writing result files so that nothing is ever lost: the outputs of a run appear whole and
together, or not at all.

An :class:`OutputSet` holds the outputs of one run.  Each is written into a private folder made
beside its destination, under the destination's own file name (so that what a format names after
the file, a GeoPackage's layer or a shapefile's sidecars, is named as it will be), and moved into
place only once every output of the run is complete, checked and flushed to disk.  An output may
be a folder (:func:`atomic_folder`), replaced whole.  If anything fails, is cancelled or
interrupted, the private folders are removed and every destination holds what it held before;
after a kill, the next run writing the same destination removes what is left, or, when the run
was killed while moving its files into place (a shapefile's several cannot move in one step, nor
a folder over another), finishes the move.  Meanwhile each destination is locked (an advisory
lock on a hidden ``.<name>.lock`` file beside it), so that a second run writing the same file
fails at once with a clear message instead of replacing the first's file under it.  This is
``rsync``'s and ``git``'s discipline: write a temporary, then rename it, which POSIX makes atomic
within a folder.
"""

import ctypes
import errno
import os
import re
import shutil
import sys
import tempfile
from contextlib import contextmanager

import numpy as np

from .errors import OutputError
from .sampling import gdal_call

# The suffix of the private folders in which outputs are written: ".<name>.<8 characters>.tmp".
_STAGING_SUFFIX = ".tmp"
# The file a private folder holds while its files are moved into place: the old file's companions to remove.
_PUBLISHING = ".publishing"
# Where a folder output's old folder goes, inside the private folder, while the new one moves in.
_REPLACED = ".replaced"
# The files beside a shapefile that describe it (OGR's and ESRI's).
_SHAPEFILE_SIDECARS = (".shx", ".dbf", ".prj", ".cpg", ".qix", ".sbn", ".sbx", ".qpj", ".shp.xml", ".fix", ".atx")
# The file extensions write_geotiff writes; another one would name a format it does not write.
GEOTIFF_EXTENSIONS = (".tif", ".tiff")

if sys.platform == "win32":
    import msvcrt
else:
    import fcntl


class OutputSet:
    """The outputs of one run, moved into place together when the run succeeds.

    Use it as a context manager: the block stages outputs with :meth:`stage` (or, for a
    layer added to an existing file, :meth:`lock` and :meth:`add`) and writes them; when the
    block ends without an exception, every output is checked, flushed and moved into place
    (:meth:`commit`); when it raises (a failure, a cancel, ``KeyboardInterrupt``), every temporary
    is removed and every destination is left untouched (:meth:`abort`).

    Raises
    ------
    OutputError
        From :meth:`stage` or :meth:`lock` for a destination that cannot be written (its folder is
        missing or read-only, it is a folder, it cannot be replaced), that another run is writing,
        or that another output of this run writes too; from :meth:`commit` for an output that
        fails its check (e.g. on a full disk).
    """

    def __init__(self):
        self._entries = []
        self._locks = {}  # resolved destination -> (descriptor, lock file)
        self._claims = {}  # resolved destination -> whole file (None) or set of layer names

    def lock(self, path, layer=None):
        """Lock the destination ``path`` for this run and return it resolved (symlinks followed).

        ``layer`` claims one layer of an existing multi-layer file, so that several outputs of
        the run may add different layers to it; without it the whole file is claimed.

        Raises
        ------
        OutputError
            When another run holds the lock, when an output of this run claimed the same file
            (or layer) already, or when the file cannot be written (see the class).
        """
        return self._lock(path, layer, _check_destination)

    def _lock(self, path, layer, check_destination):
        destination = os.path.realpath(os.fspath(path))
        claim = self._claims.get(destination, set())
        if claim is None or (layer is None and claim) or layer in claim:
            what = f"the layer {layer!r} of {destination}" if layer is not None and claim else destination
            raise OutputError(f"two outputs of this run write {what}: give each output its own file or layer")
        check_destination(destination)
        if destination not in self._locks:
            self._locks[destination] = _acquire_lock(destination)
            _remove_stale_staging(destination)
        self._claims[destination] = None if layer is None else claim | {layer}
        return destination

    def stage(self, path, check=None, companions=()):
        """A temporary path for the output ``path``, moved to ``path`` at :meth:`commit`.

        The temporary has ``path``'s file name, in a new private folder beside it; it does not
        exist yet.  Every file the writer puts in that folder (sidecars too) moves with it.

        Parameters
        ----------
        path : str or os.PathLike
            The destination.
        check : callable(str), optional
            Called with the temporary path at :meth:`commit`, before anything is moved: raises
            (:class:`~.errors.OutputError`, ``OSError``) when the written file is not complete.
        companions : sequence of str, optional
            Names of the files that belong to the old file at ``path`` and would be wrong beside
            the new one (a database's journals, a shapefile's index, a raster's statistics):
            removed at :meth:`commit`, just before the new file moves in, unless the writer made
            new ones.  :func:`companions` lists them by format.
        """
        destination = self.lock(path)
        try:
            entry = _StagedFile(destination, check, companions)
        except OSError as error:
            raise output_error(destination, error) from None
        self._entries.append(entry)
        return entry.path

    def stage_folder(self, path, replaces=None):
        """A new, empty folder in which to write the folder output ``path``, moved to ``path`` at
        :meth:`commit`, replacing whatever folder is there whole.

        Returns the staged output: its ``path`` is the folder to fill, named as ``path``, in a
        new private folder beside it, its ``folder`` that private folder, where the writer may
        keep scratch files beside ``path`` (removed at :meth:`commit` before anything moves, and
        with the private folder on a failure or, after a kill, by the next run).

        Parameters
        ----------
        path : str or os.PathLike
            The destination folder: missing, empty, or one ``replaces`` accepts.
        replaces : callable(str), optional
            Called with the destination when it is a folder that holds files, before anything is
            written: raises :class:`~.errors.OutputError` when they are not an output of this kind
            (a user's files), which would be lost.  Without it, any folder is replaced.
        """
        destination = self._lock(path, None, lambda destination: _check_folder_destination(destination, replaces))
        try:
            entry = _StagedFolder(destination)
        except OSError as error:
            raise output_error(destination, error) from None
        self._entries.append(entry)
        return entry

    def staged(self, path):
        """The temporary path of the output ``path`` staged with :meth:`stage`, or None: a file
        written beside it (a sidecar, such as a style) moves into place with it."""
        destination = os.path.realpath(os.fspath(path))
        return next(
            (
                entry.path
                for entry in self._entries
                if isinstance(entry, _StagedFile) and entry.destination == destination
            ),
            None,
        )

    def add(self, entry):
        """Add an output that is published its own way, e.g. the transaction that adds layers to an
        existing GeoPackage: an object with ``destination``, ``check()``, ``publish()`` and
        ``discard()``, whose destination was :meth:`lock` ed."""
        self._entries.append(entry)

    def added(self, path, kind):
        """The output of the class ``kind`` that :meth:`add` added for the destination ``path``, or None."""
        destination = os.path.realpath(os.fspath(path))
        return next(
            (entry for entry in self._entries if isinstance(entry, kind) and entry.destination == destination), None
        )

    def commit(self):
        """Check and flush every output, then move each into place; on any failure, remove every
        temporary not yet moved and raise."""
        try:
            for entry in self._entries:
                try:
                    entry.check()
                except OSError as error:
                    raise output_error(entry.destination, error) from None
            for published, entry in enumerate(self._entries):
                try:
                    entry.publish()
                except OSError as error:
                    done = [e.destination for e in self._entries[:published]]
                    raise output_error(
                        entry.destination, error, f" ({', '.join(done)} already replaced)" if done else ""
                    ) from None
            for folder in {os.path.dirname(entry.destination) for entry in self._entries}:
                _sync_folder(folder)
            self._entries = []
        finally:
            self.abort()

    def abort(self):
        """Remove every temporary not yet moved and release the locks."""
        entries, self._entries = self._entries, []
        for entry in reversed(entries):
            entry.discard()
        locks, self._locks = self._locks, {}
        for descriptor, lock_path in locks.values():
            _release_lock(descriptor, lock_path)
        self._claims = {}

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        if kind is None:
            self.commit()
        else:
            self.abort()
        return False


class _StagedFile:
    """An output written in a private folder beside its destination (see :meth:`OutputSet.stage`)."""

    def __init__(self, destination, check, companions):
        folder, name = os.path.split(destination)
        self.destination, self.companions = destination, companions
        self.folder = tempfile.mkdtemp(prefix=f".{name}.", suffix=_STAGING_SUFFIX, dir=folder)
        self.path = os.path.join(self.folder, name)
        self._check = check

    def check(self):
        if not os.path.isfile(self.path):
            raise OutputError(f"{self.destination} was not written: the run ended before its writer finished")
        if self._check is not None:
            self._check(self.path)
        for name in os.listdir(self.folder):
            _sync_file(os.path.join(self.folder, name))

    def publish(self):
        # From the marker on the output is committed: a run killed while moving its files (a
        # shapefile's several) has the move finished by the next one (_remove_stale_staging).
        with open(os.path.join(self.folder, _PUBLISHING), "w", encoding="utf-8") as marker:
            marker.write("\n".join(sorted(set(self.companions) - set(os.listdir(self.folder)))))
        _finish_publishing(self.folder, self.destination)

    def discard(self):
        shutil.rmtree(self.folder, ignore_errors=True)


class _StagedFolder(_StagedFile):
    """A folder output written in a private folder beside its destination (see
    :meth:`OutputSet.stage_folder`); published as a file is, with no companions."""

    def __init__(self, destination):
        super().__init__(destination, check=None, companions=())
        os.mkdir(self.path)

    def check(self):
        if not os.path.isdir(self.path):
            raise OutputError(f"{self.destination} was not written: the run ended before its writer finished")
        for entry in os.scandir(self.folder):  # the writer's scratch files, which are not published
            if entry.path == self.path:
                continue
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
        _sync_tree(self.path)


@contextmanager
def atomic_folder(path, replaces=None):
    """A new, empty folder in which to write the folder output ``path``, moved into place, over
    whatever folder is there, when the block succeeds (see :meth:`OutputSet.stage_folder` for the
    object yielded, and ``replaces``).

    If the block raises, the folder is removed and ``path`` is left untouched; if the run is
    killed at any moment, ``path`` holds either the old folder or the new one once the next run
    writing it has locked it.

    Raises
    ------
    OutputError
        When ``path`` cannot be written (its parent folder is missing or read-only, it is a file,
        ``replaces`` refuses it), another run is writing it, or the new folder cannot be moved in.
    """
    with OutputSet() as own:
        yield own.stage_folder(path, replaces)


@contextmanager
def atomic_path(path, outputs=None, check=None, companions=()):
    """A temporary path for the output ``path``: staged in ``outputs`` (moved into place when that
    :class:`OutputSet` commits), or, by default, moved into place when the block succeeds.

    The block writes the temporary file, which does not exist on entry; if the block raises, the
    temporary is removed and ``path`` is left untouched.  ``check`` and ``companions`` are as
    for :meth:`OutputSet.stage`.

    Raises
    ------
    OutputError
        When writing the temporary fails with an ``OSError`` (a full disk, say), naming ``path``
        (the error of a write says no file name).
    """
    try:
        if outputs is not None:
            yield outputs.stage(path, check, companions)
            return
        with OutputSet() as own:
            yield own.stage(path, check, companions)
    except OSError as error:
        raise output_error(path, error) from error


def companions(path):
    """The names of the files beside ``path`` that belong to it, by its format (see
    :meth:`OutputSet.stage`): SQLite's journals of a GeoPackage, a shapefile's sidecars, the
    statistics and overviews GDAL keeps beside any raster."""
    name = os.path.basename(os.fspath(path))
    stem, extension = os.path.splitext(name)
    extension = extension.lower()
    if extension in (".gpkg", ".sqlite", ".db"):
        return [f"{name}{suffix}" for suffix in ("-journal", "-wal", "-shm")]
    if extension == ".shp":
        return [f"{stem}{suffix}" for suffix in _SHAPEFILE_SIDECARS]
    return [f"{name}{suffix}" for suffix in (".aux.xml", ".ovr", ".msk")]


def output_error(path, error, detail=""):
    """The :class:`OutputError` that says what the ``OSError`` ``error`` means for the output
    ``path`` and what to do about it."""
    folder = os.path.dirname(os.path.abspath(path))
    code = error.errno
    if code in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
        reason = f"the disk (or the quota, or the file size limit) is full: free space in {folder} or write elsewhere"
    elif code == errno.EROFS:
        reason = f"the folder {folder} is on a read-only file system: choose another folder"
    elif code in (errno.EACCES, errno.EPERM):
        reason = (
            f"permission denied ({error.strerror}): choose a folder you may write in, or a file that may be replaced"
        )
    elif code in (errno.ENOENT, errno.ENOTDIR) and os.path.exists(folder) and not os.path.isdir(folder):
        reason = f"{folder} is a file, not a folder: choose an output inside a folder"
    elif code == errno.ENOENT and not os.path.isdir(folder):
        reason = f"the folder {folder} does not exist: create it or choose another output"
    else:
        reason = f"{error.strerror or error}: check the folder and the disk"
    return OutputError(f"cannot write {path}{detail}: {reason}; whatever it held before is left as it was")


def _check_destination(destination):
    """Refuse a destination that cannot be written before any work is spent on it."""
    folder = os.path.dirname(destination)
    if not os.path.isdir(folder):
        raise output_error(destination, OSError(errno.ENOENT, os.strerror(errno.ENOENT)))
    if os.path.isdir(destination):
        raise OutputError(f"cannot write {destination}: it is a folder; give a file name")
    if os.path.exists(destination) and not os.path.isfile(destination):
        raise OutputError(f"cannot write {destination}: it is not a regular file; give another name")
    if os.path.isfile(destination):
        try:  # an immutable or append-only file refuses this, and would refuse the final rename
            os.close(os.open(destination, os.O_WRONLY | getattr(os, "O_NONBLOCK", 0)))
        except OSError as error:
            if error.errno == errno.EPERM:
                raise OutputError(
                    f"cannot replace {destination}: the file is protected (immutable or append-only); "
                    "lift the protection or choose another output"
                ) from None


def _check_folder_destination(destination, replaces):
    """Refuse a folder output that cannot be written, or whose files ``replaces`` would not have replaced."""
    parent = os.path.dirname(destination)
    if not os.path.isdir(parent):
        raise output_error(destination, OSError(errno.ENOENT, os.strerror(errno.ENOENT)))
    if os.path.exists(destination) and not os.path.isdir(destination):
        raise OutputError(f"cannot write {destination}: it is a file, not a folder; give a folder")
    if replaces is not None and os.path.isdir(destination) and os.listdir(destination):
        replaces(destination)


def _acquire_lock(destination):
    """An exclusive, non-blocking lock on the hidden lock file of ``destination``.

    The lock file is removed on release; a run that opened the file just before its removal finds,
    once it holds the lock, that the name now points elsewhere, and tries again.
    """
    folder, name = os.path.split(destination)
    lock_path = os.path.join(folder, f".{name}.lock")
    while True:
        try:
            descriptor = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as error:
            raise output_error(destination, error) from None
        try:
            if sys.platform == "win32":
                msvcrt.locking(descriptor, msvcrt.LK_NBLCK, 1)
            else:
                fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(descriptor)
            raise OutputError(
                f"another run is writing {destination}: wait for it to finish or choose another output"
            ) from None
        try:
            if os.path.samestat(os.fstat(descriptor), os.stat(lock_path)):
                return descriptor, lock_path
        except FileNotFoundError:
            pass
        os.close(descriptor)


def _release_lock(descriptor, lock_path):
    try:
        os.unlink(lock_path)  # while locked, so that no other run holds a lock on a removed file
    except OSError:
        pass  # Windows keeps an open file; the next run reuses it
    os.close(descriptor)


def _finish_publishing(staging, destination):
    """Move the files of the private folder ``staging`` to ``destination``'s folder: first remove
    the old file's companions that its marker lists, then move the sidecars, the output itself
    last (a folder output moves the old folder into ``staging`` first: no rename replaces a folder
    that holds files); then remove ``staging``, with that old folder.  Run again on what a killed
    run left, it finishes the move."""
    folder, name = os.path.split(destination)
    marker = os.path.join(staging, _PUBLISHING)
    with open(marker, encoding="utf-8") as listed:
        for companion in filter(None, listed.read().split("\n")):
            if os.path.isfile(os.path.join(folder, companion)):
                os.unlink(os.path.join(folder, companion))
    names = sorted(
        (entry for entry in os.listdir(staging) if entry not in (_PUBLISHING, _REPLACED)),
        key=lambda entry: entry == name,
    )
    replaced = os.path.join(staging, _REPLACED)
    for entry in names:
        source, target = os.path.join(staging, entry), os.path.join(folder, entry)
        moved_aside = os.path.isdir(source) and os.path.isdir(target)
        if moved_aside:
            os.replace(target, replaced)
        try:
            os.replace(source, target)
        except OSError:
            if moved_aside:
                os.replace(replaced, target)
            raise
    # The output is in place: what cannot be removed of the rest (the old folder) the next run removes.
    shutil.rmtree(staging, ignore_errors=True)


def _remove_stale_staging(destination):
    """Remove the private folders that a killed run left for ``destination`` (the lock is held,
    so no run is writing them), or finish moving one into place that the run had committed."""
    folder, name = os.path.split(destination)
    stale = re.compile(rf"\.{re.escape(name)}\.[A-Za-z0-9_]{{8}}{re.escape(_STAGING_SUFFIX)}")
    for entry in os.listdir(folder):
        staging = os.path.join(folder, entry)
        if not (stale.fullmatch(entry) and os.path.isdir(staging)):
            continue
        if os.path.isfile(os.path.join(staging, _PUBLISHING)):
            try:
                _finish_publishing(staging, destination)
                continue
            except OSError:  # cannot be finished: what is left of it goes
                pass
        shutil.rmtree(staging, ignore_errors=True)


def _sync_file(path):
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def _sync_tree(folder):
    """Flush every file and folder under ``folder`` to disk: on Linux one ``syncfs(2)`` of its
    file system (an fsync a file costs ~4 ms, minutes for a terrain pyramid's 50 000 tiles), else
    an fsync of each."""
    if _sync_file_system(folder):
        return
    for parent, _, files in os.walk(folder):
        for name in files:
            _sync_file(os.path.join(parent, name))
        _sync_folder(parent)


def _sync_file_system(folder):
    """``syncfs(2)`` the file system holding ``folder``: True once done, False where there is no
    syncfs (not Linux, or a C library without it)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        syncfs = ctypes.CDLL(None, use_errno=True).syncfs
    except (OSError, AttributeError):
        return False
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        if syncfs(descriptor) != 0:
            code = ctypes.get_errno()
            if code == errno.ENOSYS:
                return False
            raise OSError(code, os.strerror(code), folder)  # a write-back failed (EIO, ENOSPC)
    finally:
        os.close(descriptor)
    return True


def _sync_folder(folder):
    """Make the renames in ``folder`` durable (where folders can be opened: not on Windows)."""
    try:
        descriptor = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass  # some file systems do not sync folders
    finally:
        os.close(descriptor)


def refuse_overlapping_outputs(inputs, outputs):
    """Refuse outputs that would overwrite an input, or each other.

    Parameters
    ----------
    inputs, outputs : list of (file, layer or None, description)
        Files as given (they are compared with symlinks resolved); a layer of None stands for
        the whole file (for an input, the file's layer QGIS opens).  Adding a layer of another
        name to a GeoPackage that holds an input, or another output's layer, is allowed; writing
        the whole file, or the same layer, is not.

    Raises
    ------
    OutputError
        Naming the two parameters and the file.
    """
    seen = [(os.path.realpath(file), layer, description, True) for file, layer, description in inputs]
    for file, layer, description in outputs:
        resolved = os.path.realpath(file)
        for other, other_layer, other_description, is_input in seen:
            # A layer added beside an input's leaves it alone; a layer beside an output's file does not.
            if other == resolved and not is_input and not os.path.exists(resolved):
                raise OutputError(
                    f"{other_description} and {description} both write into {file}, which does not exist yet: "
                    "give each its own file, or write one of them first and add the other's layer in a second run"
                )
            if other == resolved and (layer is None or layer == other_layer or (other_layer is None and not is_input)):
                if is_input:
                    raise OutputError(
                        f"{description} ({file}) would overwrite the input {other_description}: choose another file"
                    )
                raise OutputError(f"{other_description} and {description} both write {file}: give each its own file")
        seen.append((resolved, layer, description, False))


def check_geotiff_path(path):
    """Refuse, before any work, a raster output whose extension names another format than GeoTIFF.

    Raises
    ------
    OutputError
        For an extension other than ``.tif`` or ``.tiff``.
    """
    extension = os.path.splitext(os.fspath(path))[1].lower()
    if extension not in GEOTIFF_EXTENSIONS:
        raise OutputError(
            f"the raster output {path} is written as a GeoTIFF, not as {extension or 'a file without extension'}: "
            "give it the extension .tif (convert it afterwards with Raster > Conversion > Translate)"
        )


def write_geotiff(path, band, geotransform, crs_wkt="", nodata=None, dtype=np.float32, outputs=None):
    """Write one raster band as a tiled, DEFLATE-compressed GeoTIFF, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination ``.tif``.
    band : ndarray, shape (rows, cols)
        Values; NaN cells are written as ``nodata`` when it is given.
    geotransform : sequence of 6 floats
        GDAL geotransform of the grid.
    crs_wkt : str
        The grid's CRS as WKT; empty for none.
    nodata : float, optional
        The band's nodata value.
    dtype : numpy dtype
        float32 or float64.
    outputs : OutputSet, optional
        The run's outputs, to move the file into place with them; by default it is moved into
        place when written.

    Raises
    ------
    OutputError
        For an extension other than ``.tif``, or when GDAL cannot create or write the file (a
        full disk, a read-only folder...): ``path`` is then untouched.
    """
    from osgeo import gdal

    check_geotiff_path(path)
    gdal_type = {np.dtype(np.float32): gdal.GDT_Float32, np.dtype(np.float64): gdal.GDT_Float64}[np.dtype(dtype)]
    values = np.asarray(band, dtype=dtype)
    if nodata is not None:
        values = np.where(np.isnan(values), np.asarray(nodata, dtype=dtype), values)
    rows, cols = values.shape
    with atomic_path(path, outputs, check=_check_raster, companions=companions(path)) as temporary:
        # DEFLATE at its fastest level on every core: twice as fast as level 6 for 3 % more bytes.
        options = [
            "TILED=YES",
            "COMPRESS=DEFLATE",
            "PREDICTOR=3",
            "ZLEVEL=1",
            "NUM_THREADS=ALL_CPUS",
            "BIGTIFF=IF_SAFER",
        ]
        with gdal_failures(path):
            dataset = gdal_call(
                lambda: gdal.GetDriverByName("GTiff").Create(temporary, cols, rows, 1, gdal_type, options),
                what=f"cannot create the GeoTIFF {path}",
            )
            dataset.SetGeoTransform(tuple(geotransform))
            if crs_wkt:
                dataset.SetProjection(crs_wkt)
            raster_band = dataset.GetRasterBand(1)
            if nodata is not None:
                raster_band.SetNoDataValue(float(nodata))
            raster_band.WriteArray(values)
            dataset.FlushCache()
            raster_band = None
            dataset = close_dataset(dataset)  # its last blocks are written now


def close_dataset(dataset):
    """Close the GDAL ``dataset`` and return None, for the caller to drop its last reference.

    GDAL >= 3.8 has ``Close()``, which raises (with GDAL's exceptions on) when the file cannot be
    finished, inside the caller's :func:`gdal_failures`; the destructor would only print it.
    Older GDAL closes the file when the reference is dropped, reporting to the error handler.
    """
    if hasattr(dataset, "Close"):
        dataset.Close()
    return None


@contextmanager
def gdal_failures(path):
    """Raise :class:`~.errors.OutputError` when GDAL reports a failure inside the block (it
    reports write errors, such as a full disk, without failing the call that made them)."""
    from osgeo import gdal

    failures = []

    def collect(kind, number, message):
        if kind >= gdal.CE_Failure:
            failures.append(message)

    gdal.PushErrorHandler(collect)
    try:
        yield
    except RuntimeError as error:  # GDAL's exceptions are on
        failures.append(str(error))
    finally:
        gdal.PopErrorHandler()
    if failures:
        raise OutputError(
            f"cannot write {path}: GDAL reports {failures[0].strip()}; check there is space left in its folder "
            "and that it is writable; whatever it held before is left as it was"
        )


def _check_raster(path):
    """Open the raster just written and read its first and last rows, where a file cut short
    (on a full disk) shows."""
    from osgeo import gdal

    with gdal_failures(path):
        dataset = gdal_call(gdal.Open, path, what=f"the raster {path} just written cannot be read back")
        band = dataset.GetRasterBand(1)
        for row in (0, dataset.RasterYSize - 1):
            if band.ReadRaster(0, row, dataset.RasterXSize, 1) is None:
                raise OutputError(f"the raster {path} just written is incomplete at row {row}")
        band = dataset = None
