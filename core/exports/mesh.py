"""The one input of every exporter: a TIN as an indexed triangle mesh, and its local metre frame.

:class:`ExportMesh` holds shared vertices (``x, y, z`` in the layer's CRS units) and triangles
of vertex indices, every one counter-clockwise seen from above (the constructor turns the others
round, so no writer has to).  :meth:`ExportMesh.from_corners` makes one from the triangle corners
:func:`~dem_simplifier.core.report.triangles.read_triangle_corners` reads, of this library's TINs
or of any other tool's: corners equal in all three coordinates become one vertex.

3D formats want small coordinates in metres (glTF and STL store float32, which keeps only 0.5 m
of a UTM northing): :meth:`ExportMesh.local_frame` gives the positions in metres, x east, y north,
z up, about an origin at the bounding box's centre in x and y and at its lowest z, so that the
ground stands on z = 0.  In a geographic CRS, whose x and y are angles, that frame is the local
east-north-up tangent plane at the origin, on the CRS's ellipsoid (z taken as the height above it:
the frame is local, the difference to the geoid shifts all of it alike).
"""

import dataclasses
import math

import numpy as np

from ..errors import InputError

# The default colour ramp of per-vertex values, low to high: (fraction, red, green, blue), a
# hypsometric ramp from lowland green through tan to snow white.
TERRAIN_RAMP = (
    (0.0, 38, 115, 77),
    (0.25, 134, 179, 89),
    (0.5, 230, 214, 140),
    (0.75, 166, 120, 77),
    (1.0, 250, 250, 250),
)


@dataclasses.dataclass(frozen=True, eq=False)
class ExportMesh:
    """A TIN as shared vertices and triangles of their indices.

    Attributes
    ----------
    vertices : ndarray of float64, shape (n, 3)
        ``x, y, z`` in the CRS's units (z in its own, see ``z_metres``).
    triangles : ndarray of int64, shape (m, 3)
        Vertex indices of each triangle, counter-clockwise seen from above (turned so on
        construction; a triangle of no area in plan, a vertical one, is kept as given).
    crs_wkt : str
        The CRS of x and y as WKT; empty when unknown, and x and y are then taken as metres.
    z_metres : float
        Metres per unit of z (1 for metres, 0.3048 for feet), for the local metre frame.
    values : ndarray of float64, shape (n,), optional
        A value per vertex (e.g. a field of the layer), for the writers' colour ramp.

    Raises
    ------
    InputError
        For arrays of the wrong shape, non-finite coordinates, indices out of range, no triangle,
        or a ``z_metres`` that is not a positive number.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    crs_wkt: str = ""
    z_metres: float = 1.0
    values: np.ndarray | None = None

    def __post_init__(self):
        vertices = np.array(self.vertices, dtype=np.float64)
        triangles = np.array(self.triangles, dtype=np.int64)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise InputError(f"the mesh's vertices have the shape {vertices.shape}: give an (n, 3) array of x, y, z")
        if triangles.ndim != 2 or triangles.shape[1] != 3 or len(triangles) == 0:
            raise InputError(
                f"the mesh's triangles have the shape {triangles.shape}: give an (m, 3) array of vertex indices, m > 0"
            )
        if not np.isfinite(vertices).all():
            raise InputError("the mesh has vertices with NaN or infinite coordinates: remove them or fill the holes")
        if triangles.min() < 0 or triangles.max() >= len(vertices):
            raise InputError(
                f"the mesh's triangles index vertices outside 0…{len(vertices) - 1}: give indices into its vertices"
            )
        if not (math.isfinite(self.z_metres) and self.z_metres > 0):
            raise InputError(f"z_metres is {self.z_metres}: give the metres per z unit, a positive number")
        values = None
        if self.values is not None:
            values = np.array(self.values, dtype=np.float64).reshape(-1)
            if len(values) != len(vertices):
                raise InputError(f"the mesh has {len(vertices)} vertices but {len(values)} values: give one per vertex")
        turned = _plan_areas(vertices, triangles) < 0
        triangles[turned] = triangles[turned][:, ::-1]
        for name, array in (("vertices", vertices), ("triangles", triangles), ("values", values)):
            if array is not None:
                array.setflags(write=False)
            object.__setattr__(self, name, array)

    @classmethod
    def from_corners(cls, corners, crs_wkt="", z_metres=1.0, corner_values=None):
        """The mesh of triangles given by their corners, corners equal in x, y and z merged into one vertex.

        Parameters
        ----------
        corners : array_like of float, shape (m, 3, 3)
            ``x, y, z`` of the three corners of each triangle, as
            :func:`~dem_simplifier.core.report.triangles.read_triangle_corners` returns them.
        crs_wkt, z_metres
            As for the class.
        corner_values : array_like of float, shape (m, 3) or (m,), optional
            A value per corner (or per triangle); a vertex gets the mean of its corners' values.

        Triangles with two equal corners (no triangle at all) are left out.
        """
        corners = np.asarray(corners, dtype=np.float64)
        if corners.ndim != 3 or corners.shape[1:] != (3, 3):
            raise InputError(f"triangle corners have the shape {corners.shape}: give an (m, 3, 3) array")
        if not np.isfinite(corners).all():
            raise InputError("triangle corners with NaN or infinite coordinates: remove those triangles")
        vertices, inverse = _distinct_rows(corners.reshape(-1, 3))
        triangles = inverse.reshape(-1, 3)
        whole = (triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2])
        whole &= triangles[:, 2] != triangles[:, 0]
        if not whole.any():
            raise InputError("every triangle has two equal corners: give a layer of real triangles")
        # Flattened: numpy 2's inverse of a 2-D array keeps its shape, numpy 1's is flat.
        used, triangles = np.unique(triangles[whole].reshape(-1), return_inverse=True)
        values = None
        if corner_values is not None:
            per_corner = np.broadcast_to(
                np.asarray(corner_values, dtype=np.float64).reshape(len(corners), -1), (len(corners), 3)
            )[whole]
            values = np.bincount(triangles, per_corner.reshape(-1), len(used)) / np.bincount(triangles, None, len(used))
        return cls(vertices[used], triangles.reshape(-1, 3), crs_wkt, z_metres, values)

    def exaggerated(self, z_factor):
        """This mesh with its heights multiplied by ``z_factor`` about its lowest z, which stays
        where it is (so that the local frame's origin, and the georeference, do not move)."""
        if not (math.isfinite(z_factor) and z_factor > 0):
            raise InputError(f"the vertical exaggeration is {z_factor}: give a positive factor (1 for none)")
        vertices = self.vertices.copy()
        lowest = vertices[:, 2].min()
        vertices[:, 2] = lowest + (vertices[:, 2] - lowest) * z_factor
        return dataclasses.replace(self, vertices=vertices)

    @property
    def origin(self):
        """The local frame's origin in the CRS's coordinates: the bounding box's centre in x and
        y, its lowest z."""
        low, high = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])

    @property
    def geographic(self):
        """Whether x and y are longitude and latitude (``crs_wkt`` names a geographic CRS)."""
        srs = _spatial_reference(self.crs_wkt)
        return bool(srs is not None and srs.IsGeographic())

    def local_frame(self):
        """The vertices in metres about :attr:`origin`: x east, y north, z up, float64, shape (n, 3).

        Raises
        ------
        InputError
            When ``crs_wkt`` is not a CRS GDAL reads.
        """
        srs = _spatial_reference(self.crs_wkt)
        origin = self.origin
        if srs is not None and srs.IsGeographic():
            return _east_north_up(self.vertices, origin, srs, self.z_metres)
        xy_metres = srs.GetLinearUnits() if srs is not None else 1.0
        return (self.vertices - origin) * np.array([xy_metres, xy_metres, self.z_metres])

    def epsg(self):
        """The EPSG code of ``crs_wkt``, or None when it has none (or no CRS is given)."""
        srs = _spatial_reference(self.crs_wkt)
        if srs is None:
            return None
        srs.AutoIdentifyEPSG()
        code = srs.GetAuthorityCode(None) if (srs.GetAuthorityName(None) or "").upper() == "EPSG" else None
        return int(code) if code else None


def georeference(mesh, z_factor=1.0):
    """What a file records to place its local frame back on the map: the origin in the CRS's
    coordinates, the CRS (WKT, and its EPSG code when it has one), the frame, the metres per z
    unit and the vertical exaggeration ``z_factor`` applied about the origin's z."""
    frame = (
        "east-north-up tangent plane at the origin, on the CRS's ellipsoid"
        if mesh.geographic
        else "the CRS's x and y and the z, shifted to the origin and scaled to metres"
    )
    record = {
        "origin": [float(value) for value in mesh.origin],
        "frame": frame,
        "z_metres": float(mesh.z_metres),
        "vertical_exaggeration": float(z_factor),
        "crs_wkt": mesh.crs_wkt,
    }
    epsg = mesh.epsg()
    if epsg is not None:
        record["epsg"] = epsg
    return record


def y_up(local):
    """Local-frame vectors (x east, y north, z up) in the axes of Y-up formats (glTF, OBJ):
    x east, y up, z south, a rotation, so that triangles keep their winding."""
    return np.stack([local[:, 0], local[:, 2], -local[:, 1]], axis=1)


def face_normals(positions, triangles):
    """Each triangle's normal times twice its area, shape (m, 3): its corners counter-clockwise
    seen from the side the normal points to."""
    corners = positions[triangles]
    return np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])


def unit_vectors(vectors):
    """``vectors`` scaled to length 1; a zero vector becomes (0, 0, 1), up."""
    lengths = np.linalg.norm(vectors, axis=1, keepdims=True)
    units = np.divide(vectors, lengths, out=np.zeros_like(vectors), where=lengths > 0)
    units[lengths[:, 0] == 0] = (0.0, 0.0, 1.0)
    return units


def vertex_normals(positions, triangles):
    """Unit normals at the vertices, each the area-weighted mean of its triangles' normals."""
    weighted = face_normals(positions, triangles)
    sums = np.zeros_like(positions, dtype=np.float64)
    for axis in range(3):
        sums[:, axis] = np.bincount(triangles.reshape(-1), np.repeat(weighted[:, axis], 3), len(positions))
    return unit_vectors(sums)


def vertex_colours(mesh, colours=None, ramp=TERRAIN_RAMP):
    """The 8-bit RGB colour of each vertex, shape (n, 3) uint8, or None for no colour.

    ``colours`` given (an (n, 3) array of 0…255) are taken as they are; otherwise the mesh's
    ``values`` are stretched from their minimum to their maximum over ``ramp``, stops of
    (fraction, red, green, blue).

    Raises
    ------
    InputError
        For colours of another shape than (n, 3) or outside 0…255.
    """
    if colours is not None:
        colours = np.asarray(colours)
        if colours.shape != (len(mesh.vertices), 3) or colours.min() < 0 or colours.max() > 255:
            raise InputError(
                f"vertex colours of the shape {colours.shape}: give an ({len(mesh.vertices)}, 3) array of 0…255"
            )
        return np.rint(colours).astype(np.uint8)
    if mesh.values is None:
        return None
    values = mesh.values
    finite = np.isfinite(values)
    low, high = (values[finite].min(), values[finite].max()) if finite.any() else (0.0, 0.0)
    fractions = np.where(finite, (values - low) / (high - low) if high > low else 0.0, 0.0)
    stops = np.asarray(ramp, dtype=np.float64)
    channels = [np.interp(fractions, stops[:, 0], stops[:, channel]) for channel in (1, 2, 3)]
    return np.rint(np.stack(channels, axis=1)).astype(np.uint8)


def _distinct_rows(rows):
    """The distinct rows of ``rows`` (sorted) and the index of each row among them: np.unique's
    ``axis=0``, by a lexical sort of the columns, ten times faster on float rows."""
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    starts = np.ones(len(rows), dtype=bool)
    starts[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    inverse = np.empty(len(rows), dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return ordered[starts], inverse


def _plan_areas(vertices, triangles):
    """Twice the signed area of each triangle seen from above: positive when counter-clockwise."""
    a, b, c = (vertices[triangles[:, corner], :2] for corner in range(3))
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def _spatial_reference(crs_wkt):
    """The osr SpatialReference of ``crs_wkt`` (x, y in the GIS order), or None for none."""
    if not crs_wkt:
        return None
    from osgeo import osr

    srs = osr.SpatialReference()
    if srs.SetFromUserInput(crs_wkt) != 0:
        raise InputError("the mesh's CRS is not one GDAL reads: give its WKT (or leave it empty for none)")
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    return srs


def _east_north_up(vertices, origin, srs, z_metres):
    """Geographic ``vertices`` (longitude, latitude, height) in the east-north-up tangent frame at
    ``origin``, on the ellipsoid of ``srs``: through earth-centred coordinates, exactly."""
    radians = srs.GetAngularUnits()
    semi_major = srs.GetSemiMajor()
    inverse_flattening = srs.GetInvFlattening()
    flattening = 1.0 / inverse_flattening if inverse_flattening else 0.0
    eccentricity2 = flattening * (2.0 - flattening)

    def earth_centred(points):
        longitude, latitude = points[:, 0] * radians, points[:, 1] * radians
        height = points[:, 2] * z_metres
        normal = semi_major / np.sqrt(1.0 - eccentricity2 * np.sin(latitude) ** 2)
        return np.stack(
            [
                (normal + height) * np.cos(latitude) * np.cos(longitude),
                (normal + height) * np.cos(latitude) * np.sin(longitude),
                (normal * (1.0 - eccentricity2) + height) * np.sin(latitude),
            ],
            axis=1,
        )

    offsets = earth_centred(vertices) - earth_centred(origin[None, :])
    longitude, latitude = origin[0] * radians, origin[1] * radians
    sin_lon, cos_lon, sin_lat, cos_lat = np.sin(longitude), np.cos(longitude), np.sin(latitude), np.cos(latitude)
    rotation = np.array(
        [
            [-sin_lon, cos_lon, 0.0],
            [-sin_lat * cos_lon, -sin_lat * sin_lon, cos_lat],
            [cos_lat * cos_lon, cos_lat * sin_lon, sin_lat],
        ]
    )
    return offsets @ rotation.T
