"""Judging a TIN against its DEM: error at every cell, gaps and overlaps, hillshades and the HTML
report.

Modules: :mod:`.tin_error` (the error of any TIN at every valid cell centre, through the independent
evaluator), :mod:`.hillshade` and :mod:`.html` (the self-contained report).
"""

from .html import write_report
from .tin_error import TinError, measurable_tin, measure_tin, tin_from_corners

__all__ = ["TinError", "measurable_tin", "measure_tin", "tin_from_corners", "write_report"]
