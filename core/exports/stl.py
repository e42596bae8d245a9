"""Binary STL (``.stl``), optionally closed into a solid for 3D printing.

Corners are float32 in the mesh's local metre frame (see :mod:`.mesh`), Z-up as slicers expect:
x east, y north, z up; each triangle has its unit normal.  With ``base_depth``, the surface is
closed into a watertight solid: a wall down from every boundary edge (an edge of one triangle
only) to a flat base ``base_depth`` metres below the lowest vertex, and a bottom that is the
surface's own triangulation laid flat on the base and turned over, so that every edge belongs to
exactly two triangles, each pair of them running it in opposite directions.
"""

import numpy as np

from ..errors import InputError
from ..outputs import atomic_path
from .mesh import face_normals, unit_vectors

_HEADER = b"DEM Simplifier TIN, binary STL, x east, y north, z up, metres".ljust(80, b" ")
_FACET = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def write_stl(path, mesh, z_factor=1.0, base_depth=None, outputs=None):
    """Write ``mesh`` as a binary STL file, open or closed into a solid.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.stl`` to write.
    mesh : ExportMesh
        The TIN.
    z_factor : float
        Vertical exaggeration, about the lowest z.
    base_depth : float, optional
        Close the surface into a solid whose flat base is this many metres below the lowest
        vertex (after exaggeration); by default the surface alone is written.
    outputs : OutputSet, optional
        The run's outputs, to move the file into place with them; by default it is moved into
        place when written.

    Returns
    -------
    list of str
        Notes for the user: none (STL has no indices).

    Raises
    ------
    InputError
        For a ``base_depth`` that is not a positive number, or a closed base of a mesh with an
        edge that runs the same way in two triangles (overlapping triangles: no solid has that surface).
    """
    mesh = mesh.exaggerated(z_factor)
    positions, triangles = mesh.local_frame(), mesh.triangles
    if base_depth is not None:
        positions, triangles = closed_solid(positions, triangles, base_depth)
    facets = np.zeros(len(triangles), dtype=_FACET)
    facets["normal"] = unit_vectors(face_normals(positions, triangles))
    facets["corners"] = positions[triangles]
    with atomic_path(path, outputs) as temporary, open(temporary, "wb") as file:
        file.write(_HEADER + np.uint32(len(facets)).tobytes())
        file.write(facets.tobytes())
    return []


def closed_solid(positions, triangles, base_depth):
    """The surface (``positions`` z-up, ``triangles`` counter-clockwise from above) closed into a
    solid down to ``base_depth`` below its lowest vertex: (positions, triangles) of the solid,
    the surface's vertices first, then their copies on the base."""
    if not (np.isfinite(base_depth) and base_depth > 0):
        raise InputError(f"the base depth is {base_depth}: give a positive number of metres below the lowest vertex")
    n = len(positions)
    edges = triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    keys = edges[:, 0] * n + edges[:, 1]
    # An edge in three triangles or more runs the same way in two of them.
    unique_keys, counts = np.unique(keys, return_counts=True)
    if (counts > 1).any():
        raise InputError(
            "the TIN has triangles that overlap or are turned inconsistently (an edge runs the same way in two "
            "triangles): a closed base needs a surface without overlaps; export it without a base, or repair it"
        )
    reverse = edges[:, 1] * n + edges[:, 0]
    open_edges = edges[~np.isin(reverse, unique_keys)]
    base = positions.copy()
    base[:, 2] = positions[:, 2].min() - base_depth
    a, b = open_edges[:, 0], open_edges[:, 1]
    # The wall below the edge a→b runs it b→a, as the neighbour triangle would.
    walls = np.concatenate([np.stack([b, a, a + n], axis=1), np.stack([b, a + n, b + n], axis=1)])
    bottom = triangles[:, ::-1] + n
    return np.concatenate([positions, base]), np.concatenate([triangles, walls, bottom])
