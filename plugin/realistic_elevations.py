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
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterLayer,
)

from ..core.realism.choose import Objective, choose_elevations
from ..core.realism.graph import tin_graph
from ..core.realism.intervals import Intervals, constant_intervals, slack_intervals
from ..core.report.measure import check_single_valued, tin_from_corners
from ..core.sampling import centre_cells
from ..core.tin.evaluate import evaluate_tin
from .compat import FIELD_PARAMETER_NUMERIC, NUMBER_DOUBLE, SOURCE_POINT, SOURCE_POLYGON
from .features import realistic_triangle_rows
from .raster import dem_grid
from .realism_algorithm import RealismAlgorithm, add_measure_outputs, measure_results, report_choice, require_cone_solver
from .tin_source import triangle_corners

OBJECTIVES = list(Objective)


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
        return self.tr(
            "Chooses the elevation of every TIN vertex inside its uncertainty interval so that the TIN is as "
            "realistic as possible for the chosen objective, and writes the same triangles with the chosen z.\n\n"
            "Objectives: fewest local extrema (pits and peaks together: exact on a triangulated polygon by the "
            "dynamic program of Lubiw & Stroud's Theorem 3, otherwise a heuristic, as the problem is NP-hard); "
            "fewest local minima (pits) or fewest local maxima (peaks) alone (optimal, Gray et al.); fewest "
            "coplanar patches (NP-hard: Theorem 5's 5-approximation when the triangles form a strip, a region-growing "
            "heuristic otherwise); smallest surface area and least maximum steepness (optimal: second-order cone "
            "programs; steepness also minimises its second level). The last two need the Python package clarabel "
            "(pip install clarabel into QGIS's Python; the message says how on each system); TINs of more than "
            "50 000 triangles are solved in overlapping tiles, which is no longer a proven optimum.\n\n"
            "Guarantee: every vertex stays inside its interval. With a DEM and a tolerance ε the intervals are "
            "the TIN's slack: any choice inside them keeps the TIN within ε of every valid DEM cell, and the "
            "result is checked at every cell.\n\n"
            "TIN: a layer of triangles with Z (e.g. the output of Simplify DEM to TIN).\n"
            "Objective: what to minimise.\n"
            "Uncertainty ± (z units): the intervals [z − ±, z + ±] when neither a vertex layer nor a DEM is given.\n"
            "Vertices with bounds, lower bound field, upper bound field: optional point layer whose points sit "
            "on the TIN's vertices (same x, y) with numeric fields giving each vertex's interval.\n"
            "DEM, Elevation band: optional; the TIN's slack against this DEM (the TIN's vertices must be its "
            "cell centres, as in Simplify DEM to TIN's output).\n"
            "Tolerance ε: optional, used only with a DEM, and then required: the ε the TIN keeps, in the DEM's "
            "z units.\n"
            "Edges drain: plateaus on the TIN's outer edges count neither as pits nor peaks (default: the "
            "papers' definition, they count).\n"
            "Result: PolygonZ triangles with tri_id, v1, v2, v3, max_change (largest change of a corner) and "
            "slope_deg. OBJECTIVE_BEFORE and OBJECTIVE_AFTER give the objective for the input elevations "
            "and the chosen ones (a count, an area in squared map units — metres on a geographic CRS — or a "
            "slope in degrees); every objective is also reported, whatever was chosen: EXTREMA_*, MINIMA_*, "
            "MAXIMA_*, PATCHES_* (maximal sets of coplanar neighbouring triangles), BENDS_* (edges between "
            "triangles that are not coplanar), AREA_*, MAX_SLOPE_* (degrees), with _BEFORE and _AFTER; "
            "SECOND_SLOPE the second steepness level, only when least steepness was chosen; DROPPED_TRIANGLES the "
            "triangles without area left out. A measure that does not apply is left out of the results, never "
            "reported as NaN."
        )

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterFeatureSource(self.TIN, self.tr("TIN"), [SOURCE_POLYGON]))
        self.addParameter(
            QgsProcessingParameterEnum(self.OBJECTIVE, self.tr("Objective"),
                                       options=[self.tr(objective_label(o)) for o in OBJECTIVES], defaultValue=0)
        )
        self.add_uncertainty_parameters(raster=False)
        self.addParameter(
            QgsProcessingParameterFeatureSource(self.VERTICES, self.tr("Vertices with bounds"), [SOURCE_POINT], optional=True)
        )
        for name, label in ((self.LO_FIELD, "Lower bound field"), (self.HI_FIELD, "Upper bound field")):
            self.addParameter(
                QgsProcessingParameterField(name, self.tr(label), parentLayerParameterName=self.VERTICES,
                                            type=FIELD_PARAMETER_NUMERIC, optional=True)
            )
        self.addParameter(QgsProcessingParameterRasterLayer(self.DEM, self.tr("DEM (for the ε slack)"), optional=True))
        self.addParameter(QgsProcessingParameterBand(self.DEM_BAND, self.tr("Elevation band"), 1, self.DEM, optional=True))
        self.addParameter(
            QgsProcessingParameterNumber(self.TOLERANCE, self.tr("Tolerance ε (z units, only with a DEM)"), NUMBER_DOUBLE,
                                         None, optional=True, minValue=0.0)
        )
        self.addParameter(QgsProcessingParameterBoolean(self.BOUNDARY_DRAINS, self.tr("Edges drain"), False))
        self.add_layer_output(self.OUTPUT, self.tr("Realistic TIN"), SOURCE_POLYGON)
        for name in ("OBJECTIVE_BEFORE", "OBJECTIVE_AFTER"):
            self.addOutput(QgsProcessingOutputNumber(name, name.replace("_", " ").capitalize()))
        add_measure_outputs(self)
        self.addOutput(QgsProcessingOutputNumber("SECOND_SLOPE", self.tr("Second steepness level (degrees)")))
        self.addOutput(QgsProcessingOutputNumber("DROPPED_TRIANGLES", self.tr("Triangles without area left out")))

    def processAlgorithm(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, self.TIN, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.TIN))
        dem = self.parameterAsRasterLayer(parameters, self.DEM, context)
        crs = dem.crs() if dem is not None else source.sourceCrs()
        objective = OBJECTIVES[self.parameterAsEnum(parameters, self.OBJECTIVE, context)]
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
                graph, intervals, objective, vertices[:, 2], triangles,
                boundary_drains=self.parameterAsBoolean(parameters, self.BOUNDARY_DRAINS, context),
                is_cancelled=feedback.isCanceled, xy=vertices[:, :2], geographic=crs.isGeographic(),
            )
        chosen = vertices.copy()
        chosen[:, 2] = choice.z
        if dem is not None:
            self._check_tolerance(parameters, context, dem, chosen, triangles)
        with self.outputs_removed_on_failure():
            dest_id = self.write_layer(
                parameters, self.OUTPUT, context, realistic_triangle_rows(chosen, triangles, vertices[:, 2], crs.isGeographic()), crs, feedback
            )
        report_choice(self, feedback, choice)
        results = {
            self.OUTPUT: dest_id, "OBJECTIVE_BEFORE": choice.before, "OBJECTIVE_AFTER": choice.after,
            **measure_results(choice), "SECOND_SLOPE": choice.second_slope_deg,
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
        return constant_intervals(vertices[:, 2], self.parameterAsDouble(parameters, self.UNCERTAINTY, context))

    def _tolerance(self, parameters, context):
        """TOLERANCE, 0 when it is left empty (it is optional: only a DEM needs it), whatever
        parameterAsDouble makes of a missing optional number on this QGIS version."""
        value = parameters.get(self.TOLERANCE)
        if value is None or (isinstance(value, str) and not value.strip()):
            return 0.0
        return self.parameterAsDouble(parameters, self.TOLERANCE, context)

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
                self.tr("Internal error: the chosen TIN is {:g} from the DEM, above ε = {:g}; nothing was written. "
                        "Please report this with the data.").format(fit.max_error, tolerance)
            )


def objective_label(objective):
    """The objective's label as the Objective list shows it: capitalised, like the other algorithms' options."""
    return objective.label[:1].upper() + objective.label[1:]


def _missing(value):
    return value is None or (isinstance(value, float) and math.isnan(value))


def _number(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan
