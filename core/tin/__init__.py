"""The ε-TIN of a DEM grid: greedy refinement of a lattice Delaunay triangulation, checked by an
independent evaluator.

Modules: :mod:`.triangulation` (exact incremental lattice Delaunay), :mod:`.scan` (integer row
runs of lattice triangles), :mod:`.lattice_scan` (each triangle's worst cell), :mod:`.refine`
(batched greedy insertion), :mod:`.fit` (free vertex elevations), :mod:`.flips` (data-dependent
flips), :mod:`.decimation` (vertex removal), :mod:`.evaluate` (the independent check),
:mod:`.grid_tin` (the pipeline) and :mod:`.mesh2dm` (a 2DM writer).
"""

from .grid_tin import Tin, simplify_grid

__all__ = ["Tin", "simplify_grid"]
