"""``dem-simplifier export``: a layer of triangles as a 3D scene or a LandXML surface, as the
Processing algorithm "Export TIN to 3D or LandXML" (``demsimplifier:exporttin``) writes it.

The triangles are read through OGR (:mod:`..report.triangles`) in the layer's own CRS, and written
by :func:`..exports.tin_layer.export_tin` in the format the output's extension names.
"""

import math
import os

import numpy as np

from ..choices import choice_keys
from ..exports import WRITERS
from ..exports.landxml import breakline_chains, constrained_edges
from ..exports.tin_layer import COLOURINGS, export_tin, layer_mesh, takes
from ..layers import CONSTRAINED_FIELD
from ..outputs import OutputSet, refuse_overlapping_outputs
from ..report.triangles import read_triangle_corners, wkb_triangles
from ..sampling import gdal_call

# The colourings the command line offers: a field's values need QGIS's reading of the attributes.
_COLOURINGS = tuple(key for key in choice_keys(COLOURINGS) if key != "field")


def add_parser(subparsers, parents):
    parser = subparsers.add_parser(
        "export",
        parents=parents,
        help="a TIN as .glb, .obj, .ply, .stl or LandXML",
        description="Write any layer of triangles (this tool's TINs or another's) as a 3D scene or a civil design "
        "surface, the format chosen by the output's extension: .glb (binary glTF 2.0), .obj (with its .mtl), .ply, "
        ".stl (optionally closed into a solid) or .xml (a LandXML 1.2 TIN surface). The 3D formats hold metres "
        "about a local origin recorded in the file; LandXML holds the CRS's own coordinates, exactly. As the QGIS "
        "algorithm demsimplifier:exporttin.",
    )
    parser.add_argument(
        "tin",
        metavar="TIN",
        help="the triangles: a vector file of PolygonZ, MultiPolygonZ or TIN features; parts that are not "
        "triangles are left out with a note",
    )
    parser.add_argument("--layer", help="the layer of TIN to read (default: its first)")
    parser.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        required=True,
        help=f"the file to write, its format chosen by its extension: {', '.join(WRITERS)}",
    )
    parser.add_argument(
        "--z-factor",
        type=float,
        default=1.0,
        help="vertical exaggeration about the lowest elevation; 1 keeps the true elevations (default: %(default)s)",
    )
    parser.add_argument(
        "--colors",
        choices=_COLOURINGS,
        default="none",
        help="vertex colours of .glb and .ply: none, or each vertex's elevation over a terrain ramp "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--base",
        type=float,
        metavar="DEPTH",
        help="close an .stl into a watertight solid whose flat bottom is DEPTH metres below the lowest vertex",
    )
    parser.set_defaults(run=run)


def run(args, console, is_cancelled):
    """Export the TIN as ``args`` say; returns the results of ``demsimplifier:exporttin``."""
    refuse_overlapping_outputs([(args.tin, args.layer, "the TIN")], [(args.output, None, "--output")])
    console.step("reading the triangles")
    corners, n_non_triangles = read_triangle_corners(args.tin, args.layer)
    crs_wkt = _layer_crs_wkt(args.tin, args.layer)
    mesh = layer_mesh(corners, n_non_triangles, crs_wkt, args.tin, args.colors)
    # A TIN made with constraints records its constrained edges, which LandXML keeps as breaklines.
    masks = None
    if takes(os.path.splitext(args.output)[1], "breaklines"):
        masks = _triangle_field(args.tin, args.layer, CONSTRAINED_FIELD[0])
    breaklines = () if masks is None else breakline_chains(mesh, constrained_edges(corners, masks))
    if n_non_triangles:
        console.note(f"warning: {n_non_triangles} features or parts are not triangles and were left out.")
    if not crs_wkt:
        console.note("warning: the TIN layer has no CRS: its x, y and z are taken as metres.")
    console.step("writing")
    with OutputSet() as staged:
        notes = export_tin(
            args.output,
            mesh,
            z_factor=args.z_factor,
            base_depth=args.base,
            surface_name=args.layer or os.path.splitext(os.path.basename(args.tin))[0],
            outputs=staged,
            breaklines=breaklines,
        )
    for note in notes:
        console.note(f"warning: {note}")
    if masks is not None:
        marked = CONSTRAINED_FIELD[0]
        console.note(f"{len(breaklines)} breaklines written, joined from the edges the {marked} field marks.")
    console.note(f"{len(mesh.vertices)} vertices and {len(mesh.triangles)} triangles written to {args.output}.")
    return {"OUTPUT": args.output, "VERTEX_COUNT": len(mesh.vertices), "TRIANGLE_COUNT": len(mesh.triangles)}


def _triangle_field(path, layer, field):
    """The value of the numeric ``field`` of each triangle's feature, in the order
    ``read_triangle_corners`` reads the triangles (NaN where it is NULL); None when the layer has
    no such field."""
    from osgeo import gdal

    dataset = gdal_call(gdal.OpenEx, os.fspath(path), gdal.OF_VECTOR | gdal.OF_READONLY, what=f"cannot open {path}")
    source = dataset.GetLayerByName(layer) if layer else dataset.GetLayer(0)
    if source.GetLayerDefn().GetFieldIndex(field) < 0:
        return None
    values = []
    for feature in source:
        geometry = feature.GetGeometryRef()
        if geometry is not None:
            triangles, _ = wkb_triangles(bytes(geometry.ExportToIsoWkb()))
            value = math.nan if feature.IsFieldNull(field) else float(feature.GetField(field))
            values.extend([value] * len(triangles))
    return np.array(values, dtype=np.float64)


def _layer_crs_wkt(path, layer):
    """The WKT of the CRS of the layer (``read_triangle_corners`` read it already), "" when it has none."""
    from osgeo import gdal

    dataset = gdal_call(gdal.OpenEx, os.fspath(path), gdal.OF_VECTOR | gdal.OF_READONLY, what=f"cannot open {path}")
    srs = (dataset.GetLayerByName(layer) if layer else dataset.GetLayer(0)).GetSpatialRef()
    return srs.ExportToWkt() if srs is not None else ""
