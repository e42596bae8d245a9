"""Processing algorithm demsimplifier:realisticelevations, "Realistic TIN elevations"."""

import math

import numpy as np
from qgis.core import (
    QgsCoordinateTransform,
    QgsFeatureRequest,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBand,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterLayer,
)

from ..core.realism.elevation_choice import OBJECTIVES, choose_elevations
from ..core.realism.graph import tin_graph
from ..core.realism.intervals import Intervals, slack_intervals
from ..core.report.tin_error import check_single_valued, tin_from_corners
from ..core.sampling import centre_cells
from ..core.tin.evaluate import evaluate_tin
from .compat import FIELD_PARAMETER_NUMERIC, NUMBER_DOUBLE, SOURCE_POINT, SOURCE_POLYGON
from .features import realistic_triangle_rows
from .help import short_help
from .postprocessing import set_up_on_completion
from .raster import dem_grid
from .realism_shared import RealismAlgorithm, add_measure_outputs, measure_results, report_choice, require_cone_solver
from .styles import TIN_STYLE
from .tin_source import triangle_corners


class RealisticElevationsAlgorithm(RealismAlgorithm):
    TIN = "INPUT"
    OBJECTIVE = "OBJECTIVE"
    VERTICES = "VERTICES"
    LO_FIELD = "LO_FIELD"
    HI_FIELD = "HI_FIELD"
    DEM = "DEM"
    DEM_BAND = "BAND"
    TOLERANCE = "TOLERANCE"
    BOUNDARY_DRAINS = "BOUNDARY_DRAINS"
    OUTPUT = "OUTPUT"

    def name(self):
        return "realisticelevations"

    def displayName(self):
        return self.tr("Realistic TIN elevations")

    def tags(self):
        return self.tr(
            "tin,elevations,uncertainty,extrema,pits,peaks,realistic,slack,tolerance,coplanar,patches,bends,area,"
            "steepness,slope,smooth"
        ).split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Chooses the elevation of every TIN vertex inside its uncertainty interval so that the TIN is as "
                "realistic as possible for the chosen objective, and writes the same triangles with the chosen z. "
                "Fewest local minima or maxima alone (Gray et al.), smallest surface area and least maximum steepness "
                "(cone programs, which need the Python package clarabel) are optimal; fewest local extrema is exact on "
                "a triangulated polygon (Lubiw & Stroud, Theorem 3) and fewest coplanar patches a 5-approximation on a "
                "strip of triangles (Theorem 5), both NP-hard and heuristics elsewhere.\n\n"
                "Guarantee: every vertex stays inside its interval. With a DEM and a tolerance ε the intervals are the "
                "TIN's slack: any choice inside them keeps the TIN within ε of every valid DEM cell, and the result is "
                "checked at every cell."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add(
            QgsProcessingParameterFeatureSource(self.TIN, self.tr("TIN"), [SOURCE_POLYGON]),
            self.tr('a layer of triangles with Z, e.g. the output of "Simplify DEM to TIN".'),
        )
        self.add_choice(
            self.OBJECTIVE,
            self.tr("Objective"),
            OBJECTIVES,
            self.tr(
                "what the chosen elevations minimise; least maximum steepness then also minimises the second "
                "steepness level."
            ),
        )
        self.add_uncertainty_parameters(
            self.tr(
                "the intervals [z − ±, z + ±] of the vertices' elevations z, when neither a vertex layer nor a "
                "DEM is given."
            ),
            raster=False,
        )
        self.add(
            QgsProcessingParameterFeatureSource(
                self.VERTICES, self.tr("Vertices with bounds"), [SOURCE_POINT], optional=True
            ),
            self.tr(
                "a point layer whose points sit on the TIN's vertices (same x, y), with numeric fields giving each "
                "vertex's interval."
            ),
        )
        for name, label, bound in (
            (self.LO_FIELD, "Lower bound field", "lower"),
            (self.HI_FIELD, "Upper bound field", "upper"),
        ):
            self.add(
                QgsProcessingParameterField(
                    name,
                    self.tr(label),
                    parentLayerParameterName=self.VERTICES,
                    type=FIELD_PARAMETER_NUMERIC,
                    optional=True,
                ),
                self.tr(f"the vertex layer's field holding each vertex's {bound} bound."),
            )
        self.add(
            QgsProcessingParameterRasterLayer(self.DEM, self.tr("DEM (for the ε slack)"), optional=True),
            self.tr(
                "the DEM the TIN was made from, its vertices at the DEM's cell centres: the intervals are then the "
                "TIN's slack for ε, and the result is checked at every valid cell."
            ),
        )
        self.add(
            QgsProcessingParameterBand(self.DEM_BAND, self.tr("Elevation band"), 1, self.DEM, optional=True),
            self.tr("the DEM's band holding the elevations."),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.TOLERANCE,
                self.tr("Tolerance ε (z units, only with a DEM)"),
                NUMBER_DOUBLE,
                None,
                optional=True,
                minValue=0.0,
            ),
            self.tr("used only with a DEM, and then required: the ε the TIN keeps, in the DEM's z units."),
        )
        self.add(
            QgsProcessingParameterBoolean(self.BOUNDARY_DRAINS, self.tr("Edges drain"), False),
            self.tr(
                "plateaus on the TIN's outer edges count neither as pits nor as peaks; unchecked, they count, as "
                "the papers define them."
            ),
        )
        self.add_layer_output(
            self.OUTPUT,
            self.tr("Realistic TIN"),
            SOURCE_POLYGON,
            self.tr(
                "PolygonZ triangles with tri_id, v1, v2, v3, max_change (the largest change of a corner) and slope_deg."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber("OBJECTIVE_BEFORE", self.tr("Objective before")),
            self.tr(
                "the objective for the input elevations: a count, an area in squared map units (square metres "
                "on a geographic CRS) or a slope in degrees."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber("OBJECTIVE_AFTER", self.tr("Objective after")),
            self.tr("the objective for the chosen elevations."),
        )
        add_measure_outputs(self)
        self.add_output(
            QgsProcessingOutputNumber("SECOND_SLOPE", self.tr("Second steepness level (degrees)")),
            self.tr(
                "the steepest slope off the steepest triangles, only when least maximum steepness was chosen: "
                "like every measure that does not apply, it is left out of the results otherwise, never "
                "reported as NaN."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber("DROPPED_TRIANGLES", self.tr("Triangles without area left out")),
            self.tr("the number of triangles without area, left out of the objectives."),
        )

    def processAlgorithm(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, self.TIN, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.TIN))
        dem = self.parameterAsRasterLayer(parameters, self.DEM, context)
        crs = dem.crs() if dem is not None else source.sourceCrs()
        objective = self.parameter_choice(parameters, self.OBJECTIVE, OBJECTIVES, context)
        require_cone_solver(self, objective)
        if dem is None and self._tolerance(parameters, context):
            feedback.pushInfo(self.tr("Tolerance ε is used only with a DEM; without one it is ignored."))
        with self.core_errors():
            corners, _ = triangle_corners(source, crs, context.transformContext(), feedback)
            vertices, triangles, n_degenerate = tin_from_corners(corners)
            if len(triangles) == 0:
                raise ValueError("the TIN layer holds no triangle with an area; give a layer of triangles")
            check_single_valued(vertices)
            graph = tin_graph(len(vertices), triangles)
            intervals = self._intervals(parameters, context, vertices, triangles, dem, crs)
        if n_degenerate:
            feedback.pushWarning(self.tr("{} triangles without area were left out.").format(n_degenerate))
        components = graph.n_components()
        if components > 1:
            feedback.pushInfo(self.tr("The TIN has {} separate parts; each is treated on its own.").format(components))

        feedback.setProgressText(self.tr("Choosing elevations: {}…").format(objective.label))
        with self.core_errors():
            choice = choose_elevations(
                graph,
                intervals,
                objective,
                vertices[:, 2],
                triangles,
                boundary_drains=self.parameterAsBoolean(parameters, self.BOUNDARY_DRAINS, context),
                is_cancelled=feedback.isCanceled,
                xy=vertices[:, :2],
                geographic=crs.isGeographic(),
            )
        chosen = vertices.copy()
        chosen[:, 2] = choice.z
        if dem is not None:
            self._check_tolerance(parameters, context, dem, chosen, triangles)
        with self.outputs_removed_on_failure():
            dest_id = self.write_layer(
                parameters,
                self.OUTPUT,
                context,
                realistic_triangle_rows(chosen, triangles, vertices[:, 2], crs.isGeographic()),
                crs,
                feedback,
                TIN_STYLE,
            )
            set_up_on_completion(
                context, dest_id, style=TIN_STYLE, name=self.tr("Realistic TIN: {}").format(objective.label)
            )
        report_choice(self, feedback, choice)
        results = {
            self.OUTPUT: dest_id,
            "OBJECTIVE_BEFORE": choice.before,
            "OBJECTIVE_AFTER": choice.after,
            **measure_results(choice),
            "SECOND_SLOPE": choice.second_slope_deg,
            "DROPPED_TRIANGLES": n_degenerate + choice.n_dropped,
        }
        # A measure that does not apply (None, or NaN from measure_results) is left out, never reported as NaN.
        return {name: value for name, value in results.items() if not _missing(value)}

    def _intervals(self, parameters, context, vertices, triangles, dem, crs):
        """The vertices' intervals from the DEM's slack, the vertex layer's fields, or the ±."""
        if dem is not None:
            tolerance = self._tolerance(parameters, context)
            if not (math.isfinite(tolerance) and tolerance > 0):
                raise ValueError("with a DEM, set TOLERANCE to the ε the TIN keeps (> 0), in the DEM's z units")
            grid, cols, rows = self._on_grid(parameters, context, dem, vertices)
            fit = evaluate_tin(grid.z, grid.valid, cols, rows, vertices[:, 2], triangles)
            return slack_intervals(vertices[:, 2], triangles, fit.triangle_max_error, tolerance)
        points = self.parameterAsSource(parameters, self.VERTICES, context)
        if points is not None:
            return self._field_intervals(parameters, context, points, vertices, crs)
        return self.constant_intervals(parameters, context, vertices[:, 2])

    def _tolerance(self, parameters, context):
        """TOLERANCE, 0 when it is left empty (it is optional: only a DEM needs it)."""
        return self.optional_number(parameters, self.TOLERANCE, context) or 0.0

    def _on_grid(self, parameters, context, dem, vertices):
        """The DEM grid and the vertices' columns and rows on it; they must be cell centres."""
        grid = dem_grid(dem, self.parameterAsInt(parameters, self.DEM_BAND, context) or 1)
        try:
            cols, rows = centre_cells(grid, vertices[:, 0], vertices[:, 1])
        except ValueError as error:
            raise ValueError(
                f"TIN vertices: {error}: the slack needs the DEM the TIN was made from; give that DEM, or use an "
                "uncertainty instead"
            ) from None
        return grid, cols, rows

    def _field_intervals(self, parameters, context, points, vertices, crs):
        lo_field = self.parameterAsString(parameters, self.LO_FIELD, context)
        hi_field = self.parameterAsString(parameters, self.HI_FIELD, context)
        if not lo_field or not hi_field:
            raise ValueError("with a vertex layer, choose its lower and upper bound fields (LO_FIELD and HI_FIELD)")
        transform = QgsCoordinateTransform(points.sourceCrs(), crs, context.transformContext())
        bounds = {}
        request = QgsFeatureRequest().setSubsetOfAttributes([lo_field, hi_field], points.fields())
        for feature in points.getFeatures(request):
            geometry = feature.geometry()
            if geometry.isNull():
                continue
            geometry.transform(transform)
            point = geometry.asPoint()
            bounds[(point.x(), point.y())] = (_number(feature[lo_field]), _number(feature[hi_field]))
        lo, hi = np.full(len(vertices), np.nan), np.full(len(vertices), np.nan)
        for i, (x, y) in enumerate(vertices[:, :2].tolist()):
            lo[i], hi[i] = bounds.get((x, y), (np.nan, np.nan))
        missing = np.isnan(lo) | np.isnan(hi)
        if missing.any():
            raise ValueError(
                f"{int(missing.sum())} TIN vertices have no point with both bounds at their x, y in the vertex layer "
                "(or a NULL bound); give a point with lo and hi at every vertex"
            )
        return Intervals(lo, hi)

    def _check_tolerance(self, parameters, context, dem, chosen, triangles):
        """The independent check of the ε bound after the choice (the slack guarantees it)."""
        tolerance = self._tolerance(parameters, context)
        grid, cols, rows = self._on_grid(parameters, context, dem, chosen)
        fit = evaluate_tin(grid.z, grid.valid, cols, rows, chosen[:, 2], triangles)
        if fit.max_error > tolerance * (1 + 1e-9):
            raise QgsProcessingException(
                self.tr(
                    "Internal error: the chosen TIN is {:g} from the DEM, above ε = {:g}; nothing was written. "
                    "Please report this with the data."
                ).format(fit.max_error, tolerance)
            )


def _missing(value):
    return value is None or (isinstance(value, float) and math.isnan(value))


def _number(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan
