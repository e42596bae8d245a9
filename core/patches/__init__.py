"""The partition method at DEM scale: Agarwal & Suri's partition framework restricted so that it
runs on millions of cells, stitched into one TIN with the refinement of :mod:`..tin`.

Modules: :mod:`.planes` (the plane-fit constraint of Theorem 6.3, vectorized, with the exact LP),
:mod:`.lines` (break cells and the cut-line family), :mod:`.hierarchy` (the compliant-partition
DP over a k-d hierarchy), :mod:`.merge` (pieces joined into patches), :mod:`.outline` (patches
shrunk to polygons through their own cells), :mod:`.cdt` (the constrained lattice
triangulation), :mod:`.decimate` (corner merging), :mod:`.points` (gridded points as a DEM) and
:mod:`.patch_tin` (the pipeline, :func:`simplify_patches`).
"""

from .patch_tin import PatchTin, simplify_patches

__all__ = ["PatchTin", "simplify_patches"]
