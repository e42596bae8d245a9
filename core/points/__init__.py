"""Scattered points to an ε-TIN: the partition engine's methods (:mod:`..partition`) and greedy
insertion (:mod:`.refine`), all checked by the independent evaluator of :mod:`.evaluate`;
:mod:`.point_tin` is the pipeline.
"""

from .point_tin import PointTin, simplify_points

__all__ = ["PointTin", "simplify_points"]
