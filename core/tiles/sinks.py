"""Where a tiled run's TIN goes, tile by tile: a GeoPackage layer, a 2DM mesh, or memory.

The run hands every sink one :class:`TinBlock` per tile, as tiles finish, in any order: the
vertices first written by that tile (numbered on from the last block's, so ids are global and
unique, and a seam's vertices come once, with the first tile that uses them) and the tile's
triangles, by global vertex id.  No sink holds the whole TIN except :class:`MemorySink`.  A sink
is a context manager: the run enters it once its input is checked, so that no output exists
before, and leaves it with the run's exception, if any, so that a failed or cancelled run leaves
no partial output.
"""

import os
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..gpkg import LayerWriter, point_z_blobs, polygon_z_blobs
from ..tin.mesh2dm import Mesh2dmWriter

TRIANGLE_FIELDS = (
    ("tri_id", np.int64),
    ("v1", np.int64),
    ("v2", np.int64),
    ("v3", np.int64),
    ("max_error", np.float64),
    ("n_samples", np.int64),
    ("slope_deg", np.float64),
    ("aspect_deg", np.float64),
    ("over_void", np.int64),
)
# Which of a triangle's edges lie on the run's breaklines, flat area outlines or boundary, only in
# the TIN layer of a run with any: bit 0 (1) for the edge v1-v2, bit 1 (2) for v2-v3, bit 2 (4) for
# v3-v1, added up (0 for none); LandXML exports write them as breaklines (..exports.landxml).  Ten
# characters at most, as every field here: a Shapefile cuts longer names.
CONSTRAINED_FIELD = ("constraint", np.int64)
VERTEX_FIELDS = (
    ("vertex_id", np.int64),
    ("z", np.float64),
    ("sample_z", np.float64),
    ("row", np.int64),
    ("col", np.int64),
)


@dataclass(frozen=True)
class TinBlock:
    """The part of a TIN that one tile adds.

    Attributes
    ----------
    vertex_id : ndarray of int64, shape (n,)
        Global ids of the vertices written first here: consecutive, after the previous block's.
    xyz : ndarray of float64, shape (n, 3)
        World coordinates and chosen elevation.
    sample_z : ndarray of float64, shape (n,)
        DEM value at each vertex's cell, NaN on nodata.
    row, col : ndarray of int64, shape (n,)
        The vertices' cells.
    triangle_id : ndarray of int64, shape (m,)
        Global triangle ids, consecutive.
    triangles : ndarray of int64, shape (m, 3)
        Global vertex ids, counter-clockwise in world x, y.
    corners : ndarray of float64, shape (m, 3, 3)
        The triangles' corners, world x, y, z.
    max_error, n_samples, slope_deg, aspect_deg, over_void : ndarray, shape (m,)
        As :class:`..tin.grid_tin.Tin` has them, measured on the tile.
    constraint : ndarray of int64, shape (m,), or None
        The :data:`CONSTRAINED_FIELD` bits of a run with constraints, None without.
    """

    vertex_id: np.ndarray
    xyz: np.ndarray
    sample_z: np.ndarray
    row: np.ndarray
    col: np.ndarray
    triangle_id: np.ndarray
    triangles: np.ndarray
    corners: np.ndarray
    max_error: np.ndarray
    n_samples: np.ndarray
    slope_deg: np.ndarray
    aspect_deg: np.ndarray
    over_void: np.ndarray
    constraint: Optional[np.ndarray] = None

    @classmethod
    def of_vertices(cls, vertex_id, xyz, sample_z, row, col, constrained=False):
        """A block of vertices of no triangle (lone valid cells), with the ``constraint`` column of
        a ``constrained`` run."""
        none = np.zeros(0)
        return cls(
            vertex_id=vertex_id,
            xyz=xyz,
            sample_z=sample_z,
            row=row,
            col=col,
            triangle_id=np.zeros(0, np.int64),
            triangles=np.zeros((0, 3), np.int64),
            corners=np.zeros((0, 3, 3)),
            max_error=none,
            n_samples=np.zeros(0, np.int64),
            slope_deg=none,
            aspect_deg=none,
            over_void=np.zeros(0, bool),
            constraint=np.zeros(0, np.int64) if constrained else None,
        )

    def triangle_columns(self):
        """The triangle layer's attributes, in :data:`TRIANGLE_FIELDS` order, then ``constraint``
        if the block has it."""
        t = self.triangles
        columns = (
            self.triangle_id,
            t[:, 0],
            t[:, 1],
            t[:, 2],
            self.max_error,
            self.n_samples,
            self.slope_deg,
            self.aspect_deg,
            self.over_void.astype(np.int64),
        )
        return columns if self.constraint is None else columns + (self.constraint,)

    def vertex_columns(self):
        """The vertex layer's attributes, in :data:`VERTEX_FIELDS` order."""
        return self.vertex_id, self.xyz[:, 2], self.sample_z, self.row, self.col


class GeoPackageSink:
    """The triangles (``part="triangles"``, PolygonZ) or the vertices (``part="vertices"``, PointZ)
    of the TIN as a layer of a GeoPackage, rows appended tile by tile in one transaction
    (:class:`..gpkg.LayerWriter`).  With ``replace_file`` the file is made anew, else the layer is
    added to the file (replacing one of that name); either way it is staged and published only when
    the run succeeds, so a failure leaves the file as it was.  ``outputs`` is the run's
    :class:`..outputs.OutputSet`, to publish it with the run's other outputs; None publishes it when
    the sink closes.  ``style``, a :class:`..gpkg.LayerStyle`, is stored as the layer's default.  The
    triangles of a ``constrained`` run have :data:`CONSTRAINED_FIELD` too."""

    def __init__(
        self, path, layer, srs_wkt="", part="triangles", replace_file=True, outputs=None, style=None, constrained=False
    ):
        self.path, self.layer, self.srs_wkt, self.part, self.replace_file = (
            os.fspath(path),
            layer,
            srs_wkt,
            part,
            replace_file,
        )
        self.outputs, self.style, self.constrained = outputs, style, constrained

    def __enter__(self):
        fields = TRIANGLE_FIELDS if self.part == "triangles" else VERTEX_FIELDS
        if self.constrained and self.part == "triangles":
            fields += (CONSTRAINED_FIELD,)
        geometry = "PolygonZ" if self.part == "triangles" else "PointZ"
        self._writer = LayerWriter(
            self.path,
            self.layer,
            self.srs_wkt,
            geometry,
            list(fields),
            self.replace_file,
            outputs=self.outputs,
            style=self.style,
        )
        return self

    def add(self, block):
        writer = self._writer
        if self.part == "triangles":
            writer.append(polygon_z_blobs(writer.srs_id, block.corners), block.triangle_columns())
        else:
            writer.append(point_z_blobs(writer.srs_id, block.xyz), block.vertex_columns())

    def __exit__(self, kind, value, traceback):
        self._writer.__exit__(kind, value, traceback)
        return False


class Mesh2dmSink:
    """The TIN as a MESH2D file (:class:`..tin.mesh2dm.Mesh2dmWriter`): node ids are the global
    vertex ids plus one; staged like :class:`GeoPackageSink`, with ``outputs`` as there."""

    def __init__(self, path, outputs=None):
        self.path, self.outputs = os.fspath(path), outputs

    def __enter__(self):
        self._writer = Mesh2dmWriter(self.path, outputs=self.outputs)
        return self

    def add(self, block):
        self._writer.add(block.xyz, block.triangles)

    def __exit__(self, kind, value, traceback):
        return self._writer.__exit__(kind, value, traceback)


class MemorySink:
    """Every block kept, for a TIN small enough to hold (tests, small rasters): see :meth:`tin`."""

    def __enter__(self):
        self.blocks = []
        return self

    def add(self, block):
        self.blocks.append(block)

    def __exit__(self, kind, value, traceback):
        return False

    def tin(self, result):
        """The whole TIN as a :class:`..tin.grid_tin.Tin`, with the run's ``result``
        (:class:`.raster_tin.RasterTin`) for its summary fields."""
        from ..tin.grid_tin import Tin

        def stacked(name, width=None):
            parts = [getattr(b, name) for b in self.blocks]
            return np.concatenate(parts) if parts else np.zeros((0, width) if width else 0)

        order = np.argsort(stacked("vertex_id"))
        triangle_order = np.argsort(stacked("triangle_id"))
        return Tin(
            vertices=stacked("xyz", 3)[order],
            vertex_row=stacked("row")[order].astype(np.int64),
            vertex_col=stacked("col")[order].astype(np.int64),
            sample_z=stacked("sample_z")[order],
            triangles=stacked("triangles", 3)[triangle_order].astype(np.int64),
            triangle_max_error=stacked("max_error")[triangle_order],
            triangle_n_samples=stacked("n_samples")[triangle_order].astype(np.int64),
            triangle_over_void=stacked("over_void")[triangle_order].astype(bool),
            slope_deg=stacked("slope_deg")[triangle_order],
            aspect_deg=stacked("aspect_deg")[triangle_order],
            max_error=result.max_error,
            tolerance=result.tolerance,
            within_tolerance=result.within_tolerance,
            n_samples=result.n_samples,
            n_uncovered=result.n_uncovered,
            method=result.method,
            nodata_mode=result.nodata_mode,
        )
