"""Exports of a TIN to the formats of 3D scenes and civil design, from one :class:`.mesh.ExportMesh`.

:func:`write_mesh` picks the writer by the output's extension (:data:`WRITERS`); every writer
takes the path, the mesh, its own options and ``outputs`` (an :class:`~..outputs.OutputSet`: the
file is staged beside its destination and moved into place only when the run succeeds), and
returns a list of notes for the user.
"""

import inspect
import os

from ..errors import InputError, OutputError
from .gltf import write_glb
from .landxml import write_landxml
from .obj import write_obj
from .ply import write_ply
from .stl import write_stl

WRITERS = {".glb": write_glb, ".obj": write_obj, ".ply": write_ply, ".stl": write_stl, ".xml": write_landxml}


def write_mesh(path, mesh, **options):
    """Write ``mesh`` to ``path`` in the format its extension names, with the writer's ``options``.

    Returns
    -------
    list of str
        The writer's notes for the user.

    Raises
    ------
    OutputError
        For an extension no writer has (the message lists those there are).
    InputError
        For an option the format does not take (the message names the formats that do).
    """
    extension = os.path.splitext(os.fspath(path))[1].lower()
    writer = WRITERS.get(extension)
    if writer is None:
        raise OutputError(
            f"cannot write a TIN as {extension or 'a file without extension'} ({path}): "
            f"give one of the extensions {', '.join(WRITERS)}"
        )
    accepted = inspect.signature(writer).parameters
    for option in options:
        if option not in accepted:
            takers = [name for name, other in WRITERS.items() if option in inspect.signature(other).parameters]
            raise InputError(
                f"the {extension} format has no option {option!r}"
                + (f" (it is one of {', '.join(takers)} only)" if takers else "")
                + "; leave it out or choose another format"
            )
    return writer(path, mesh, **options)
