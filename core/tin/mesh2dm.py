"""Writing TINs as MESH2D (.2dm) files, which QGIS opens as mesh layers through MDAL."""

import os

import numpy as np

from ..outputs import OutputSet, output_error


def write_2dm(path, vertices, triangles, outputs=None):
    """Write a triangle mesh to ``path`` in the MESH2D text format.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; written beside it first and moved into place, so a failure never leaves a
        partial file (:mod:`..outputs`).
    vertices : ndarray, shape (n, 3)
        Node coordinates ``x, y, z``.
    triangles : ndarray of int, shape (m, 3)
        Node ids (0-based) of each element; written 1-based as ``E3T`` records.
    outputs : OutputSet, optional
        The run's outputs, to move the file into place with them; by default it is moved into
        place when written.

    Raises
    ------
    OutputError
        When the file cannot be written (a missing or read-only folder, a full disk); ``path`` is
        then left as it was.
    """
    with Mesh2dmWriter(path, outputs) as writer:
        writer.add(vertices, triangles)


class Mesh2dmWriter:
    """A MESH2D file written piece by piece: each :meth:`add` appends nodes and elements, so a
    tiled run streams its mesh without holding it.

    Elements go to the file staged for ``path`` (:meth:`..outputs.OutputSet.stage`) and nodes to a
    second file beside it; when the block that holds the writer ends, the nodes are appended to
    the elements and the file is moved into place (with the run's other ``outputs``, when given);
    if it raises, both are removed and ``path`` is left untouched.
    """

    def __init__(self, path, outputs=None):
        self.path = os.fspath(path)
        self._own_outputs = OutputSet() if outputs is None else None
        staged = (outputs or self._own_outputs).stage(self.path)
        self._nodes_path = staged + ".nodes"
        try:
            self._elements = open(staged, "w")
            self._nodes = open(self._nodes_path, "w+")
            self._elements.write("MESH2D\n")
        except OSError as error:
            self._close(failed=True)
            raise output_error(self.path, error) from None
        self.n_nodes = self.n_elements = 0

    def add(self, vertices, triangles):
        """Append nodes ``vertices`` (n, 3: x, y, z), numbered after those already added, and
        elements ``triangles`` (m, 3) of 0-based node ids of the whole mesh."""
        vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        ids = np.arange(self.n_elements + 1, self.n_elements + len(triangles) + 1)
        nodes = np.column_stack([np.arange(self.n_nodes + 1, self.n_nodes + len(vertices) + 1), vertices])
        try:
            np.savetxt(
                self._elements,
                np.column_stack([ids, triangles + 1, np.ones(len(triangles), np.int64)]),
                fmt="E3T %d %d %d %d %d",
            )
            np.savetxt(self._nodes, nodes, fmt=["ND %d", "%.17g", "%.17g", "%.17g"])
        except OSError as error:
            raise output_error(self.path, error) from None
        self.n_nodes += len(vertices)
        self.n_elements += len(triangles)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        failed = kind is not None
        try:
            if not failed:
                self._nodes.seek(0)
                while chunk := self._nodes.read(1 << 20):
                    self._elements.write(chunk)
                self._elements.flush()
        except OSError as error:
            failed = True
            raise output_error(self.path, error) from None
        finally:
            self._close(failed)
        return False

    def _close(self, failed):
        """Close both files (a close that fails, on a full disk, fails the output), remove the
        nodes, and finish the writer's own outputs."""
        try:
            for stream in (getattr(self, "_nodes", None), getattr(self, "_elements", None)):
                if stream is not None and not stream.closed:
                    try:
                        stream.close()
                    except OSError as error:
                        if not failed:
                            failed = True
                            raise output_error(self.path, error) from None
        finally:
            if os.path.exists(self._nodes_path):
                os.unlink(self._nodes_path)
            if self._own_outputs is not None:
                if failed:
                    self._own_outputs.abort()
                else:
                    self._own_outputs.commit()
