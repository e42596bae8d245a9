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
moved into place once complete; the layers a run adds to an existing file are written in one
SQLite transaction that also drops the old layers of their names, committed with the run's other
outputs: a failure, a cancel or a kill leaves the file as it was (SQLite rolls back what a killed
transaction left when the file is next opened).  Every SQL identifier is quoted, so a
layer may be called anything GDAL accepts.

A layer may be written with its default style (:class:`LayerStyle`), stored as QGIS stores one
(``QgsVectorLayer.saveStyleToDatabase``): a row of the ``layer_styles`` table, made as QGIS makes
it, in the layer's transaction.  QGIS applies it whenever it opens the layer.
"""

import os
import re
import secrets
import sqlite3
from contextlib import closing, contextmanager
from dataclasses import dataclass
from functools import partial
from itertools import chain
from pathlib import Path

import numpy as np

from .batching import ranks_in_runs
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
# Earlier versions wrote a layer added to an existing file as "<layer>__staged_<8 hex digits>" until
# swapped in; a run they did not finish left it in the file.
_STALE_LAYER = re.compile(r"__staged_[0-9a-f]{8}$")
# The layers' geometry column, and the metadata tables that describe a layer.
_GEOMETRY = "geom"
_LAYER_METADATA = ("gpkg_contents", "gpkg_geometry_columns", "gpkg_extensions", "gpkg_ogr_contents")
# The table in which QGIS keeps the styles of a GeoPackage's layers.
_STYLES = "layer_styles"


@dataclass(frozen=True)
class LayerStyle:
    """A layer's default style, as QGIS stores it in a GeoPackage.

    Attributes
    ----------
    name : str
        The style's name, which QGIS's style manager lists; a style of that name stored for the
        layer before is replaced.
    qml : str
        The style as the text of a QGIS ``.qml`` file.
    sld : str
        The same as OGC SLD, which QGIS stores beside it for other software; may be empty.
    description : str
    """

    name: str
    qml: str
    sld: str = ""
    description: str = ""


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


def write_layer(
    path,
    layer,
    srs_wkt,
    geometry,
    columns,
    geometries,
    replace_file,
    progress=None,
    is_cancelled=None,
    outputs=None,
    style=None,
):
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
    style : LayerStyle, optional
        Stored as the layer's default style, in the same transaction.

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
    with LayerWriter(path, layer, srs_wkt, geometry, fields, replace_file, outputs, style) as writer:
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


def write_style(path, layer, style):
    """Store ``style`` (a :class:`LayerStyle`) as the default style of the layer ``layer`` of the
    GeoPackage ``path``, written by another writer (QGIS's feature sink), in one transaction.

    Raises
    ------
    OutputError
        When ``path`` has no such layer, or cannot be written; it is then left as it was.
    """
    path = os.fspath(path)
    with _database_errors(path), closing(sqlite3.connect(path, isolation_level=None)) as connection:
        connection.execute("BEGIN IMMEDIATE")
        found = connection.execute(
            "SELECT table_name, column_name FROM gpkg_geometry_columns WHERE lower(table_name) = lower(?)", (layer,)
        ).fetchone()
        if found is None:
            raise OutputError(f"cannot store the style of {layer} in {path}: the GeoPackage has no such layer")
        _store_style(connection, *found, style, path)
        connection.execute("COMMIT")


class LayerWriter:
    """A GeoPackage layer written batch by batch, in one transaction: rows are appended as they
    come (a tiled run streams them tile by tile) and the spatial index, feature count and extent
    are made when the block that holds the writer ends.

    Nothing at ``path`` changes before the layer is complete: a new file is written beside it
    (:meth:`..outputs.OutputSet.stage`) and moved into place; a layer added to an existing file
    is written inside the file's transaction (:class:`_FileTransaction`), which drops the old
    layer of its name, creates the layer as GDAL would, fills and indexes it, and commits.  Both
    happen when the block ends, or with the other outputs of the run when ``outputs`` is given.
    If the block raises, the temporary is removed or the transaction rolled back: ``path`` is
    left untouched.

    Parameters
    ----------
    path, layer, srs_wkt, geometry, replace_file, outputs, style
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
    Memory is one batch of rows and the R-tree box of every row written (16 bytes a row), which the
    R-tree's bulk load needs at the end; the bulk load adds about as much again (its sort orders)
    and one block of rows and nodes.
    """

    def __init__(self, path, layer, srs_wkt, geometry, fields, replace_file, outputs=None, style=None):
        check_layer_name(layer)
        path = os.fspath(path)
        self.layer = layer
        self._style = style
        self.layer_id = f"{path}|layername={layer}"
        self.count = 0
        self._own_outputs = OutputSet() if outputs is None else None
        self._outputs = outputs or self._own_outputs
        self._connection = self._transaction = None
        try:
            self._open(path, srs_wkt, geometry, fields, replace_file)
        except BaseException:
            if self._transaction is not None:
                self._transaction.discard()  # the file's other layers of this run with it
            elif self._connection is not None:
                self._connection.close()
            if self._own_outputs is not None:
                self._own_outputs.abort()
            raise

    def _open(self, path, srs_wkt, geometry, fields, replace_file):
        from osgeo import ogr

        self._columns = ["fid", _GEOMETRY] + [name for name, _ in fields]
        self._extent = [np.inf, np.inf, -np.inf, -np.inf]
        self._boxes = []  # the R-tree box of every row, a block at a time
        if replace_file or not Path(path).exists():
            self._file = self._outputs.stage(path, check=self._check, companions=companions(path))
            dataset = _gdal_dataset(ogr.GetDriverByName("GPKG").CreateDataSource, self._file, path)
            # GDAL reports a full disk without failing its calls, the closing one included.
            with _database_errors(path), gdal_failures(path):
                _create_layer(dataset, self.layer, srs_wkt, geometry, fields)
                dataset = close_dataset(dataset)  # before sqlite3 opens the file
            self._open_new_file(path)
        else:
            self._add_to_file(path, srs_wkt, geometry, fields)

    def _add_to_file(self, path, srs_wkt, geometry, fields):
        """Create the layer in the transaction of the existing file ``path``."""
        destination = self._outputs.lock(path, self.layer)
        self._transaction = self._outputs.added(destination, _FileTransaction)
        if self._transaction is None:
            self._transaction = _FileTransaction(destination)
            self._outputs.add(self._transaction)
        template = _template(
            path, partial(_create_layer, table=self.layer, srs_wkt=srs_wkt, geometry=geometry, fields=fields)
        )
        with closing(template), _database_errors(path):
            self.srs_id, self._triggers = self._transaction.create_layer(self.layer, template, self._check_rows)
        self._connection = self._transaction.connection

    def _open_new_file(self, path):
        """Open the new file GDAL made with sqlite3 and begin its transaction."""
        # Even reading may write, on a full disk too: SQLite rolls back what a failed write left.
        with _database_errors(path):
            self._connection = connection = sqlite3.connect(self._file, isolation_level=None)
            # A file of its own, not yet in place: a rollback journal in memory and no syncs (the
            # file is synced once complete, before it is moved into place).
            connection.execute("PRAGMA journal_mode = MEMORY")
            connection.execute("PRAGMA synchronous = OFF")
            created = connection.execute(
                "SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = ?", (self.layer,)
            ).fetchone()
            if created is None:
                raise OutputError(
                    f"cannot write {path}: GDAL did not create the layer {self.layer}; check there is "
                    "space left in its folder; whatever it held before is left as it was"
                )
            (self.srs_id,) = created
            connection.execute("BEGIN")
            # GDAL's triggers keep the feature count and the R-tree row by row, with its own SQL
            # functions: both are filled once, after the rows, and the triggers made again.
            triggers = connection.execute(
                "SELECT name, sql FROM sqlite_master WHERE type = 'trigger' AND tbl_name = ? AND name IN (?, ?)",
                (self.layer, f"trigger_insert_feature_count_{self.layer}", f"rtree_{self.layer}_{_GEOMETRY}_insert"),
            ).fetchall()
            for name, _ in triggers:
                connection.execute(f"DROP TRIGGER {quoted(name)}")
            self._triggers = [sql for _, sql in triggers]

    def append(self, blobs, columns):
        """Insert rows: their geometry ``blobs`` (k, width) and one array of k values per field."""
        if len(blobs) == 0:
            return
        envelope = blobs[:, 8:40].copy().view("<f8")
        self._boxes.append(_index_boxes(envelope))
        extent = self._extent
        self._extent = [
            min(extent[0], envelope[:, 0].min()),
            min(extent[1], envelope[:, 2].min()),
            max(extent[2], envelope[:, 1].max()),
            max(extent[3], envelope[:, 3].max()),
        ]
        with _database_errors(self.layer_id):
            _insert_rows(
                self._connection,
                self.layer,
                self._columns,
                [range(self.count + 1, self.count + 1 + len(blobs)), blobs, *columns],
            )
        self.count += len(blobs)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        written = False
        try:
            if kind is None:
                with _database_errors(self.layer_id):
                    self._commit()
                written = True
        finally:
            if self._transaction is None:
                self._connection.close()  # an open transaction is rolled back
            elif not written:
                self._transaction.discard()  # the file's other layers of this run with it
            if self._own_outputs is not None:
                if written:
                    self._own_outputs.commit()
                else:
                    self._own_outputs.abort()
        return False

    def _commit(self):
        connection, table = self._connection, self.layer
        if self._boxes:
            boxes = np.concatenate(self._boxes)
            self._boxes.clear()
            _bulk_load_rtree(connection, f"rtree_{table}_{_GEOMETRY}", boxes)
        if _has_table(connection, "gpkg_ogr_contents"):
            connection.execute(
                "UPDATE gpkg_ogr_contents SET feature_count = ? WHERE lower(table_name) = lower(?)", (self.count, table)
            )
        for sql in self._triggers:
            connection.execute(sql)
        if self.count:
            connection.execute(
                "UPDATE gpkg_contents SET min_x = ?, min_y = ?, max_x = ?, max_y = ? WHERE table_name = ?",
                (*map(float, self._extent), table),
            )
        if self._style is not None:
            _store_style(connection, table, _GEOMETRY, self._style, self.layer_id)
        if self._transaction is None:
            connection.execute("COMMIT")

    def _check(self, path):
        """Read the layer back from the new file ``path``."""
        with (
            _database_errors(self.layer_id),
            closing(sqlite3.connect(f"{Path(path).as_uri()}?mode=ro", uri=True)) as db,
        ):
            self._check_rows(db)

    def _check_rows(self, db):
        """As many rows in the layer as written, read through the connection ``db``."""
        (rows,) = db.execute(f"SELECT count(*) FROM {quoted(self.layer)}").fetchone()
        if rows != self.count:
            raise OutputError(
                f"the layer {self.layer_id} just written reads back {rows} of its {self.count} rows: "
                "check the disk; whatever it held before is left as it was"
            )


class _FileTransaction:
    """The layers a run adds to an existing GeoPackage: one SQLite transaction on the file, begun
    (``BEGIN IMMEDIATE``, so that no other writer comes between) when the first layer is added,
    and committed by :meth:`publish` with the run's other outputs.  Each layer's creation, rows
    and index, and the drop of the old layer of its name, are in it: the swap is the commit, and
    a failure, a cancel or a kill before it leaves the file as it was.

    The run's first layer in the file also removes, with GDAL and committed at once, the staged
    layers that a killed run of an earlier version of this plugin left (the file is locked, so no
    run is writing them).
    """

    def __init__(self, destination):
        from osgeo import ogr

        self.destination = destination
        self.connection = None
        self._checks = []
        dataset = _gdal_dataset(ogr.Open, destination, destination, 1)
        with _database_errors(destination), gdal_failures(destination):
            _drop_stale_layers(dataset)
            dataset = close_dataset(dataset)  # before sqlite3 opens the file
        with _database_errors(destination):
            connection = sqlite3.connect(destination, isolation_level=None)
            try:
                connection.execute("BEGIN IMMEDIATE")
            except sqlite3.Error:
                connection.close()
                raise
        self.connection = connection

    def create_layer(self, layer, template, check):
        """Drop the layer ``layer`` if the file has one and create it empty, as GDAL created it in
        the GeoPackage ``template`` (a sqlite3 connection); ``check(connection)`` checks it once
        filled.  Returns its SRS id in this file and the SQL of its triggers, which the caller runs
        once the rows are in."""
        if self.connection is None:
            raise OutputError(
                f"cannot write the layer {layer} of {self.destination}: another layer of this run "
                "in the same file failed; whatever it held before is left as it was"
            )
        self._checks.append(check)
        _drop_layer(self.connection, layer)
        return _copy_layer(template, self.connection, layer)

    def check(self):
        if self.connection is None:
            raise OutputError(
                f"{self.destination} was not written: a layer of this run in it failed; "
                "whatever it held before is left as it was"
            )
        with _database_errors(self.destination):
            for check in self._checks:
                check(self.connection)

    def publish(self):
        with _database_errors(self.destination):
            self.connection.execute("COMMIT")
        self.discard()

    def discard(self):
        """Roll back what is not committed, and close the file."""
        if self.connection is not None:
            self.connection.close()
            self.connection = None


def _store_style(connection, table, geometry_column, style, path):
    """Make ``style`` the default style of the layer ``table`` in ``connection``'s GeoPackage, as
    ``QgsVectorLayer.saveStyleToDatabase`` does: the ``layer_styles`` table created if the file has
    none, the layer's other styles no longer its default, and its style of the same name replaced."""
    if not _has_table(connection, _STYLES):
        with closing(_template(path, _create_style_table)) as template:
            _, triggers = _copy_layer(template, connection, _STYLES)
        for sql in triggers:
            connection.execute(sql)
    layer_rows = "f_table_schema = '' AND lower(f_table_name) = lower(?) AND f_geometry_column = ?"
    connection.execute(
        f"UPDATE {_STYLES} SET useAsDefault = 0 WHERE useAsDefault = 1 AND {layer_rows}", (table, geometry_column)
    )
    connection.execute(
        f"DELETE FROM {_STYLES} WHERE {layer_rows} AND styleName = ?", (table, geometry_column, style.name)
    )
    connection.execute(
        f"INSERT INTO {_STYLES} (f_table_catalog, f_table_schema, f_table_name, "
        "f_geometry_column, styleName, styleQML, "
        "styleSLD, useAsDefault, description, owner) VALUES ('', '', ?, ?, ?, ?, ?, 1, ?, '')",
        (table, geometry_column, style.name, style.qml, style.sld, style.description),
    )
    if _has_table(connection, "gpkg_ogr_contents"):
        connection.execute(
            f"UPDATE gpkg_ogr_contents SET feature_count = (SELECT count(*) FROM {_STYLES}) WHERE table_name = ?",
            (_STYLES,),
        )


def _create_style_table(dataset):
    """Create the empty ``layer_styles`` table of ``dataset`` with GDAL, with the fields QGIS gives it
    (its OGR provider's ``saveStyle``), so that QGIS and GDAL read it as they read their own."""
    from osgeo import ogr

    created = gdal_call(
        dataset.CreateLayer, _STYLES, None, ogr.wkbNone, ["FID=id"], what=f"cannot create the table {_STYLES}"
    )
    fields = [
        ("f_table_catalog", ogr.OFTString, 256),
        ("f_table_schema", ogr.OFTString, 256),
        ("f_table_name", ogr.OFTString, 256),
        ("f_geometry_column", ogr.OFTString, 256),
        ("styleName", ogr.OFTString, 30),
        ("styleQML", ogr.OFTString, 0),
        ("styleSLD", ogr.OFTString, 0),
        ("useAsDefault", ogr.OFTInteger, 0),
        ("description", ogr.OFTString, 0),
        ("owner", ogr.OFTString, 30),
        ("ui", ogr.OFTString, 30),
        ("update_time", ogr.OFTDateTime, 0),
    ]
    for name, kind, width in fields:
        field = ogr.FieldDefn(name, kind)
        field.SetWidth(width)
        if name == "useAsDefault":
            field.SetSubType(ogr.OFSTBoolean)
        if name == "update_time":
            field.SetDefault("CURRENT_TIMESTAMP")
        created.CreateField(field)


def _has_table(connection, table):
    return (
        connection.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?", (table,)).fetchone()
        is not None
    )


def _template(path, create):
    """A GeoPackage in memory (a sqlite3 connection) in which ``create(dataset)`` made an empty
    layer with GDAL, for :func:`_copy_layer` to create it in ``path`` as GDAL's GeoPackage driver
    would."""
    from osgeo import gdal, ogr

    name = f"/vsimem/dem_simplifier_{secrets.token_hex(8)}.gpkg"
    try:
        with gdal_failures(path):
            dataset = _gdal_dataset(ogr.GetDriverByName("GPKG").CreateDataSource, name, path)
            create(dataset)
            dataset = close_dataset(dataset)
        handle = gdal.VSIFOpenL(name, "rb")
        try:
            data = gdal.VSIFReadL(1, gdal.VSIStatL(name).size, handle)
        finally:
            gdal.VSIFCloseL(handle)
    finally:
        gdal.Unlink(name)
    template = sqlite3.connect(":memory:")
    template.deserialize(data)
    return template


def _columns(connection, table):
    return [row[1] for row in connection.execute(f"PRAGMA table_info({quoted(table)})")]


def _shared_columns(template, connection, table):
    """The columns of ``table`` in ``template`` that ``connection``'s table of that name has too."""
    present = set(_columns(connection, table))
    return [name for name in _columns(template, table) if name in present]


def _drop_layer(connection, layer):
    """Drop the table or view ``layer`` (any case), its R-trees and its rows in the GeoPackage's
    metadata tables, as GDAL's ``DeleteLayer`` does; nothing if the file has no such table."""
    found = connection.execute(
        "SELECT type, name FROM sqlite_master WHERE type IN ('table', 'view') AND lower(name) = lower(?)", (layer,)
    ).fetchone()
    if found is None:
        return
    kind, name = found
    for (column,) in connection.execute(
        "SELECT column_name FROM gpkg_geometry_columns WHERE lower(table_name) = lower(?)", (name,)
    ).fetchall():
        connection.execute(f"DROP TABLE IF EXISTS {quoted(f'rtree_{name}_{column}')}")
    for (metadata,) in connection.execute(
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name LIKE 'gpkg%'"
    ).fetchall():
        if "table_name" in _columns(connection, metadata):
            connection.execute(f"DELETE FROM {quoted(metadata)} WHERE lower(table_name) = lower(?)", (name,))
    connection.execute(f"DROP {kind.upper()} {quoted(name)}")


def _copy_layer(template, connection, layer):
    """Create in ``connection``'s GeoPackage the empty layer ``layer`` of the GeoPackage
    ``template``: its table, its R-tree, its rows in the metadata tables (``gpkg_extensions``
    made if the file has none) and its SRS (if it has one), found in the file or added to it.  A file without
    ``gpkg_ogr_contents`` (not made by GDAL) gets no feature count, as GDAL does.  Returns the
    layer's SRS id and the SQL of its triggers (not yet run)."""
    objects = template.execute("SELECT type, name, tbl_name, sql FROM sqlite_master WHERE sql IS NOT NULL").fetchall()
    if _has_table(template, "gpkg_extensions") and not _has_table(connection, "gpkg_extensions"):
        connection.execute(next(sql for kind, name, _, sql in objects if kind == "table" and name == "gpkg_extensions"))
    counted = _has_table(connection, "gpkg_ogr_contents")
    rtree = f"rtree_{layer}_{_GEOMETRY}"
    triggers = []
    for kind, name, table, sql in objects:
        if kind == "trigger" and table == layer and (counted or "gpkg_ogr_contents" not in sql):
            triggers.append(sql)
        elif kind in ("table", "index") and (table == layer or name == rtree):
            connection.execute(sql)
    (template_srs,) = template.execute("SELECT srs_id FROM gpkg_contents WHERE table_name = ?", (layer,)).fetchone()
    srs_id = None if template_srs is None else _srs_id(template, connection, template_srs)
    for metadata in filter(partial(_has_table, connection), _LAYER_METADATA):
        names = _shared_columns(template, connection, metadata)
        if not names:  # a table the template has not (no extension in an attributes-only GeoPackage)
            continue
        rows = template.execute(
            f"SELECT {', '.join(map(quoted, names))} FROM {quoted(metadata)} WHERE table_name = ?", (layer,)
        ).fetchall()
        if "srs_id" in names:
            rows = [row[: names.index("srs_id")] + (srs_id,) + row[names.index("srs_id") + 1 :] for row in rows]
        if rows:
            _insert_rows(connection, metadata, names, list(zip(*rows)))
    return srs_id, triggers


def _srs_id(template, connection, srs_id):
    """The id in ``connection``'s GeoPackage of the SRS ``srs_id`` of ``template``, as GDAL finds
    it (the same id and definition, else the same authority and code, else the same definition),
    or added under that id if it is free, else the next one."""
    names = _shared_columns(template, connection, "gpkg_spatial_ref_sys")
    row = dict(
        zip(
            names,
            template.execute(
                f"SELECT {', '.join(map(quoted, names))} FROM gpkg_spatial_ref_sys WHERE srs_id = ?", (srs_id,)
            ).fetchone(),
        )
    )
    for condition, values in (
        ("srs_id = ? AND definition = ?", (srs_id, row["definition"])),
        (
            "upper(organization) = upper(?) AND organization_coordsys_id = ? AND upper(organization) != 'NONE'",
            (row["organization"], row["organization_coordsys_id"]),
        ),
        ("definition = ?", (row["definition"],)),
    ):
        found = connection.execute(f"SELECT srs_id FROM gpkg_spatial_ref_sys WHERE {condition}", values).fetchone()
        if found is not None:
            return found[0]
    if connection.execute("SELECT 1 FROM gpkg_spatial_ref_sys WHERE srs_id = ?", (srs_id,)).fetchone() is not None:
        (srs_id,) = connection.execute("SELECT max(srs_id) + 1 FROM gpkg_spatial_ref_sys").fetchone()
    row["srs_id"] = srs_id
    _insert_rows(connection, "gpkg_spatial_ref_sys", names, [[row[name]] for name in names])
    return srs_id


def _drop_stale_layers(dataset):
    """Remove from ``dataset`` every staged layer that a killed run of an earlier version left."""
    names = [dataset.GetLayer(index).GetName() for index in range(dataset.GetLayerCount())]
    for index in reversed(range(len(names))):
        if _STALE_LAYER.search(names[index]):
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
    created = gdal_call(
        dataset.CreateLayer,
        table,
        srs,
        kind,
        [f"GEOMETRY_NAME={_GEOMETRY}", "FID=fid"],
        what=f"cannot create the layer {table}",
    )
    for name, dtype in fields:
        created.CreateField(ogr.FieldDefn(name, ogr.OFTReal if np.dtype(dtype).kind == "f" else ogr.OFTInteger))


@contextmanager
def _database_errors(path):
    """SQLite's failures (a full disk, a read-only file) as :class:`~.errors.OutputError`."""
    try:
        yield
    except sqlite3.Error as error:
        if isinstance(error, sqlite3.OperationalError) and ("full" in str(error) or "I/O" in str(error)):
            reason = (
                f"{error}: the disk (or the quota, or the file size limit) is full, or failing; "
                "free space or write elsewhere"
            )
        else:
            reason = f"SQLite reports {error}: check the file and its folder"
        raise OutputError(f"cannot write {path}: {reason}; whatever it held before is left as it was") from None


def quoted(identifier):
    """``identifier`` as an SQL identifier, whatever characters it holds."""
    return '"' + identifier.replace('"', '""') + '"'


def _bulk_load_rtree(connection, rtree, boxes):
    """Fill the empty SQLite R-tree ``rtree`` (2-D, float32) with ``boxes`` (:func:`_index_boxes`;
    entry ``i`` gets id ``i + 1``) by STR packing.

    SQLite's format (ext/rtree/rtree.c): ``<rtree>_node`` holds one blob per node, node 1 the
    root, all as long as the root; a node starts with the tree depth (root only) and its number
    of cells as big-endian 16-bit integers, then cells of a big-endian 64-bit id (a rowid in
    leaves, a child node number above) and four big-endian float32 bounds.  ``<rtree>_rowid`` maps
    each rowid to its leaf, ``<rtree>_parent`` each non-root node to its parent.  The levels are
    numpy arrays of a few bytes an entry; nodes and rows are made and written a block at a time.
    """
    (node_size,) = connection.execute(f"SELECT length(data) FROM {quoted(rtree + '_node')} WHERE nodeno = 1").fetchone()
    capacity = (node_size - 4) // 24
    levels = []  # bottom up: each level's boxes, their order by node, and the entries of each node
    while True:
        order, counts = _str_packing(boxes, capacity)
        levels.append((boxes, order, counts))
        if len(counts) == 1:
            break
        boxes = _node_boxes(boxes, order, counts, capacity)
    # Node numbers: 1 for the root, then the levels from the top down.
    first = [1] * len(levels)
    for depth in range(len(levels) - 2, -1, -1):
        first[depth] = first[depth + 1] + len(levels[depth + 1][2])
    # Rowids in ascending order, so that their table grows at its end; then the nodes, bottom up.
    _, order, counts = levels[0]
    leaf = np.empty(len(order), np.min_scalar_type(first[0] + len(counts)))
    for nodes, positions in _node_blocks(counts, capacity):
        leaf[order[positions]] = np.repeat(np.arange(first[0] + nodes.start, first[0] + nodes.stop), counts[nodes])
    _insert_rows(connection, f"{rtree}_rowid", ["rowid", "nodeno"], [range(1, len(leaf) + 1), leaf])
    del leaf
    connection.execute(f"DELETE FROM {quoted(rtree + '_node')}")
    cell = np.dtype([("id", ">i8"), ("box", ">f4", (4,))])
    for depth, (boxes, order, counts) in enumerate(levels):
        first_id = 1 if depth == 0 else first[depth - 1]  # rowids, or the children's node numbers
        for nodes, positions in _node_blocks(counts, capacity):
            block_counts = counts[nodes]
            node = np.repeat(np.arange(len(block_counts)), block_counts)
            slot = ranks_in_runs(block_counts)
            cells = np.zeros((len(block_counts), capacity), cell)
            cells["id"][node, slot] = order[positions] + first_id
            cells["box"][node, slot] = boxes[order[positions]]
            blobs = np.zeros((len(block_counts), node_size), dtype=np.uint8)
            blobs[:, 2:4] = block_counts.astype(">u2").view(np.uint8).reshape(-1, 2)
            if depth == len(levels) - 1:
                blobs[0, 0:2] = np.array([depth], ">u2").view(np.uint8)
            blobs[:, 4 : 4 + 24 * capacity] = cells.view(np.uint8).reshape(len(block_counts), -1)
            numbers = range(first[depth] + nodes.start, first[depth] + nodes.stop)
            _insert_rows(connection, f"{rtree}_node", ["nodeno", "data"], [numbers, blobs])
    for depth in range(1, len(levels)):
        _, order, counts = levels[depth]
        parents = np.repeat(np.arange(first[depth], first[depth] + len(counts)), counts)
        _insert_rows(connection, f"{rtree}_parent", ["nodeno", "parentnode"], [order + first[depth - 1], parents])


def _index_boxes(envelopes):
    """The R-tree boxes of ``envelopes`` (rows ``min_x, max_x, min_y, max_y``): float32, rounded
    outwards, as SQLite stores them."""
    lower = envelopes[:, [0, 2]].astype(np.float32)
    upper = envelopes[:, [1, 3]].astype(np.float32)
    lower = np.where(lower > envelopes[:, [0, 2]], np.nextafter(lower, np.float32(-np.inf)), lower)
    upper = np.where(upper < envelopes[:, [1, 3]], np.nextafter(upper, np.float32(np.inf)), upper)
    return np.column_stack([lower[:, 0], upper[:, 0], lower[:, 1], upper[:, 1]])


def _str_packing(boxes, capacity):
    """Sort-Tile-Recursive packing of ``boxes`` into nodes of ``capacity``: vertical slices by box
    centre x, then runs of ``capacity`` boxes by centre y within each slice, nodes numbered slice
    by slice.  Returns the boxes' indices in node order (ascending within a node) and the number
    of boxes of each node."""
    n = len(boxes)
    n_nodes = -(-n // capacity)
    per_slice = int(np.ceil(np.sqrt(n_nodes))) * capacity
    order = np.argsort(boxes[:, 0] + boxes[:, 1], kind="stable")
    counts = []
    # A slice at a time: its boxes by centre y (ties by index), then each node's by index.
    for start in range(0, n, per_slice):
        members = np.sort(order[start : start + per_slice])
        members = members[np.argsort(boxes[members, 2] + boxes[members, 3], kind="stable")]
        full = len(members) // capacity * capacity
        members[:full].reshape(-1, capacity).sort(axis=1)
        members[full:].sort()
        order[start : start + len(members)] = members
        counts += [capacity] * (full // capacity) + ([len(members) - full] if len(members) > full else [])
    return order, np.array(counts, dtype=np.int64)


def _node_blocks(counts, capacity):
    """The nodes of a level a block at a time: slices of nodes and of their entries in node order,
    about :data:`ROWS_PER_BATCH` entries each."""
    ends = np.cumsum(counts)
    nodes_per_block = max(1, ROWS_PER_BATCH // capacity)
    for start in range(0, len(counts), nodes_per_block):
        stop = min(start + nodes_per_block, len(counts))
        yield slice(start, stop), slice(int(ends[start - 1]) if start else 0, int(ends[stop - 1]))


def _node_boxes(boxes, order, counts, capacity):
    """The box of each node of a level: the union of its entries' ``boxes``."""
    union = np.empty((len(counts), 4), dtype=boxes.dtype)
    for nodes, positions in _node_blocks(counts, capacity):
        entries = boxes[order[positions]]
        starts = np.cumsum(counts[nodes]) - counts[nodes]
        for column, reduce in enumerate((np.minimum, np.maximum, np.minimum, np.maximum)):
            union[nodes, column] = reduce.reduceat(entries[:, column], starts)
    return union


def _insert_rows(connection, table, names, columns):
    """Insert rows given as ``columns`` (one per name in ``names``: sequences of Python values or
    arrays, as for :func:`_sql_values`) into ``table``, as many rows per statement as
    :data:`_PARAMETERS_PER_INSERT` allows: sqlite3 then pays its cost per statement (a Python
    call, a reset and a step) once per many rows.  Python values are made a block of rows at a
    time, so memory is bounded by the block, not by the table."""
    count, width = len(columns[0]), len(names)
    rows_per_insert = max(1, _PARAMETERS_PER_INSERT // width)
    rows_per_block = max(1, ROWS_PER_BATCH // rows_per_insert) * rows_per_insert
    head = f"INSERT INTO {quoted(table)} ({', '.join(map(quoted, names))}) VALUES "
    row = f"({', '.join('?' * width)})"
    whole = count // rows_per_insert * rows_per_insert

    def values(start, stop):
        return list(chain.from_iterable(zip(*(_sql_values(column[start:stop]) for column in columns))))

    def statements():
        step = rows_per_insert * width
        for start in range(0, whole, rows_per_block):
            block = values(start, min(start + rows_per_block, whole))
            for k in range(0, len(block), step):
                yield block[k : k + step]

    if whole:
        connection.executemany(head + ", ".join([row] * rows_per_insert), statements())
    if whole < count:
        connection.execute(head + ", ".join([row] * (count - whole)), values(whole, count))


def _sql_values(values):
    """A block of a column as Python values for sqlite3: a Python sequence as it is; of an array,
    the rows of a 2-D uint8 one as blobs, NaN and masked entries as None."""
    if not isinstance(values, np.ndarray):
        return values
    if values.ndim == 2:
        data, width = values.tobytes(), values.shape[1]
        return [data[k : k + width] for k in range(0, len(data), width)]
    missing = np.ma.getmaskarray(values) if np.ma.isMaskedArray(values) else None
    values = np.ma.getdata(values)
    if values.dtype.kind == "f":
        missing = np.isnan(values) if missing is None else missing | np.isnan(values)
    python = values.tolist()
    if missing is not None:
        for index in np.flatnonzero(missing).tolist():
            python[index] = None
    return python
