"""Core results as QGIS fields and features, ready for a feature sink.

Each output layer of a TIN is a :class:`LayerRows` (``triangle_rows``, ``vertex_rows``): its
fields and columns, from which both the feature sink's ``QgsFeature`` rows and the direct
GeoPackage writer's blobs are made.  The sample layer has a ``sample_fields`` function declaring
its attribute table and a ``sample_features`` function yielding one ``QgsFeature`` per row.
"""

from dataclasses import dataclass

import numpy as np
from qgis.core import QgsFeature, QgsField, QgsFields, QgsGeometry

from ..core.gpkg import point_z_blobs, polygon_z_blobs
from .compat import FIELD_DOUBLE, FIELD_INT

_CHUNK_ROWS = 1 << 16


def _fields(*definitions):
    fields = QgsFields()
    for name, field_type in definitions:
        fields.append(QgsField(name, field_type))
    return fields


@dataclass(frozen=True)
class LayerRows:
    """The content of an output layer, written the same way by a feature sink and by the direct
    GeoPackage writer: ``coordinates`` are triangle corners (m, 3, xyz) for ``PolygonZ`` or
    points (n, xyz) for ``PointZ``; ``columns`` hold one array per field, in field order."""

    fields: QgsFields
    geometry: str
    coordinates: np.ndarray
    columns: tuple

    def __len__(self):
        return len(self.coordinates)

    def features(self):
        """One ``QgsFeature`` per row."""
        if self.geometry == "PolygonZ":
            geometries = lambda part: _triangles(self.coordinates[part])  # noqa: E731
        else:
            geometries = lambda part: _points(*self.coordinates[part].T)  # noqa: E731
        return _features(self.fields, geometries, self.columns)

    def named_columns(self):
        """``(name, array)`` of every field, for :func:`..core.gpkg.write_layer`."""
        return [(field.name(), column) for field, column in zip(self.fields, self.columns)]

    def blobs(self, srs_id, part):
        """GeoPackage geometry blobs of the rows in the slice ``part``."""
        if self.geometry == "PolygonZ":
            return polygon_z_blobs(srs_id, self.coordinates[part])
        return point_z_blobs(srs_id, self.coordinates[part])


_TRIANGLE_FIELDS = (
    ("tri_id", FIELD_INT),
    ("v1", FIELD_INT),
    ("v2", FIELD_INT),
    ("v3", FIELD_INT),
    ("max_error", FIELD_DOUBLE),
    ("n_samples", FIELD_INT),
    ("slope_deg", FIELD_DOUBLE),
    ("aspect_deg", FIELD_DOUBLE),
)


def _triangle_columns(tin):
    triangles = tin.triangles
    return (
        np.arange(len(triangles)),
        triangles[:, 0],
        triangles[:, 1],
        triangles[:, 2],
        tin.triangle_max_error,
        tin.triangle_n_samples,
        tin.slope_deg,
        tin.aspect_deg,
    )


def triangle_rows(tin):
    """The TIN layer of the core ``Tin`` ``tin``: one PolygonZ row per triangle, with the
    triangle fields and ``over_void``, and ``patch_id`` for a TIN of the partition method."""
    definitions = _TRIANGLE_FIELDS + (("over_void", FIELD_INT),)
    columns = _triangle_columns(tin) + (tin.triangle_over_void.astype(np.int64),)
    patch = getattr(tin, "triangle_patch", None)
    if patch is not None:  # the partition method's planar patches, NULL outside them
        definitions += (("patch_id", FIELD_INT),)
        columns += (np.ma.masked_less(patch, 0),)
    return LayerRows(_fields(*definitions), "PolygonZ", tin.vertices[tin.triangles], columns)


def triangle_fields_with_void():
    """The TIN layer's fields with ``over_void``, as :func:`triangle_rows` writes them."""
    return _fields(*_TRIANGLE_FIELDS, ("over_void", FIELD_INT))


def block_triangle_rows(block):
    """The TIN layer's rows of one tile of a tiled run (a core ``TinBlock``): the fields of
    :func:`triangle_rows`, with global vertex ids."""
    return LayerRows(triangle_fields_with_void(), "PolygonZ", block.corners, block.triangle_columns())


def block_vertex_rows(block):
    """The vertex layer's rows a tile of a tiled run adds (a core ``TinBlock``), as :func:`vertex_rows`."""
    return LayerRows(vertex_fields(), "PointZ", block.xyz, block.vertex_columns())


def vertex_fields():
    """The vertex layer's fields."""
    return _fields(
        ("vertex_id", FIELD_INT),
        ("z", FIELD_DOUBLE),
        ("sample_z", FIELD_DOUBLE),
        ("row", FIELD_INT),
        ("col", FIELD_INT),
    )


def vertex_rows(tin):
    """The vertex layer of the core ``Tin`` ``tin``: the chosen ``z`` and the DEM's ``sample_z``
    (NULL on nodata cells)."""
    columns = (np.arange(len(tin.vertices)), tin.vertices[:, 2], tin.sample_z, tin.vertex_row, tin.vertex_col)
    return LayerRows(vertex_fields(), "PointZ", tin.vertices, columns)


def sample_fields():
    """Attributes of the DEM sample layer."""
    return _fields(("z", FIELD_DOUBLE), ("row", FIELD_INT), ("col", FIELD_INT))


def sample_features(samples, fields):
    """PointZ features of the core ``Samples`` ``samples``."""
    x, y, z = samples.x, samples.y, samples.z
    columns = (z, samples.row, samples.col)
    return _features(fields, lambda part: _points(x[part], y[part], z[part]), columns)


def point_vertex_rows(tin, point_fids):
    """The vertex layer of the core ``PointTin`` ``tin``: ``point_fid`` is the input feature at
    each vertex, from ``point_fids`` (the input feature ids in input order)."""
    fields = _fields(("vertex_id", FIELD_INT), ("z", FIELD_DOUBLE), ("point_fid", FIELD_INT))
    # A vertex of the partition method may stand where the points' grid has no point: NULL.
    point_fid = np.asarray(point_fids, dtype=np.int64)[np.maximum(tin.vertex_point, 0)]
    columns = (np.arange(len(tin.vertices)), tin.vertices[:, 2], np.ma.masked_where(tin.vertex_point < 0, point_fid))
    return LayerRows(fields, "PointZ", tin.vertices, columns)


def realistic_triangle_rows(vertices, triangles, reference_z, geographic=False):
    """The triangles of a TIN whose vertex elevations were chosen (``vertices[:, 2]``), with
    their vertex ids, the largest change of a corner from ``reference_z``, and slope (in metres
    on a ``geographic`` CRS)."""
    from ..core.slope import slope_aspect

    fields = _fields(
        ("tri_id", FIELD_INT),
        ("v1", FIELD_INT),
        ("v2", FIELD_INT),
        ("v3", FIELD_INT),
        ("max_change", FIELD_DOUBLE),
        ("slope_deg", FIELD_DOUBLE),
    )
    change = np.abs(vertices[:, 2] - reference_z)[triangles].max(axis=1)
    slope, _ = slope_aspect(vertices, triangles, geographic)
    columns = (np.arange(len(triangles)), triangles[:, 0], triangles[:, 1], triangles[:, 2], change, slope)
    return LayerRows(fields, "PolygonZ", vertices[triangles], columns)


def line_z_geometry(x, y, z):
    """A LineStringZ geometry through the points ``(x, y, z)`` (arrays of one length >= 2)."""
    header = b"\x01" + (1002).to_bytes(4, "little") + len(x).to_bytes(4, "little")
    points = np.ascontiguousarray(np.column_stack([x, y, z]), dtype="<f8")
    geometry = QgsGeometry()
    geometry.fromWkb(header + points.tobytes())
    return geometry


def partition_fields():
    """Attributes of the red/blue partition layer: one row per triangle."""
    return _fields(("tri_id", FIELD_INT), ("piece_id", FIELD_INT), ("area", FIELD_DOUBLE))


def partition_features(partition, fields):
    """Polygon features of the triangles of the core ``BichromaticPartition`` ``partition``."""
    triangles = partition.triangles
    columns = (np.arange(len(triangles)), partition.triangle_piece, partition.area)
    return _features(fields, lambda part: _flat_triangles(triangles[part]), columns)


def _flat_triangles(corners):
    """Polygon geometries of triangles given by their ``corners``, shape (m, 3, xy)."""
    rings = np.concatenate([corners, corners[:, :1]], axis=1).reshape(len(corners), 8)
    return _from_wkb(_POLYGON_HEADER, rings)


def _triangles(corners):
    """PolygonZ geometries of triangles given by their ``corners``, shape (m, 3, xyz)."""
    rings = np.concatenate([corners, corners[:, :1]], axis=1).reshape(len(corners), 12)
    return _from_wkb(_POLYGON_Z_HEADER, rings)


def _points(x, y, z):
    return _from_wkb(_POINT_Z_HEADER, np.column_stack([x, y, z]))


# ISO WKB headers: little-endian byte order, geometry type (1001 PointZ, 1003 PolygonZ) and, for
# the polygon, one ring of four points.
_POINT_Z_HEADER = b"\x01" + (1001).to_bytes(4, "little")
_POLYGON_Z_HEADER = b"\x01" + (1003).to_bytes(4, "little") + (1).to_bytes(4, "little") + (4).to_bytes(4, "little")
_POLYGON_HEADER = b"\x01" + (3).to_bytes(4, "little") + (1).to_bytes(4, "little") + (4).to_bytes(4, "little")


def _from_wkb(header, coordinates):
    """Geometries whose WKB is ``header`` followed by one row of float64 ``coordinates`` each.

    Encoding all records at once in numpy is twice as fast as building QGIS geometries point by
    point.
    """
    records = np.empty((len(coordinates), len(header) + 8 * coordinates.shape[1]), dtype=np.uint8)
    records[:, : len(header)] = np.frombuffer(header, dtype=np.uint8)
    records[:, len(header) :] = np.ascontiguousarray(coordinates, dtype="<f8").view(np.uint8)
    for record in records:
        geometry = QgsGeometry()
        geometry.fromWkb(record.tobytes())
        yield geometry


def _features(fields, geometries, columns):
    """Features with attributes from ``columns`` (one array per field, in field order).

    ``geometries(part)`` gives the geometries of the rows in the slice ``part``.  Rows are
    converted a chunk at a time, so a large result is never held as Python objects all at once.
    NaN values and masked entries become NULL attributes.
    """
    for start in range(0, len(columns[0]), _CHUNK_ROWS):
        part = slice(start, start + _CHUNK_ROWS)
        rows = zip(*(_attribute_values(column[part]) for column in columns))
        for geometry, attributes in zip(geometries(part), rows):
            feature = QgsFeature(fields)
            feature.setGeometry(geometry)
            feature.setAttributes(list(attributes))
            yield feature


def _attribute_values(column):
    if np.ma.isMaskedArray(column):  # masked entries are NULL
        return [
            None if masked else value
            for value, masked in zip(column.data.tolist(), np.ma.getmaskarray(column).tolist())
        ]
    values = column.tolist()
    if column.dtype.kind == "f" and np.isnan(column).any():
        return [None if np.isnan(value) else value for value in values]
    return values
