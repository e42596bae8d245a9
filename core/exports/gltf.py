"""Binary glTF 2.0 (``.glb``): one mesh of indexed triangles with normals, and optional colours.

Positions are float32 in the mesh's local metre frame (see :mod:`.mesh`), in glTF's Y-up axes:
x east, y up, z south.  The origin, the CRS and the frame are recorded in ``asset.extras`` (see
:func:`.mesh.georeference`).  Indices are UNSIGNED_SHORT up to 65 535 vertices and
UNSIGNED_INT above; the writer then returns a note for the consumers that read only 16-bit ones.
"""

import json
import struct

import numpy as np

from ..outputs import atomic_path
from .mesh import TERRAIN_RAMP, georeference, vertex_colours, vertex_normals, y_up

# The most vertices 16-bit indices address: 65 535 (0xFFFF) itself is the primitive restart value glTF forbids.
SIXTEEN_BIT_VERTICES = 65535

_GLB_MAGIC, _GLB_VERSION = b"glTF", 2
_CHUNK_JSON, _CHUNK_BIN = 0x4E4F534A, 0x004E4942
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_FLOAT, _UNSIGNED_BYTE, _UNSIGNED_SHORT, _UNSIGNED_INT = 5126, 5121, 5123, 5125
_TRIANGLES = 4
# The material without colours: a matte grey; with them, white, so that the vertex colours show as they are.
_GREY, _WHITE = [0.8, 0.8, 0.8, 1.0], [1.0, 1.0, 1.0, 1.0]


def write_glb(path, mesh, z_factor=1.0, colours=None, ramp=TERRAIN_RAMP, outputs=None):
    """Write ``mesh`` as a binary glTF 2.0 file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.glb`` to write.
    mesh : ExportMesh
        The TIN.
    z_factor : float
        Vertical exaggeration, about the lowest z.
    colours : array_like, shape (n, 3), optional
        RGB 0…255 per vertex, as COLOR_0; without them, the mesh's ``values`` (if any) over ``ramp``.
    ramp : sequence of (fraction, red, green, blue)
        The colour ramp of the values.
    outputs : OutputSet, optional
        The run's outputs, to move the file into place with them; by default it is moved into
        place when written.

    Returns
    -------
    list of str
        Notes for the user: a mesh of more than 65 535 vertices, which needs 32-bit indices.
    """
    mesh = mesh.exaggerated(z_factor)
    local = mesh.local_frame()
    positions = y_up(local).astype(np.float32)
    normals = y_up(vertex_normals(local, mesh.triangles)).astype(np.float32)
    rgb = vertex_colours(mesh, colours, ramp)
    wide = len(positions) > SIXTEEN_BIT_VERTICES
    indices = mesh.triangles.astype(np.uint32 if wide else np.uint16).reshape(-1)

    views, accessors, chunks, offset = [], [], [], 0

    def add(array, target, accessor):
        nonlocal offset
        data = np.ascontiguousarray(array).tobytes()
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data), "target": target})
        accessors.append({"bufferView": len(views) - 1, **accessor})
        chunks.append(data + b"\0" * (-len(data) % 4))
        offset += len(chunks[-1])
        return len(accessors) - 1

    attributes = {
        "POSITION": add(
            positions,
            _ARRAY_BUFFER,
            {
                "componentType": _FLOAT,
                "count": len(positions),
                "type": "VEC3",
                "min": [float(value) for value in positions.min(axis=0)],
                "max": [float(value) for value in positions.max(axis=0)],
            },
        ),
        "NORMAL": add(normals, _ARRAY_BUFFER, {"componentType": _FLOAT, "count": len(normals), "type": "VEC3"}),
    }
    if rgb is not None:
        # RGBA: a vertex attribute's elements must start on 4-byte boundaries.
        rgba = np.concatenate([rgb, np.full((len(rgb), 1), 255, np.uint8)], axis=1)
        attributes["COLOR_0"] = add(
            rgba,
            _ARRAY_BUFFER,
            {"componentType": _UNSIGNED_BYTE, "normalized": True, "count": len(rgba), "type": "VEC4"},
        )
    index_accessor = add(
        indices,
        _ELEMENT_ARRAY_BUFFER,
        {"componentType": _UNSIGNED_INT if wide else _UNSIGNED_SHORT, "count": len(indices), "type": "SCALAR"},
    )
    document = {
        "asset": {"version": "2.0", "generator": "DEM Simplifier", "extras": georeference(mesh, z_factor)},
        "scene": 0,
        "scenes": [{"name": "TIN", "nodes": [0]}],
        "nodes": [{"name": "TIN", "mesh": 0}],
        "meshes": [
            {
                "name": "TIN",
                "primitives": [
                    {"attributes": attributes, "indices": index_accessor, "material": 0, "mode": _TRIANGLES}
                ],
            }
        ],
        "materials": [
            {
                "name": "terrain",
                "pbrMetallicRoughness": {
                    "baseColorFactor": _GREY if rgb is None else _WHITE,
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
            }
        ],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": offset}],
    }
    text = json.dumps(document, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    binary = b"".join(chunks)
    with atomic_path(path, outputs) as temporary, open(temporary, "wb") as file:
        file.write(struct.pack("<4sII", _GLB_MAGIC, _GLB_VERSION, 12 + 8 + len(text) + 8 + len(binary)))
        file.write(struct.pack("<II", len(text), _CHUNK_JSON) + text)
        file.write(struct.pack("<II", len(binary), _CHUNK_BIN) + binary)
    if not wide:
        return []
    return [
        f"the mesh has {len(positions):,} vertices, more than the {SIXTEEN_BIT_VERTICES:,} that 16-bit indices "
        "address: the .glb has 32-bit indices, which consumers limited to 16-bit ones (WebGL 1 without "
        "OES_element_index_uint, some game engines' default meshes) cannot read; simplify with a larger tolerance "
        "to stay below"
    ]
