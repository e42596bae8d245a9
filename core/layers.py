"""The layers of a TIN as plain data: their fields, geometries and columns, ready to write.

A layer is a :class:`LayerRows`: its fields as ``(name, dtype)`` pairs (integer dtypes are
INTEGER fields, floating-point ones REAL), its geometry (``PolygonZ`` or ``PointZ``), the
coordinates of its rows and one column of values per field.  The triangle and vertex layers of a
whole TIN (:func:`triangle_rows`, :func:`vertex_rows`) and of one tile of a tiled run
(:func:`block_triangle_rows`, :func:`block_vertex_rows`) have the fields a tiled run's blocks
declare (:data:`.tiles.sinks.TRIANGLE_FIELDS`, :data:`.tiles.sinks.VERTEX_FIELDS`), so that both
runs write the same layers.  :func:`write_rows` writes one into a GeoPackage
(:func:`.gpkg.write_layer`); the QGIS plugin makes its fields and features from the same rows.
"""

from dataclasses import dataclass

import numpy as np

from .gpkg import point_z_blobs, polygon_z_blobs, write_layer
from .slope import slope_aspect
from .tiles.sinks import CONSTRAINED_FIELD, TRIANGLE_FIELDS, VERTEX_FIELDS

# The partition method's planar patch of each triangle (NULL outside patches).
PATCH_FIELD = ("patch_id", np.int64)
SAMPLE_FIELDS = (("z", np.float64), ("row", np.int64), ("col", np.int64))
# Layers of other TINs: the TIN layer's ids (vertex_id and z; tri_id, v1, v2, v3) and their own fields.
POINT_VERTEX_FIELDS = VERTEX_FIELDS[:2] + (("point_fid", np.int64),)
REALISTIC_TRIANGLE_FIELDS = TRIANGLE_FIELDS[:4] + (("max_change", np.float64), ("slope_deg", np.float64))


@dataclass(frozen=True)
class LayerRows:
    """The content of a layer.

    Attributes
    ----------
    fields : tuple of (name, dtype)
        The attribute fields, in order.
    geometry : {"PolygonZ", "PointZ"}
    coordinates : ndarray of float64
        Triangle corners (m, 3, xyz) for ``PolygonZ``, points (n, xyz) for ``PointZ``.
    columns : tuple of ndarray
        One array of values per field, in field order; NaN and masked entries are NULL.
    """

    fields: tuple
    geometry: str
    coordinates: np.ndarray
    columns: tuple

    def __len__(self):
        return len(self.coordinates)

    def named_columns(self):
        """``(name, array)`` of every field, for :func:`.gpkg.write_layer`."""
        return [(name, column) for (name, _), column in zip(self.fields, self.columns)]

    def blobs(self, srs_id, part):
        """GeoPackage geometry blobs of the rows in the slice ``part``."""
        if self.geometry == "PolygonZ":
            return polygon_z_blobs(srs_id, self.coordinates[part])
        return point_z_blobs(srs_id, self.coordinates[part])


def triangle_rows(tin):
    """The TIN layer of the core ``Tin`` ``tin``: one PolygonZ row per triangle, with the
    triangle fields, for a TIN of the partition method ``patch_id`` and, for a TIN made with
    constraints (a ``ConstrainedTin``), ``constraint``."""
    triangles = tin.triangles
    fields = TRIANGLE_FIELDS
    columns = (
        np.arange(len(triangles)),
        triangles[:, 0],
        triangles[:, 1],
        triangles[:, 2],
        tin.triangle_max_error,
        tin.triangle_n_samples,
        tin.slope_deg,
        tin.aspect_deg,
        tin.triangle_over_void.astype(np.int64),
    )
    patch = getattr(tin, "triangle_patch", None)
    if patch is not None:
        fields += (PATCH_FIELD,)
        columns += (np.ma.masked_less(patch, 0),)
    constrained = getattr(tin, "triangle_constrained", None)
    if constrained is not None:
        fields += (CONSTRAINED_FIELD,)
        columns += (np.asarray(constrained, dtype=np.int64),)
    return LayerRows(fields, "PolygonZ", tin.vertices[triangles], columns)


def vertex_rows(tin):
    """The vertex layer of the core ``Tin`` ``tin``: the chosen ``z`` and the DEM's ``sample_z``
    (NULL on nodata cells)."""
    columns = (np.arange(len(tin.vertices)), tin.vertices[:, 2], tin.sample_z, tin.vertex_row, tin.vertex_col)
    return LayerRows(VERTEX_FIELDS, "PointZ", tin.vertices, columns)


def block_triangle_rows(block):
    """The TIN layer's rows of one tile of a tiled run (a ``TinBlock``), with global vertex ids,
    and ``constraint`` in a run with constraints."""
    fields = TRIANGLE_FIELDS if block.constraint is None else TRIANGLE_FIELDS + (CONSTRAINED_FIELD,)
    return LayerRows(fields, "PolygonZ", block.corners, block.triangle_columns())


def block_vertex_rows(block):
    """The vertex layer's rows that one tile of a tiled run adds (a ``TinBlock``)."""
    return LayerRows(VERTEX_FIELDS, "PointZ", block.xyz, block.vertex_columns())


def sample_rows(samples):
    """The DEM sample layer of the core ``Samples`` ``samples``: one PointZ row per sample."""
    xyz = np.column_stack([samples.x, samples.y, samples.z])
    return LayerRows(SAMPLE_FIELDS, "PointZ", xyz, (samples.z, samples.row, samples.col))


def point_vertex_rows(tin, point_fids):
    """The vertex layer of the core ``PointTin`` ``tin``: ``point_fid`` is the input feature at
    each vertex, from ``point_fids`` (the input feature ids in input order)."""
    # A vertex of the partition method may stand where the points' grid has no point: NULL.
    point_fid = np.asarray(point_fids, dtype=np.int64)[np.maximum(tin.vertex_point, 0)]
    columns = (np.arange(len(tin.vertices)), tin.vertices[:, 2], np.ma.masked_where(tin.vertex_point < 0, point_fid))
    return LayerRows(POINT_VERTEX_FIELDS, "PointZ", tin.vertices, columns)


def realistic_triangle_rows(vertices, triangles, reference_z, geographic=False):
    """The triangles of a TIN whose vertex elevations were chosen (``vertices[:, 2]``), with
    their vertex ids, the largest change of a corner from ``reference_z``, and slope (in metres
    on a ``geographic`` CRS)."""
    change = np.abs(vertices[:, 2] - reference_z)[triangles].max(axis=1)
    slope, _ = slope_aspect(vertices, triangles, geographic)
    columns = (np.arange(len(triangles)), triangles[:, 0], triangles[:, 1], triangles[:, 2], change, slope)
    return LayerRows(REALISTIC_TRIANGLE_FIELDS, "PolygonZ", vertices[triangles], columns)


def write_rows(path, layer, srs_wkt, rows, replace_file, outputs=None, progress=None, is_cancelled=None, style=None):
    """Write the :class:`LayerRows` ``rows`` as the layer ``layer`` of the GeoPackage ``path``
    (:func:`.gpkg.write_layer`, whose parameters these are); returns the layer's id."""
    return write_layer(
        path,
        layer,
        srs_wkt,
        rows.geometry,
        rows.named_columns(),
        rows.blobs,
        replace_file,
        progress=progress,
        is_cancelled=is_cancelled,
        outputs=outputs,
        style=style,
    )
