"""A layer of triangles exported to a 3D or LandXML file: the run that the Processing algorithm
"Export TIN to 3D or LandXML" (``demsimplifier:exporttin``) and ``dem-simplifier export`` share.

The triangles come as :func:`~..report.triangles.read_triangle_corners` reads them, from any tool;
:func:`layer_mesh` makes the :class:`~.mesh.ExportMesh` of them in the layer's own CRS (z taken in
the CRS's linear unit, metres for a geographic CRS or none) and :func:`export_tin` writes it with
the options its format takes (:func:`~.write_mesh`).
"""

import inspect
import os

import numpy as np

from ..choices import check_choice
from ..errors import InputError
from . import WRITERS, write_mesh
from .mesh import ExportMesh

# How the vertices are coloured in the formats that have vertex colours (.glb, .ply): not at all,
# by their elevation, or by a value of each triangle's feature (a vertex takes its triangles' mean).
COLOURINGS = (
    ("none", "None (plain grey)"),
    ("elevation", "Elevation, over a terrain ramp"),
    ("field", "The colour field's values, over a terrain ramp"),
)


def takes(extension, option):
    """Whether the format of ``extension`` (``.glb``…) has the writer option ``option``."""
    writer = WRITERS.get(extension.lower())
    return writer is not None and option in inspect.signature(writer).parameters


def layer_mesh(corners, n_non_triangles, crs_wkt, layer_name, colouring="none", corner_values=None):
    """The mesh of a layer's triangles, in the layer's CRS.

    Parameters
    ----------
    corners : ndarray, shape (m, 3, 3)
        ``x, y, z`` of each triangle's corners, in the layer's CRS.
    n_non_triangles : int
        The features or parts the reader left out, for the refusal of a layer without a triangle.
    crs_wkt : str
        The layer's CRS; empty when it has none (x, y and z are then taken as metres).
    layer_name : str
        The layer as the refusal names it.
    colouring : str
        A key of :data:`COLOURINGS`.
    corner_values : array_like, shape (m,), optional
        The value of each triangle's feature, for the colouring ``field``.

    Raises
    ------
    InputError
        When the layer holds no triangle, or the colouring ``field`` comes without values.
    """
    check_choice(colouring, COLOURINGS, "colouring")
    if len(corners) == 0:
        raise InputError(
            f"{layer_name} holds no triangle: none of its {n_non_triangles} features or parts is a polygon of three "
            "corners; give a layer of triangles (PolygonZ, MultiPolygonZ or TIN)"
        )
    if colouring == "field" and corner_values is None:
        raise InputError("colouring by a field needs the field: choose the colour field, or another colouring")
    values = {"none": None, "elevation": np.asarray(corners)[:, :, 2], "field": corner_values}[colouring]
    return ExportMesh.from_corners(corners, crs_wkt, z_metres(crs_wkt), values)


def z_metres(crs_wkt):
    """Metres per z unit: the linear unit of a projected CRS (a TIN in feet has its elevations in
    feet), 1 for a geographic CRS or none."""
    if not crs_wkt:
        return 1.0
    from osgeo import osr

    srs = osr.SpatialReference()
    if srs.SetFromUserInput(crs_wkt) != 0:
        raise InputError("the TIN layer's CRS is not one GDAL reads: give the layer a CRS (or none)")
    return 1.0 if srs.IsGeographic() else srs.GetLinearUnits()


def export_tin(path, mesh, z_factor=1.0, base_depth=None, surface_name=None, outputs=None, breaklines=()):
    """Write ``mesh`` to ``path`` in the format its extension names; returns the writer's notes.

    ``base_depth`` (metres) closes an ``.stl`` into a solid; ``surface_name`` names a LandXML
    surface (by default the file's name); ``breaklines``, chains of the mesh's vertex indices
    (:func:`.landxml.breakline_chains`), are written where the format has breaklines (LandXML)
    and left out elsewhere.  ``outputs`` stages the file with the run's others.

    Raises
    ------
    OutputError
        For an extension no writer has.
    InputError
        For a base asked of another format than ``.stl``, colours of one without vertex colours,
        or what the writer refuses.
    """
    extension = os.path.splitext(os.fspath(path))[1].lower()
    options = {"z_factor": z_factor, "outputs": outputs}
    if mesh.values is not None and not takes(extension, "colours"):
        raise InputError(
            f"{extension or 'this file'} has no vertex colours: leave the colouring at none, or write a .glb or .ply"
        )
    if base_depth is not None:
        if not takes(extension, "base_depth"):
            raise InputError(
                f"a closed base is for 3D printing, in .stl; {extension or 'this file'} has none: leave the base "
                "out or write an .stl"
            )
        options["base_depth"] = base_depth
    if takes(extension, "surface_name"):
        options["surface_name"] = surface_name or os.path.splitext(os.path.basename(os.fspath(path)))[0]
    if len(breaklines) and takes(extension, "breaklines"):
        options["breaklines"] = breaklines
    return write_mesh(path, mesh, **options)
