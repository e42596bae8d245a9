"""Cesium terrain: a DEM to a quantized-mesh-1.0 tile pyramid within a stated error per level,
neighbouring tiles sharing their border vertices bit for bit.

Modules: :mod:`.scheme` (the geographic tiling scheme, each level's grid and error),
:mod:`.quantized_mesh` (one tile's bytes: header, vertices, indices, edges, extensions) and
:mod:`.pyramid` (the run, :func:`write_pyramid`, on the tiled engine of :mod:`..tiles`).
"""

from .pyramid import LevelResult, PyramidResult, default_max_zoom, write_pyramid

__all__ = ["LevelResult", "PyramidResult", "default_max_zoom", "write_pyramid"]
