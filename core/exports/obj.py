"""Wavefront OBJ (``.obj``, and its material library ``.mtl`` beside it).

Vertices are the mesh's local metre frame (see :mod:`.mesh`) in the Y-up axes that Blender's and
most engines' OBJ importers assume: x east, y up, z south, to 0.1 mm; each vertex has its
area-weighted normal, faces are 1-based ``v//vn`` triples.  The origin and the CRS are in the
comments at the top.  OBJ has no standard vertex colour: colour a mesh as ``.glb`` or ``.ply``.
"""

import os

import numpy as np

from ..outputs import atomic_path
from .mesh import georeference, vertex_normals, y_up
from .text_rows import write_rows


def write_obj(path, mesh, z_factor=1.0, outputs=None):
    """Write ``mesh`` as an OBJ file and, beside it, its ``.mtl`` (the same name), both staged together.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.obj`` to write; the ``.mtl`` of the same stem is written (and replaced) beside it.
    mesh : ExportMesh
        The TIN.
    z_factor : float
        Vertical exaggeration, about the lowest z.
    outputs : OutputSet, optional
        The run's outputs, to move the files into place with them; by default they are moved
        into place when written.

    Returns
    -------
    list of str
        Notes for the user: none (OBJ has no index limit).
    """
    mesh = mesh.exaggerated(z_factor)
    local = mesh.local_frame()
    positions = y_up(local)
    normals = y_up(vertex_normals(local, mesh.triangles))
    record = georeference(mesh, z_factor)
    library = os.path.splitext(os.path.basename(os.fspath(path)))[0] + ".mtl"
    header = [
        "# DEM Simplifier TIN",
        "# axes: x east, y up, z south, in metres; " + record["frame"],
        "# origin (CRS x, y, z): " + " ".join(repr(value) for value in record["origin"]),
        f"# vertical exaggeration: {record['vertical_exaggeration']!r}; metres per z unit: {record['z_metres']!r}",
    ]
    if "epsg" in record:
        header.append(f"# crs: EPSG:{record['epsg']}")
    if mesh.crs_wkt:
        header.append("# crs_wkt: " + " ".join(mesh.crs_wkt.split()))
    header += [f"mtllib {library}", "o TIN", "usemtl terrain", ""]
    with atomic_path(path, outputs) as temporary:
        with open(os.path.join(os.path.dirname(temporary), library), "w", encoding="utf-8") as materials:
            materials.write("# DEM Simplifier TIN\nnewmtl terrain\nKa 0 0 0\nKd 0.8 0.8 0.8\nKs 0 0 0\nd 1\nillum 1\n")
        with open(temporary, "w", encoding="utf-8") as file:
            file.write("\n".join(header))
            write_rows(file, "v %.4f %.4f %.4f\n", positions)
            write_rows(file, "vn %.6f %.6f %.6f\n", normals)
            write_rows(file, "f %d//%d %d//%d %d//%d\n", np.repeat(mesh.triangles + 1, 2, axis=1))
    return []
