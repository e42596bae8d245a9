"""LandXML 1.2 surfaces: a TIN as civil design software (Civil 3D, OpenRoads, 12d) imports it.

The file holds one ``<Surface>`` whose ``<Definition surfType="TIN">`` lists the mesh's vertices
as ``<P id="i">northing easting elevation</P>`` (ids from 1, in that order, as the schema's
``P`` element says) and its triangles as ``<F>i j k</F>``, in this order of the LandXML 1.2
schema (``LandXML-1.2.xsd``)::

    <LandXML xmlns="http://www.landxml.org/schema/LandXML-1.2" date time version>
      <Units><Metric|Imperial areaUnit linearUnit volumeUnit temperatureUnit pressureUnit …/></Units>
      <CoordinateSystem name epsgCode ogcWktCode/>          (when the CRS is known)
      <Application name manufacturer version timeStamp/>
      <Surfaces><Surface name>
        <SourceData><Breaklines><Breakline brkType="standard"><PntList3D>N E Z N E Z …</PntList3D>
        </Breakline>…</Breaklines></SourceData>             (when the TIN has constrained edges)
        <Definition surfType="TIN" area2DSurf area3DSurf elevMax elevMin>
        <Pnts><P id="1">N E Z</P>…</Pnts><Faces><F>1 2 3</F>…</Faces>
      </Definition></Surface></Surfaces>
    </LandXML>

The units follow the CRS's linear unit: metres (``Metric``), international or US survey feet
(``Imperial``); elevations in another unit than x and y are converted to it, as LandXML has one
linear unit for both.  The schema says nothing of the order of a face's corners; Civil 3D writes
them counter-clockwise seen from above (x east, y north), as :class:`~.mesh.ExportMesh` keeps
them, so they are written as they are.  The numbers are Python's ``repr`` of each float64, the
shortest decimal that reads back to the same value: the file holds the mesh exactly.  It is
written in blocks of points and faces (formatted in C a block at a time), never as one string.

A TIN made with breaklines, flat areas or a boundary records its constrained edges (the triangle
layer's ``constraint`` field, :data:`..layers.CONSTRAINED_FIELD`); :func:`breakline_chains` joins
them into polylines, each written as a ``<Breakline>`` of the surface's ``<SourceData>``, the
"standard" type (an ordinary breakline: civil software keeps it as a TIN edge), with its points'
northing, easting and elevation as the surface's points have them.
"""

import datetime
import math
from xml.sax.saxutils import escape

import numpy as np

from ..errors import InputError
from ..outputs import atomic_path, output_error
from .text_rows import write_rows

NAMESPACE = "http://www.landxml.org/schema/LandXML-1.2"
_SCHEMA_LOCATION = f"{NAMESPACE} http://www.landxml.org/schema/LandXML-1.2/LandXML-1.2.xsd"
# LandXML's linear units that CRSs use, by metres per unit: the unit system and the linearUnit.
_LINEAR_UNITS = (
    (1.0, "Metric", "meter"),
    (0.3048, "Imperial", "foot"),
    (1200 / 3937, "Imperial", "USSurveyFoot"),
)
# The other units each system's element requires (areaUnit … pressureUnit) or the file names
# (angles in decimal degrees), and the area unit's size in square metres.
_SYSTEM_UNITS = {
    "Metric": {
        "areaUnit": "squareMeter",
        "volumeUnit": "cubicMeter",
        "temperatureUnit": "celsius",
        "pressureUnit": "milliBars",
        "angularUnit": "decimal degrees",
        "directionUnit": "decimal degrees",
    },
    "Imperial": {
        "areaUnit": "squareFoot",
        "volumeUnit": "cubicFeet",
        "temperatureUnit": "fahrenheit",
        "pressureUnit": "inHG",
        "angularUnit": "decimal degrees",
        "directionUnit": "decimal degrees",
    },
}
_AREA_UNIT_SQUARE_METRES = {"squareMeter": 1.0, "squareFoot": 0.3048**2}
_APPLICATION = "DEM Simplifier"


def write_landxml(path, mesh, z_factor=1.0, outputs=None, surface_name="TIN", breaklines=()):
    """Write ``mesh`` as the TIN surface of a LandXML 1.2 file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.xml`` destination.
    mesh : ExportMesh
        The TIN, in a projected CRS (or none: x and y are then taken as metres).
    z_factor : float
        Vertical exaggeration, about the lowest z (1 for the true elevations civil design wants).
    outputs : OutputSet, optional
        The run's outputs, to move the file into place with them; by default it is moved into
        place when written.
    surface_name : str
        The ``<Surface>``'s name, as civil software lists it.
    breaklines : sequence of ndarray of int
        Polylines of the mesh's vertex indices (at least two each), as :func:`breakline_chains`
        gives them, written as the surface's breaklines.

    Returns
    -------
    list of str
        Notes for the user: elevations exaggerated, which civil software takes as true ones.

    Raises
    ------
    InputError
        For a geographic CRS (LandXML's northings and eastings are grid coordinates) or a linear
        unit LandXML has no name for.
    OutputError
        When the file cannot be written: ``path`` is then untouched.
    """
    mesh = mesh.exaggerated(z_factor)
    system, linear_unit, unit_metres, crs = _units(mesh)
    units = {"linearUnit": linear_unit, **_SYSTEM_UNITS[system]}
    vertices = mesh.vertices
    if mesh.z_metres != unit_metres:  # one linear unit for x, y and z
        vertices = vertices * np.array([1.0, 1.0, mesh.z_metres / unit_metres])
    area_scale = unit_metres**2 / _AREA_UNIT_SQUARE_METRES[units["areaUnit"]]
    area_2d, area_3d = (area * area_scale for area in _areas(vertices, mesh.triangles))
    now = datetime.datetime.now().replace(microsecond=0)
    root = {
        "xmlns": NAMESPACE,
        "xmlns:xsi": "http://www.w3.org/2001/XMLSchema-instance",
        "xsi:schemaLocation": _SCHEMA_LOCATION,
        "date": now.date().isoformat(),
        "time": now.time().isoformat(),
        "version": "1.2",
        "language": "English",
        "readOnly": "false",
    }
    application = {"name": _APPLICATION, "manufacturer": _APPLICATION, "timeStamp": now.isoformat()}
    definition = {
        "surfType": "TIN",
        "area2DSurf": repr(area_2d),
        "area3DSurf": repr(area_3d),
        "elevMax": repr(float(vertices[:, 2].max())),
        "elevMin": repr(float(vertices[:, 2].min())),
    }
    head = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        _tag("LandXML", root),
        f" <Units>{_tag(system, units, empty=True)}</Units>",
        *([f" {_tag('CoordinateSystem', crs, empty=True)}"] if crs is not None else []),
        f" {_tag('Application', application, empty=True)}",
        " <Surfaces>",
        f"  {_tag('Surface', {'name': surface_name})}",
    ]
    definition_head = [f"   {_tag('Definition', definition)}", "    <Pnts>\n"]
    try:
        with atomic_path(path, outputs) as temporary, open(temporary, "w", encoding="utf-8", newline="\n") as stream:
            stream.write("\n".join(head) + "\n")
            if len(breaklines):
                _write_breaklines(stream, vertices, breaklines)
            stream.write("\n".join(definition_head))
            # Northing, easting, elevation: y, x, z.
            # The ids ride along as float64, exact to 2**53, and %d writes them whole.
            points = np.column_stack([np.arange(1, len(vertices) + 1), vertices[:, [1, 0, 2]]])
            write_rows(stream, '     <P id="%d">%r %r %r</P>\n', points)
            stream.write("    </Pnts>\n    <Faces>\n")
            write_rows(stream, "     <F>%d %d %d</F>\n", mesh.triangles + 1)
            stream.write("    </Faces>\n   </Definition>\n  </Surface>\n </Surfaces>\n</LandXML>\n")
    except OSError as error:
        raise output_error(path, error) from None
    if z_factor != 1:
        return [
            f"The LandXML elevations are exaggerated {z_factor:g} times about the lowest one: civil design software "
            "takes them as true elevations; export with a vertical exaggeration of 1 for those."
        ]
    return []


def breakline_chains(mesh, edges):
    """The polylines that the edges ``edges`` of ``mesh`` make, for :func:`write_landxml`.

    Parameters
    ----------
    mesh : ExportMesh
    edges : ndarray of float64, shape (k, 2, 3)
        The ``x, y, z`` of both ends of every constrained edge, as the triangle corners have them
        (:func:`constrained_edges`); an edge given twice (by both its triangles) counts once.

    Returns
    -------
    list of ndarray of int64
        Vertex indices of ``mesh`` along each chain of edges: a chain runs between vertices where
        other than two edges meet (its ends, and junctions, where chains meet), and a closed loop
        (a lake's shore) comes back to its first vertex.
    """
    edges = np.asarray(edges, dtype=np.float64).reshape(-1, 2, 3)
    if len(edges) == 0:
        return []
    ids = _vertex_ids(mesh.vertices, edges.reshape(-1, 3)).reshape(-1, 2)
    pairs = np.unique(np.sort(ids[ids[:, 0] != ids[:, 1]], axis=1), axis=0).tolist()
    neighbours = {}
    for a, b in pairs:
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    unused = {(a, b) for a, b in pairs}

    def walk(start, towards):
        """The chain from ``start`` over ``towards``, on through vertices of two edges."""
        chain = [start]
        while True:
            unused.discard((min(chain[-1], towards), max(chain[-1], towards)))
            chain.append(towards)
            onward = [v for v in neighbours[towards] if (min(towards, v), max(towards, v)) in unused]
            if len(neighbours[towards]) != 2 or not onward:
                return np.array(chain, dtype=np.int64)
            towards = onward[0]

    # Chains from their ends and junctions first, then the loops, which have neither.
    chains = []
    for vertex in sorted(v for v, around in neighbours.items() if len(around) != 2):
        for towards in neighbours[vertex]:
            if (min(vertex, towards), max(vertex, towards)) in unused:
                chains.append(walk(vertex, towards))
    for a, b in pairs:
        if (a, b) in unused:
            chains.append(walk(a, b))
    return chains


def constrained_edges(corners, constrained):
    """The ends of the constrained edges of triangles given by their ``corners`` (m, 3, 3) and
    ``constrained`` (m,) bit masks: bit i set when the edge from corner i to corner (i + 1) % 3
    is constrained, the corners counter-clockwise from the first, v1
    (:data:`..layers.CONSTRAINED_FIELD`); NaN (a NULL field) sets none.  A triangle read
    clockwise was turned round by its format (a Shapefile's rings are clockwise), from the same
    first corner: it is turned back.

    Returns an ndarray of shape (k, 2, 3), for :func:`breakline_chains`.
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 3, 3)
    b, c = (corners[:, i, :2] - corners[:, 0, :2] for i in (1, 2))
    clockwise = b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0] < 0
    corners = np.where(clockwise[:, None, None], corners[:, [0, 2, 1]], corners)
    masks = np.nan_to_num(np.asarray(constrained, dtype=np.float64), nan=0.0).astype(np.int64)
    ends = [np.stack([corners[:, i], corners[:, (i + 1) % 3]], axis=1)[masks & (1 << i) != 0] for i in range(3)]
    return np.concatenate(ends).reshape(-1, 2, 3)


def _vertex_ids(vertices, points):
    """The index of each of ``points`` (k, 3) among the distinct rows ``vertices`` (n, 3)."""
    _, inverse = np.unique(np.concatenate([vertices, points]), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)  # numpy 2 keeps the input's dimensions
    vertex_of = np.full(inverse.max() + 1, -1, dtype=np.int64)
    vertex_of[inverse[: len(vertices)]] = np.arange(len(vertices))
    ids = vertex_of[inverse[len(vertices) :]]
    if (ids < 0).any():
        point = points[np.flatnonzero(ids < 0)[0]]
        raise InputError(
            f"the breakline point {tuple(point.tolist())} is no vertex of the TIN: give the TIN's own edges"
        )
    return ids


def _write_breaklines(stream, vertices, breaklines):
    """The surface's ``<SourceData>``: a standard ``<Breakline>`` along each chain of vertex indices."""
    stream.write("   <SourceData>\n    <Breaklines>\n")
    for chain in breaklines:
        stream.write('     <Breakline brkType="standard"><PntList3D>')
        # Northing, easting, elevation, as the surface's points.
        stream.write(" ".join(map(repr, vertices[chain][:, [1, 0, 2]].reshape(-1).tolist())))
        stream.write("</PntList3D></Breakline>\n")
    stream.write("    </Breaklines>\n   </SourceData>\n")


def _units(mesh):
    """The unit system, LandXML's linearUnit and its metres, and the ``<CoordinateSystem>``
    attributes (None without a CRS) of the mesh's CRS."""
    if not mesh.crs_wkt:
        return "Metric", "meter", 1.0, None
    from osgeo import osr

    srs = osr.SpatialReference()
    if srs.SetFromUserInput(mesh.crs_wkt) != 0:
        raise InputError("the TIN's CRS is not one GDAL reads: give its WKT (or none)")
    if srs.IsGeographic():
        raise InputError(
            f"the TIN is in a geographic CRS ({srs.GetName()}), in degrees, while LandXML's northings and eastings "
            "are grid coordinates: reproject the TIN to a projected CRS (its UTM zone, a national grid) and export "
            "again"
        )
    metres = srs.GetLinearUnits()
    known = [unit for unit in _LINEAR_UNITS if math.isclose(metres, unit[0], rel_tol=1e-9)]
    if not known:
        raise InputError(
            f"the TIN's CRS has the linear unit {srs.GetLinearUnitsName()} ({metres:g} m), which LandXML does not "
            "name: reproject the TIN to a CRS in metres or feet and export again"
        )
    unit_metres, system, linear_unit = known[0]
    crs = {"name": srs.GetName() or "unnamed"}
    epsg = mesh.epsg()
    if epsg is not None:
        crs["epsgCode"] = str(epsg)
    crs["ogcWktCode"] = srs.ExportToWkt()
    return system, linear_unit, unit_metres, crs


def _areas(vertices, triangles):
    """The surface's area in plan and in 3D, in square units of its coordinates."""
    vertices = vertices - vertices.min(axis=0)  # small numbers: no digits lost to a UTM northing
    a, b, c = (vertices[triangles[:, corner]] for corner in range(3))
    normals = np.cross(b - a, c - a)
    return float(np.abs(normals[:, 2]).sum() / 2), float(np.linalg.norm(normals, axis=1).sum() / 2)


def _tag(name, attributes, empty=False):
    """The start tag of ``name`` with its ``attributes`` escaped, or the empty element when ``empty``."""
    text = " ".join(f'{key}="{escape(str(value), _ATTRIBUTE_ENTITIES)}"' for key, value in attributes.items())
    return f"<{name} {text}{'/' if empty else ''}>"


# Characters an attribute's value must escape beyond &, < and >: its quote, and the white space
# an XML reader would turn into spaces (a WKT's line breaks).
_ATTRIBUTE_ENTITIES = {'"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}
