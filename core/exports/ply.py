"""Stanford PLY (``.ply``), binary little-endian.

Vertices are float64 ``x y z`` in the mesh's local metre frame (see :mod:`.mesh`), Z-up as
MeshLab and CloudCompare expect: x east, y north, z up; float64, so that nothing of the
coordinates is lost.  Optional ``red green blue`` (uchar) per vertex; faces are
``list uchar int vertex_indices``.  The origin and the CRS are ``comment`` lines of the header.
"""

import numpy as np

from ..outputs import atomic_path
from .mesh import TERRAIN_RAMP, georeference, vertex_colours


def write_ply(path, mesh, z_factor=1.0, colours=None, ramp=TERRAIN_RAMP, outputs=None):
    """Write ``mesh`` as a binary little-endian PLY file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.ply`` to write.
    mesh : ExportMesh
        The TIN.
    z_factor : float
        Vertical exaggeration, about the lowest z.
    colours : array_like, shape (n, 3), optional
        RGB 0…255 per vertex; without them, the mesh's ``values`` (if any) over ``ramp``.
    ramp : sequence of (fraction, red, green, blue)
        The colour ramp of the values.
    outputs : OutputSet, optional
        The run's outputs, to move the file into place with them; by default it is moved into
        place when written.

    Returns
    -------
    list of str
        Notes for the user: none (PLY's indices are 32-bit).
    """
    mesh = mesh.exaggerated(z_factor)
    local = mesh.local_frame()
    rgb = vertex_colours(mesh, colours, ramp)
    record = georeference(mesh, z_factor)

    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    if rgb is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vertices = np.empty(len(local), dtype=fields)
    for axis, name in enumerate("xyz"):
        vertices[name] = local[:, axis]
    if rgb is not None:
        for channel, name in enumerate(("red", "green", "blue")):
            vertices[name] = rgb[:, channel]
    faces = np.empty(len(mesh.triangles), dtype=[("count", "u1"), ("indices", "<i4", (3,))])
    faces["count"] = 3
    faces["indices"] = mesh.triangles

    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment DEM Simplifier TIN",
        "comment axes: x east, y north, z up, in metres; " + record["frame"],
        "comment origin (CRS x, y, z): " + " ".join(repr(value) for value in record["origin"]),
        f"comment vertical exaggeration: {record['vertical_exaggeration']!r}; "
        f"metres per z unit: {record['z_metres']!r}",
    ]
    if "epsg" in record:
        header.append(f"comment crs: EPSG:{record['epsg']}")
    if mesh.crs_wkt:
        header.append("comment crs_wkt: " + " ".join(mesh.crs_wkt.split()))
    header.append(f"element vertex {len(vertices)}")
    header += [f"property {'double' if kind == '<f8' else 'uchar'} {name}" for name, kind in fields]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header", ""]
    with atomic_path(path, outputs) as temporary, open(temporary, "wb") as file:
        file.write("\n".join(header).encode("utf-8"))
        file.write(vertices.tobytes())
        file.write(faces.tobytes())
    return []
