"""Realistic elevations within uncertainty: Lubiw & Stroud, *Computing Realistic Terrains from
Imprecise Elevations*, and Gray, Kammer, Löffler & Silveira, *Removing Local Extrema from
Imprecise Terrains*.

Modules: :mod:`.intervals` (the interval model and its sources, including an ε-TIN's slack),
:mod:`.graph` (TIN and raster graphs), :mod:`.extrema` (plateau extrema counting), :mod:`.profile`
(1.5D: shortest path, Theorem 1 and Proposition 1; minimum-link path, Theorem 2),
:mod:`.polygon` (the dynamic program of Theorem 3), :mod:`.flooding` (Gray et al.'s optimum for
minima or maxima alone), :mod:`.triangles` (the TIN's gradients, areas and neighbours),
:mod:`.coplanar` (patches and bends: Theorem 5's strip approximation and a heuristic),
:mod:`.socp` (cone programs with Clarabel), :mod:`.tiled_programs` (programs in overlapping tiles),
:mod:`.area` (#3, Section 5), :mod:`.steepness` (#4, Section 6), :mod:`.terrain_measures` (every
objective of a terrain), :mod:`.elevation_choice` (the objective-driven interface), :mod:`.raster` (pits
and peaks of DEM rasters) and :mod:`.refine_and_choose` (realistic elevations inside an ε-TIN's slack).
"""

from ..dem_options import RESERVE
from .area import smallest_area
from .coplanar import count_patches, fewest_bends_strip, grow_patches
from .elevation_choice import Choice, Objective, choose_elevations
from .extrema import Extrema, count_extrema
from .flooding import fewest_maxima, fewest_minima
from .graph import EdgeGraph, GridGraph, tin_graph
from .intervals import Intervals, constant_intervals, slack_intervals, tin_slack, uncertainty_intervals
from .polygon import fewest_extrema_polygon
from .profile import min_link_profile, shortest_path_profile
from .raster import RasterRealism, remove_extrema
from .refine_and_choose import realistic_tin
from .socp import ConeSolverError, ConeSolverMissing
from .steepness import least_steep
from .terrain_measures import TerrainMeasures, measure_terrain
from .triangles import tin_geometry, triangle_gradients

__all__ = [
    "RESERVE",
    "Choice",
    "ConeSolverError",
    "ConeSolverMissing",
    "EdgeGraph",
    "Extrema",
    "GridGraph",
    "Intervals",
    "Objective",
    "RasterRealism",
    "TerrainMeasures",
    "choose_elevations",
    "constant_intervals",
    "count_extrema",
    "count_patches",
    "fewest_bends_strip",
    "fewest_extrema_polygon",
    "fewest_maxima",
    "fewest_minima",
    "grow_patches",
    "least_steep",
    "measure_terrain",
    "min_link_profile",
    "realistic_tin",
    "remove_extrema",
    "shortest_path_profile",
    "slack_intervals",
    "smallest_area",
    "tin_geometry",
    "tin_graph",
    "tin_slack",
    "triangle_gradients",
    "uncertainty_intervals",
]
