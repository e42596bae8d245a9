"""What the "Realistic elevations" algorithms share: their group, the uncertainty inputs, and how
a choice of elevations is reported (also by Simplify DEM to TIN's realism)."""

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterLayer,
)

from ..core.realism.intervals import constant_intervals, grid_uncertainty_intervals
from ..core.realism.socp import cone_solver
from .checked_algorithm import CheckedAlgorithm
from .compat import NUMBER_DOUBLE
from .raster import dem_grid

# Every objective's measure, as (output name, TerrainMeasures attribute, label, what it counts or measures).
MEASURES = (
    ("EXTREMA", "n_extrema", "Local extrema", "the number of local extrema (pits and peaks)"),
    ("MINIMA", "n_minima", "Local minima", "the number of local minima (pits)"),
    ("MAXIMA", "n_maxima", "Local maxima", "the number of local maxima (peaks)"),
    (
        "PATCHES",
        "patches",
        "Coplanar patches",
        "the number of coplanar patches (maximal sets of coplanar triangles joined by edges)",
    ),
    ("BENDS", "bends", "Bends", "the number of bends (interior edges whose two triangles are not coplanar)"),
    ("AREA", "area", "Surface area", "the 3D surface area (squared map units, square metres on a geographic CRS)"),
    ("MAX_SLOPE", "max_slope_deg", "Maximum slope (degrees)", "the steepest triangle's slope, in degrees"),
)


class RealismAlgorithm(CheckedAlgorithm):
    """Base of the algorithms that choose elevations inside their uncertainty."""

    UNCERTAINTY = "UNCERTAINTY"
    UNCERTAINTY_RASTER = "UNCERTAINTY_RASTER"
    ICON = "realistic_elevations.svg"

    def group(self):
        return self.tr("Realistic elevations")

    def groupId(self):
        return "realisticelevations"

    def add_uncertainty_parameters(self, help=None, raster=True):
        """Declare the constant ± (``help`` says what it is for, when not the DEM's cells) and,
        with ``raster``, the raster of each cell's ±."""
        self.add(
            QgsProcessingParameterNumber(
                self.UNCERTAINTY, self.tr("Uncertainty ± (z units)"), NUMBER_DOUBLE, 1.0, minValue=0.0
            ),
            help
            or self.tr(
                "every elevation is known only to lie within ± this value of the DEM's, and the result "
                "stays inside; 0 changes nothing."
            ),
        )
        if raster:
            self.add(
                QgsProcessingParameterRasterLayer(
                    self.UNCERTAINTY_RASTER, self.tr("Uncertainty raster (± per cell, band 1)"), optional=True
                ),
                self.tr(
                    "a raster on the DEM's grid (same size, cell size and origin) whose band 1 holds each cell's "
                    "± (≥ 0), in place of the constant ±; resample it onto the DEM's grid first if it is on "
                    "another one."
                ),
            )

    def constant_intervals(self, parameters, context, z):
        """The intervals ``[z − ±, z + ±]`` of the elevations ``z`` with the constant ± (core
        refuses a ± that is not a finite number ≥ 0)."""
        return constant_intervals(z, self.parameterAsDouble(parameters, self.UNCERTAINTY, context))

    def grid_intervals(self, parameters, context, grid):
        """The intervals of every cell of ``grid``: the uncertainty raster's ± if one is given
        (it must be on the same grid), else the constant ±."""
        layer = self.parameterAsRasterLayer(parameters, self.UNCERTAINTY_RASTER, context)
        with self.core_errors():
            if layer is None:
                return self.constant_intervals(parameters, context, grid.z)
            return grid_uncertainty_intervals(grid, dem_grid(layer, 1))


def require_cone_solver(algorithm, objective):
    """Stop before any work, with what to install, when ``objective`` needs Clarabel and it is missing."""
    if objective.needs_cone_solver:
        with algorithm.core_errors():
            cone_solver(objective.label)


def add_measure_outputs(algorithm):
    """Declare ``<MEASURE>_BEFORE`` and ``<MEASURE>_AFTER`` for every objective's measure."""
    for name, _, label, measured in MEASURES:
        for when, elevations in (("BEFORE", "input"), ("AFTER", "chosen")):
            algorithm.add_output(
                QgsProcessingOutputNumber(f"{name}_{when}", algorithm.tr(f"{label} ({when.lower()})")),
                algorithm.tr(f"{measured}, with the {elevations} elevations."),
            )


def measure_results(choice):
    """The values of :func:`add_measure_outputs` for a choice."""
    results = {}
    for name, attribute, *_ in MEASURES:
        for when, measures in (("BEFORE", choice.terrain_before), ("AFTER", choice.terrain_after)):
            value = getattr(measures, attribute)
            results[f"{name}_{when}"] = float("nan") if value is None else value
    return results


def report_choice(algorithm, feedback, choice):
    """Say what the choice did: the objective before and after, how, and every measure."""
    tr = algorithm.tr
    if choice.nothing_to_choose:
        feedback.pushWarning(
            tr("Every interval has zero width: there is nothing to choose; the elevations are the input's.")
        )
    if choice.n_dropped:
        feedback.pushWarning(tr("{} triangles without area were left out of the objective.").format(choice.n_dropped))
    if choice.n_tiles > 1:
        feedback.pushInfo(
            tr("Solved in {} overlapping tiles, each with its seams fixed by the previous ones.").format(choice.n_tiles)
        )
    feedback.pushInfo(
        tr("{}: {:g} → {:g} ({}).").format(choice.objective.label, choice.before, choice.after, choice.method)
    )
    if choice.second_slope_deg is not None:
        feedback.pushInfo(
            tr("Second steepness level (the steepest slope off the steepest triangles): {:.4g}°.").format(
                choice.second_slope_deg
            )
        )
    before, after = choice.terrain_before, choice.terrain_after
    feedback.pushInfo(
        tr(
            "Extrema {} → {} (minima {} → {}, maxima {} → {}); patches {} → {}, bends {} → {}; area {:.6g} → {:.6g}; "
            "maximum slope {:.4g}° → {:.4g}°."
        ).format(
            before.n_extrema,
            after.n_extrema,
            before.n_minima,
            after.n_minima,
            before.n_maxima,
            after.n_maxima,
            before.patches,
            after.patches,
            before.bends,
            after.bends,
            before.area or 0.0,
            after.area or 0.0,
            before.max_slope_deg or 0.0,
            after.max_slope_deg or 0.0,
        )
    )
