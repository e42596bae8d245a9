"""DEM Simplifier core: DEM rasters to triangulated irregular networks with a vertical error bound.

The package depends on numpy, scipy and GDAL (numba, clarabel and dask are optional) and never
imports qgis, so it can be used from plain Python as well as from the QGIS plugin.  Its
subsystems are packages of their own:

- :mod:`.dem_options` and :mod:`.dem_tin`: a DEM's options declared and checked once, and
  :func:`simplify_dem`, which runs them whole, by planar patches or in tiles;
- :mod:`.sampling`: DEM bands as grids of valid samples;
- :mod:`.tin`: the ε-TIN of a DEM grid by greedy refinement, with its independent check;
- :mod:`.partition` and :mod:`.points`: Agarwal & Suri's partition engine (compliant-partition DP,
  greedy cover, decision trees) and scattered points to an ε-TIN, with their independent check;
- :mod:`.patches`: the partition method at DEM scale: planar patches stitched, the rest refined;
- :mod:`.realism`: realistic elevations within uncertainty (Lubiw & Stroud, Gray et al.): interval
  sources, extrema counting, the 1.5D shortest and minimum-link paths, the polygon dynamic program,
  fewest pits or peaks on TINs and rasters, coplanar patches, surface area and steepness (cone
  programs with the optional Clarabel), and the choice inside an ε-TIN's slack;
- :mod:`.tiles`: rasters beyond memory: tiles with shared seams simplified once, refined in
  parallel (local processes or Dask) and streamed to the outputs, conforming and within ε;
- :mod:`.compiled`: the ε-TIN's hot loops compiled by the optional numba, with the same results;
- :mod:`.layers` and :mod:`.gpkg`: the TIN's layers as plain data, written to GeoPackages;
- :mod:`.cli`: the command line, ``dem-simplifier``, the algorithms that need no QGIS as subcommands.
"""

from .dem_options import SimplifyOptions
from .dem_tin import DemRun, simplify_dem
from .partition import bichromatic_partition
from .patches import PatchTin, simplify_patches
from .points import PointTin, simplify_points
from .realism import Intervals, Objective, choose_elevations, remove_extrema, shortest_path_profile
from .sampling import DemGrid, grid_from_array, read_dem, sample_points
from .tiles import RasterTin, simplify_raster
from .tin import Tin, simplify_grid

__all__ = ["DemGrid", "Tin", "grid_from_array", "read_dem", "sample_points", "simplify_grid"]
__all__ += ["PointTin", "bichromatic_partition", "simplify_points"]
__all__ += ["PatchTin", "simplify_patches"]
__all__ += ["Intervals", "Objective", "choose_elevations", "remove_extrema", "shortest_path_profile"]
__all__ += ["RasterTin", "simplify_raster"]
__all__ += ["DemRun", "SimplifyOptions", "simplify_dem"]
