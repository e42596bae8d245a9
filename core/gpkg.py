"""Fast GeoPackage layers: geometry blobs encoded in numpy, rows inserted in one transaction.

Writing a few hundred thousand triangles feature by feature through a GIS writer costs more than
computing them.  :func:`write_layer` creates the empty layer with GDAL (so its tables, SRS,
R-tree and triggers are exactly what GDAL's GeoPackage driver makes), inserts every row with
:mod:`sqlite3` inside one transaction, a few hundred rows to a statement, and fills the R-tree
spatial index after the rows from the envelopes computed in numpy, with the row-by-row index
triggers set aside meanwhile.  SQLite inserts into an R-tree one entry at a time, with node
splits (tens of microseconds each), so the index is bulk-loaded instead: Sort-Tile-Recursive
packing (Leutenegger, Lopez & Edgington, "STR: a simple and efficient algorithm for R-tree
packing", ICDE 1997), its nodes written straight into the R-tree's shadow tables in SQLite's
node format.  The geometry blobs follow the GeoPackage encoding (OGC 12-128r18, section 2.1.3):
the ``GP`` header with the SRS id and the x, y envelope, then ISO WKB.

Nothing is lost on the way (:mod:`.outputs`): a new file is written beside its destination and
moved into place once complete; a layer added to an existing file is written under a temporary
name and swapped for the old one in a single transaction.  Every SQL identifier is quoted, so a
layer may be called anything GDAL accepts.
"""

import os
import re
import secrets
import sqlite3
from contextlib import closing, contextmanager
from itertools import chain
from pathlib import Path

import numpy as np

from .errors import Cancelled, OutputError
from .outputs import OutputSet, close_dataset, companions, gdal_failures
from .sampling import gdal_call

# Rows inserted between progress reports and cancel polls.
ROWS_PER_BATCH = 1 << 15
# Parameters bound by one INSERT of several rows: SQLite's historical limit, which every build allows.
_PARAMETERS_PER_INSERT = 999

# Header flags: little-endian (bit 0), envelope [minx, maxx, miny, maxy] (code 1 in bits 1-3).
_FLAGS = 0b0000_0011
# ISO WKB geometry types and their OGR names.
_POINT_Z, _POLYGON_Z = 1001, 1003
# The characters GDAL's GeoPackage driver refuses at the start of a layer name.
_SPECIAL_LEADING = "`~!@#$%^&*()+-={}|[]\\:\";'<>?,./"
# A layer added to an existing file is written as "<layer>__staged_<8 hex digits>" until swapped in.
_STAGED_LAYER = "__staged_"
_STALE_LAYER = re.compile(rf"{_STAGED_LAYER}[0-9a-f]{{8}}$")


def _blobs(srs_id, wkb_prefix, coordinates, xs, ys):
    """One GeoPackage geometry blob per row: header, envelope from the ``xs, ys`` columns of
    ``coordinates``, then ``wkb_prefix`` and the row's float64 ``coordinates``."""
    header = np.frombuffer(b"GP\x00" + bytes([_FLAGS]) + int(srs_id).to_bytes(4, "little", signed=True), np.uint8)
    envelope = np.column_stack([xs.min(axis=1), xs.max(axis=1), ys.min(axis=1), ys.max(axis=1)])
    prefix = np.frombuffer(wkb_prefix, np.uint8)
    parts = (header, envelope, prefix, coordinates)
    widths = [len(header), 32, len(prefix), 8 * coordinates.shape[1]]
    records = np.empty((len(coordinates), sum(widths)), dtype=np.uint8)
    offset = 0
    for part, width in zip(parts, widths):
        if part.ndim == 1:
            records[:, offset : offset + width] = part
        else:
            records[:, offset : offset + width] = np.ascontiguousarray(part, dtype="<f8").view(np.uint8)
        offset += width
    return records


def polygon_z_blobs(srs_id, corners):
    """GeoPackage blobs of triangles as PolygonZ, from ``corners`` of shape (m, 3, xyz)."""
    corners = np.asarray(corners, dtype=np.float64)
    ring = np.concatenate([corners, corners[:, :1]], axis=1).reshape(len(corners), 12)
    prefix = b"\x01" + _POLYGON_Z.to_bytes(4, "little") + (1).to_bytes(4, "little") + (4).to_bytes(4, "little")
    return _blobs(srs_id, prefix, ring, corners[:, :, 0], corners[:, :, 1])


def point_z_blobs(srs_id, xyz):
    """GeoPackage blobs of PointZ geometries, from ``xyz`` of shape (n, 3)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    return _blobs(srs_id, b"\x01" + _POINT_Z.to_bytes(4, "little"), xyz, xyz[:, :1], xyz[:, 1:2])


def write_layer(path, layer, srs_wkt, geometry, columns, geometries, replace_file, progress=None, is_cancelled=None,
                outputs=None):
    """Write a layer of a GeoPackage in one transaction.

    Parameters
    ----------
    path : str or Path
        The GeoPackage file.
    layer : str
        Layer (table) name; an existing layer of that name is replaced.
    srs_wkt : str
        The layer's coordinate reference system, as WKT; empty for none.
    geometry : {"PolygonZ", "PointZ"}
    columns : list of (name, values)
        Attribute columns in order; integer arrays become INTEGER fields, floating-point ones
        REAL fields with NaN written as NULL; masked entries (numpy masked arrays) are NULL.
    geometries : callable(srs_id, part) -> ndarray of uint8, shape (k, width)
        The blobs of the rows in the slice ``part`` (:func:`polygon_z_blobs`, :func:`point_z_blobs`).
    replace_file : bool
        Start a new file even if ``path`` exists; else add the layer to an existing file.
    progress : callable(float), optional
        Receives percentages of rows written.
    is_cancelled : callable() -> bool, optional
        Polled between batches; True raises :class:`~.errors.Cancelled`, and ``path`` is left as
        it was.
    outputs : OutputSet, optional
        The run's outputs (:class:`..outputs.OutputSet`): the layer replaces what ``path`` held when
        they commit; by default, when it is written.

    Returns
    -------
    str
        The layer's id as GDAL and QGIS read it: ``path|layername=layer``.

    Raises
    ------
    OutputError
        When the file cannot be written (see :class:`LayerWriter`); ``path`` is left as it was.
    """
    count = len(columns[0][1]) if columns else 0
    fields = [(name, values.dtype) for name, values in columns]
    with LayerWriter(path, layer, srs_wkt, geometry, fields, replace_file, outputs) as writer:
        for start in range(0, count, ROWS_PER_BATCH):
            if is_cancelled is not None and is_cancelled():
                raise Cancelled()
            part = slice(start, start + ROWS_PER_BATCH)
            writer.append(geometries(writer.srs_id, part), [values[part] for _, values in columns])
            if progress is not None:
                progress(100.0 * min(start + ROWS_PER_BATCH, count) / count)
        # A cancel during the last batch still leaves nothing behind.
        if is_cancelled is not None and is_cancelled():
            raise Cancelled()
    return writer.layer_id


def layer_name(name):
    """A layer name that GDAL's GeoPackage driver accepts, made from ``name`` (a file's name):
    leading special characters and spaces removed, and ``layer_`` put before a name that starts
    with the reserved prefix ``gpkg``; what is left is kept as it is (SQL identifiers are quoted)."""
    name = name.lstrip(_SPECIAL_LEADING + " \t")
    if name.lower().startswith("gpkg"):
        name = f"layer_{name}"
    return name or "layer"


def check_layer_name(name):
    """Raise :class:`~.errors.OutputError` for a layer name GDAL's GeoPackage driver refuses."""
    if not name or name[0] in _SPECIAL_LEADING or name.lower().startswith("gpkg"):
        raise OutputError(
            f"{name!r} cannot name a GeoPackage layer: it must not be empty, start with one of "
            f"{_SPECIAL_LEADING} or with the reserved prefix 'gpkg'; choose another, e.g. {layer_name(name)!r}"
        )


class LayerWriter:
    """A GeoPackage layer written batch by batch, in one transaction: rows are appended as they
    come (a tiled run streams them tile by tile) and the spatial index, feature count and extent
    are made when the block that holds the writer ends.

    Nothing at ``path`` changes before the layer is complete: a new file is written beside it
    (:meth:`..outputs.OutputSet.stage`) and moved into place; a layer added to an existing file
    is written under a temporary name, committed, and swapped for the old layer of its name in
    one transaction.  Both happen when the block ends, or with the other outputs of the run when
    ``outputs`` is given.  If the block raises, the temporary is removed and ``path`` is left
    untouched.

    Parameters
    ----------
    path, layer, srs_wkt, geometry, replace_file, outputs
        As for :func:`write_layer`.
    fields : list of (name, dtype)
        Attribute fields in order: integer dtypes become INTEGER fields, floating-point ones REAL.

    Raises
    ------
    OutputError
        For a layer name the GeoPackage driver refuses, a file that cannot be written (missing or
        read-only folder, another run writing it, a full disk), or an existing file that is not a
        GeoPackage.

    Notes
    -----
    Memory is one batch of rows and the envelope of every row written (32 bytes a row), which the
    R-tree's bulk load needs at the end.
    """

    def __init__(self, path, layer, srs_wkt, geometry, fields, replace_file, outputs=None):
        check_layer_name(layer)
        path = os.fspath(path)
        self.layer = layer
        self.layer_id = f"{path}|layername={layer}"
        self.count = 0
        self._own_outputs = OutputSet() if outputs is None else None
        self._outputs = outputs or self._own_outputs
        self._connection = None
        try:
            self._open(path, srs_wkt, geometry, fields, replace_file)
        except BaseException:
            if self._connection is not None:
                self._connection.close()
            if self._own_outputs is not None:
                self._own_outputs.abort()
            raise

    def _open(self, path, srs_wkt, geometry, fields, replace_file):
        from osgeo import ogr

        if replace_file or not Path(path).exists():
            self._file = self._outputs.stage(path, check=self._check, companions=companions(path))
            self._table = self.layer
            dataset = _gdal_dataset(ogr.GetDriverByName("GPKG").CreateDataSource, self._file, path)
        else:
            first_layer = not self._outputs.holds(path)
            self._file = self._outputs.lock(path, self.layer)
            self._table = f"{self.layer}{_STAGED_LAYER}{secrets.token_hex(4)}"
            dataset = _gdal_dataset(ogr.Open, self._file, path, 1)
            if first_layer:  # the run's other layers in this file are not stale
                _drop_stale_layers(dataset)
            self._outputs.add(_StagedLayer(self._file, self.layer, self._table, self._check))
        # GDAL reports a full disk without failing its calls, the closing one included.
        with _database_errors(path), gdal_failures(path):
            _create_layer(dataset, self._table, srs_wkt, geometry, fields)
            dataset = close_dataset(dataset)  # before sqlite3 opens the file
        self._columns = ["fid", "geom"] + [name for name, _ in fields]
        self._extent = [np.inf, np.inf, -np.inf, -np.inf]
        self._envelopes = []
        # Even reading may write, on a full disk too: SQLite rolls back what a failed write left.
        with _database_errors(path):
            self._connection = connection = sqlite3.connect(self._file, isolation_level=None)
            if self._table == self.layer:
                # A file of its own, not yet in place: a rollback journal in memory and no syncs (the
                # file is synced once complete, before it is moved into place).
                connection.execute("PRAGMA journal_mode = MEMORY")
                connection.execute("PRAGMA synchronous = OFF")
            created = connection.execute(
                "SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = ?", (self._table,)
            ).fetchone()
            if created is None:
                raise OutputError(f"cannot write {path}: GDAL did not create the layer {self.layer}; check there is "
                                  "space left in its folder; whatever it held before is left as it was")
            (self.srs_id,) = created
            connection.execute("BEGIN")
            # GDAL's triggers keep the feature count and the R-tree row by row, with its own SQL
            # functions: both are filled once, after the rows, and the triggers made again.
            self._triggers = connection.execute(
                "SELECT name, sql FROM sqlite_master WHERE type = 'trigger' AND tbl_name = ? AND name IN (?, ?)",
                (self._table, f"trigger_insert_feature_count_{self._table}", f"rtree_{self._table}_geom_insert"),
            ).fetchall()
            for name, _ in self._triggers:
                connection.execute(f"DROP TRIGGER {quoted(name)}")

    def append(self, blobs, columns):
        """Insert rows: their geometry ``blobs`` (k, width) and one array of k values per field."""
        if len(blobs) == 0:
            return
        envelope = blobs[:, 8:40].copy().view("<f8")
        self._envelopes.append(envelope)
        extent = self._extent
        self._extent = [
            min(extent[0], envelope[:, 0].min()), min(extent[1], envelope[:, 2].min()),
            max(extent[2], envelope[:, 1].max()), max(extent[3], envelope[:, 3].max()),
        ]
        width = blobs.shape[1]
        data = blobs.tobytes()
        with _database_errors(self.layer_id):
            _insert_rows(self._connection, self._table, self._columns, [
                range(self.count + 1, self.count + 1 + len(blobs)),
                [data[k : k + width] for k in range(0, len(data), width)],
                *(_sql_values(values) for values in columns),
            ])
        self.count += len(blobs)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        try:
            if kind is None:
                with _database_errors(self.layer_id):
                    self._commit()
        finally:
            self._connection.close()  # an open transaction is rolled back
            if self._own_outputs is not None:
                if kind is None:
                    self._own_outputs.commit()
                else:
                    self._own_outputs.abort()
        return False

    def _commit(self):
        connection, table = self._connection, self._table
        if self._envelopes:
            _bulk_load_rtree(connection, f"rtree_{table}_geom", np.concatenate(self._envelopes))
        connection.execute(
            "UPDATE gpkg_ogr_contents SET feature_count = ? WHERE lower(table_name) = lower(?)", (self.count, table)
        )
        for _, sql in self._triggers:
            connection.execute(sql)
        if self.count:
            connection.execute(
                "UPDATE gpkg_contents SET min_x = ?, min_y = ?, max_x = ?, max_y = ? WHERE table_name = ?",
                (*map(float, self._extent), table),
            )
        connection.execute("COMMIT")

    def _check(self, path):
        """Read the layer back: as many rows as written."""
        with _database_errors(self.layer_id), closing(sqlite3.connect(f"{Path(path).as_uri()}?mode=ro", uri=True)) as db:
            (rows,) = db.execute(f"SELECT count(*) FROM {quoted(self._table)}").fetchone()
        if rows != self.count:
            raise OutputError(f"the layer {self.layer_id} just written reads back {rows} of its {self.count} rows: "
                              "check the disk; whatever it held before is left as it was")


class _StagedLayer:
    """A layer written into an existing GeoPackage under a temporary name (committed under that
    name, so the layer it replaces is left as it is), swapped for that layer by :meth:`publish`."""

    def __init__(self, path, layer, table, check):
        self.destination, self.layer, self.table, self._check = path, layer, table, check

    def check(self):
        self._check(self.destination)

    def publish(self):
        """Drop the old layer and rename the new one in one transaction: both, or neither."""
        from osgeo import gdal, ogr

        dataset = _gdal_dataset(ogr.Open, self.destination, self.destination, 1)
        gdal.ErrorReset()
        gdal.PushErrorHandler("CPLQuietErrorHandler")
        try:
            swapped = dataset.StartTransaction() == 0
            if swapped:
                names = [dataset.GetLayer(index).GetName() for index in range(dataset.GetLayerCount())]
                swapped = (self.layer not in names or dataset.DeleteLayer(names.index(self.layer)) == 0) \
                    and dataset.GetLayerByName(self.table).Rename(self.layer) == 0
                if not (swapped and dataset.CommitTransaction() == 0):
                    swapped = False
                    dataset.RollbackTransaction()
        except RuntimeError:  # GDAL's exceptions are on: the transaction, if any, is not committed
            swapped = False
        finally:
            reason = gdal.GetLastErrorMsg()
            gdal.PopErrorHandler()
            dataset = None
        if not swapped:
            raise OutputError(f"cannot replace the layer {self.layer} of {self.destination}: "
                              f"{reason or 'GDAL gave no reason'}; the old layer is left as it was")

    def discard(self):
        from osgeo import ogr

        try:
            dataset = _gdal_dataset(ogr.Open, self.destination, self.destination, 1)
        except OutputError:
            return
        _drop_stale_layers(dataset, self.table)
        dataset = None


def _drop_stale_layers(dataset, table=None):
    """Remove from ``dataset`` the temporary layer ``table``, or by default every temporary
    layer a killed run left (the file is locked, so no run is writing them)."""
    names = [dataset.GetLayer(index).GetName() for index in range(dataset.GetLayerCount())]
    for index in reversed(range(len(names))):
        if names[index] == table or (table is None and _STALE_LAYER.search(names[index])):
            dataset.DeleteLayer(index)


def _gdal_dataset(opener, file, path, *arguments):
    """``opener(file, *arguments)``, the GeoPackage ``path`` (``file`` is where it is written), or
    :class:`~.errors.OutputError`."""
    try:
        return gdal_call(opener, file, *arguments, what=f"cannot write the GeoPackage {path}")
    except ValueError as error:
        raise OutputError(f"{error}; check it is a GeoPackage, and its folder exists and is writable") from None


def _create_layer(dataset, table, srs_wkt, geometry, fields):
    """Create the empty layer ``table`` of ``dataset`` with GDAL: its tables, SRS, R-tree and
    triggers exactly as GDAL's GeoPackage driver makes them."""
    from osgeo import ogr, osr

    srs = None
    if srs_wkt:
        srs = osr.SpatialReference()
        srs.ImportFromWkt(srs_wkt)
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    kind = {"PolygonZ": ogr.wkbPolygon25D, "PointZ": ogr.wkbPoint25D}[geometry]
    created = gdal_call(dataset.CreateLayer, table, srs, kind, ["GEOMETRY_NAME=geom", "FID=fid"],
                        what=f"cannot create the layer {table}")
    for name, dtype in fields:
        created.CreateField(ogr.FieldDefn(name, ogr.OFTReal if np.dtype(dtype).kind == "f" else ogr.OFTInteger))


@contextmanager
def _database_errors(path):
    """SQLite's failures (a full disk, a read-only file) as :class:`~.errors.OutputError`."""
    try:
        yield
    except sqlite3.Error as error:
        if isinstance(error, sqlite3.OperationalError) and ("full" in str(error) or "I/O" in str(error)):
            reason = f"{error}: the disk (or the quota, or the file size limit) is full, or failing; free space or write elsewhere"
        else:
            reason = f"SQLite reports {error}: check the file and its folder"
        raise OutputError(f"cannot write {path}: {reason}; whatever it held before is left as it was") from None


def quoted(identifier):
    """``identifier`` as an SQL identifier, whatever characters it holds."""
    return '"' + identifier.replace('"', '""') + '"'


def _bulk_load_rtree(connection, rtree, envelopes):
    """Fill the empty SQLite R-tree ``rtree`` (2-D, float32) with the boxes ``envelopes`` (rows
    ``min_x, max_x, min_y, max_y``; entry ``i`` gets id ``i + 1``) by STR packing.

    SQLite's format (ext/rtree/rtree.c): ``<rtree>_node`` holds one blob per node, node 1 the
    root, all as long as the root; a node starts with the tree depth (root only) and its number
    of cells as big-endian 16-bit integers, then cells of a big-endian 64-bit id (a rowid in
    leaves, a child node number above) and four big-endian float32 bounds, rounded outwards.
    ``<rtree>_rowid`` maps each rowid to its leaf, ``<rtree>_parent`` each non-root node to its
    parent.
    """
    (node_size,) = connection.execute(f"SELECT length(data) FROM {quoted(rtree + '_node')} WHERE nodeno = 1").fetchone()
    capacity = (node_size - 4) // 24
    lower = envelopes[:, [0, 2]].astype(np.float32)
    upper = envelopes[:, [1, 3]].astype(np.float32)
    lower = np.where(lower > envelopes[:, [0, 2]], np.nextafter(lower, np.float32(-np.inf)), lower)
    upper = np.where(upper < envelopes[:, [1, 3]], np.nextafter(upper, np.float32(np.inf)), upper)
    boxes = np.column_stack([lower[:, 0], upper[:, 0], lower[:, 1], upper[:, 1]])
    entries = np.arange(1, len(boxes) + 1, dtype=np.int64)
    levels = []  # bottom up: the entries of each level's nodes, their boxes, their node
    while True:
        node = _str_nodes(boxes, capacity)
        order = np.argsort(node, kind="stable")
        entries, boxes, node = entries[order], boxes[order], node[order]
        levels.append((entries, boxes, node))
        starts = np.flatnonzero(np.diff(node, prepend=-1))
        if len(starts) == 1:
            break
        boxes = np.column_stack([
            np.minimum.reduceat(boxes[:, 0], starts), np.maximum.reduceat(boxes[:, 1], starts),
            np.minimum.reduceat(boxes[:, 2], starts), np.maximum.reduceat(boxes[:, 3], starts),
        ])
        entries = np.arange(len(starts), dtype=np.int64)  # node indices of this level
    # Node numbers: 1 for the root, then the levels from the top down.
    sizes = [int(level[2][-1]) + 1 for level in levels]
    first = [0] * len(levels)
    first[-1] = 1
    for depth in range(len(levels) - 2, -1, -1):
        first[depth] = first[depth + 1] + sizes[depth + 1]
    cell = np.dtype([("id", ">i8"), ("box", ">f4", (4,))])
    node_rows, parent_rows = [], []
    for depth, (entries, boxes, node) in enumerate(levels):
        if depth > 0:
            entries = entries + first[depth - 1]  # the children's node numbers
        counts = np.bincount(node, minlength=sizes[depth])
        slot = np.arange(len(node)) - np.repeat(np.cumsum(counts) - counts, counts)
        cells = np.zeros((sizes[depth], capacity), cell)
        cells["id"][node, slot] = entries
        cells["box"][node, slot] = boxes
        blobs = np.zeros((sizes[depth], node_size), dtype=np.uint8)
        blobs[:, 2:4] = counts.astype(">u2").view(np.uint8).reshape(-1, 2)
        if depth == len(levels) - 1:
            blobs[0, 0:2] = np.array([depth], ">u2").view(np.uint8)
        blobs[:, 4 : 4 + 24 * capacity] = cells.view(np.uint8).reshape(sizes[depth], -1)
        numbers = first[depth] + np.arange(sizes[depth])
        data = blobs.tobytes()
        node_rows += zip(numbers.tolist(), (data[k : k + node_size] for k in range(0, len(data), node_size)))
        if depth == 0:
            # Rowids in ascending order, so that their table grows at its end.
            leaf = np.empty(len(entries), dtype=np.int64)
            leaf[entries - 1] = numbers[node]
            _insert_rows(connection, f"{rtree}_rowid", ["rowid", "nodeno"], [range(1, len(leaf) + 1), leaf.tolist()])
        else:
            parent_rows += zip(entries.tolist(), numbers[node].tolist())
    connection.execute(f"DELETE FROM {quoted(rtree + '_node')}")
    connection.executemany(f"INSERT INTO {quoted(rtree + '_node')} (nodeno, data) VALUES (?, ?)", node_rows)
    connection.executemany(f"INSERT INTO {quoted(rtree + '_parent')} (nodeno, parentnode) VALUES (?, ?)", parent_rows)


def _str_nodes(boxes, capacity):
    """The node of each box under Sort-Tile-Recursive packing: vertical slices by box centre x,
    then runs of ``capacity`` boxes by centre y within each slice."""
    n = len(boxes)
    n_nodes = -(-n // capacity)
    n_slices = int(np.ceil(np.sqrt(n_nodes)))
    per_slice = n_slices * capacity
    by_x = np.argsort(boxes[:, 0] + boxes[:, 1], kind="stable")
    slice_of = np.empty(n, dtype=np.int64)
    slice_of[by_x] = np.arange(n) // per_slice
    order = np.lexsort((boxes[:, 2] + boxes[:, 3], slice_of))
    node = np.empty(n, dtype=np.int64)
    # Each slice starts a new node: nodes are numbered slice by slice.
    slice_sorted = slice_of[order]
    rank_in_slice = np.arange(n) - np.searchsorted(slice_sorted, slice_sorted)
    nodes_before = np.concatenate([[0], np.cumsum(-(-np.bincount(slice_sorted) // capacity))])
    node[order] = nodes_before[slice_sorted] + rank_in_slice // capacity
    return node


def _insert_rows(connection, table, names, columns):
    """Insert rows given as ``columns`` (sequences of Python values, one per name in ``names``)
    into ``table``, as many rows per statement as :data:`_PARAMETERS_PER_INSERT` allows: sqlite3
    then pays its cost per statement (a Python call, a reset and a step) once per many rows."""
    count, width = len(columns[0]), len(names)
    values = list(chain.from_iterable(zip(*columns)))
    rows_per_insert = max(1, _PARAMETERS_PER_INSERT // width)
    head = f"INSERT INTO {quoted(table)} ({', '.join(map(quoted, names))}) VALUES "
    row = f'({", ".join("?" * width)})'
    step = rows_per_insert * width
    whole = count // rows_per_insert * step
    if whole:
        statement = head + ", ".join([row] * rows_per_insert)
        connection.executemany(statement, (values[k : k + step] for k in range(0, whole, step)))
    if whole < len(values):
        connection.execute(head + ", ".join([row] * (count - whole // width)), values[whole:])


def _sql_values(values):
    """A column as Python values for sqlite3: NaN and masked entries become None."""
    missing = np.ma.getmaskarray(values) if np.ma.isMaskedArray(values) else None
    values = np.ma.getdata(values)
    if values.dtype.kind == "f":
        missing = np.isnan(values) if missing is None else missing | np.isnan(values)
    python = values.tolist()
    if missing is not None:
        for index in np.flatnonzero(missing).tolist():
            python[index] = None
    return python
