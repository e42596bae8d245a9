"""Processing algorithm demsimplifier:tinerror, "TIN error report"."""

import math

from qgis.core import (
    QgsProcessingException,
    QgsProcessingMultiStepFeedback,
    QgsProcessingOutputNumber,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterDestination,
)

from ..core.outputs import check_geotiff_path, write_geotiff
from ..core.report import measurable_tin, measure_tin, write_report
from ..core.report.html import MISSING_MATPLOTLIB
from .checked_algorithm import CheckedAlgorithm
from .compat import NUMBER_DOUBLE, SOURCE_POLYGON
from .help import short_help
from .postprocessing import set_up_on_completion
from .styles import ERROR_STYLE, write_style_beside
from .tin_source import triangle_corners


class TinErrorAlgorithm(CheckedAlgorithm):
    ICON = "tin_error.svg"
    INPUT = "DEM"
    TIN = "TIN"
    TOLERANCE = "TOLERANCE"
    OUTPUT_ERROR = "OUTPUT_ERROR"
    OUTPUT_HTML = "OUTPUT_HTML"
    # The results, as (name, label, help).
    NUMBERS = (
        ("MAX_ERROR", "Maximum |TIN − DEM|", "the largest |TIN − DEM| over the covered valid cells."),
        ("RMSE", "Root mean square error", "the root mean square of TIN − DEM over the covered valid cells."),
        ("MEAN_ERROR", "Mean error (TIN − DEM)", "the mean of TIN − DEM, signed, over the covered valid cells."),
        (
            "P95_ERROR",
            "95th percentile of |TIN − DEM|",
            "the 95th percentile of |TIN − DEM| over the covered valid cells.",
        ),
        ("UNCOVERED_CELLS", "Valid cells outside every triangle", "the number of valid cells that no triangle covers."),
        (
            "OVERLAP_CELLS",
            "Cells where overlapping triangles disagree",
            "the number of cells claimed by two triangles that disagree there (triangles sharing an edge agree on it).",
        ),
        (
            "NON_TRIANGLES",
            "Features or parts that are not triangles",
            "the number of features or parts left out because they are not triangles.",
        ),
        ("VERTEX_COUNT", "Number of vertices", "the number of the TIN's distinct vertices."),
        ("TRIANGLE_COUNT", "Number of triangles", "the number of triangles measured."),
        ("COMPRESSION", "Valid cells per vertex", "the DEM's valid cells per TIN vertex."),
    )

    def name(self):
        return "tinerror"

    def displayName(self):
        return self.tr("TIN error report")

    def tags(self):
        return self.tr("tin,error,accuracy,rmse,validation,quality,report,dem,compare").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Measures how far a TIN is from a DEM at every valid cell centre, whichever tool made the TIN (this "
                "plugin, pydelatin, tin-terrain, a LandXML import…), and writes the error raster and an optional HTML "
                "report.\n\n"
                "The TIN's triangles are rasterized afresh onto the DEM's cell centres and interpolated linearly "
                'inside each triangle, by the same independent evaluator that checks "Simplify DEM to TIN"; nothing '
                "the TIN's maker recorded is trusted. A TIN in another CRS than the DEM is reprojected to the DEM's."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters(self.tr("the reference elevation raster; its nodata cells are not measured."))
        self.add(
            QgsProcessingParameterFeatureSource(self.TIN, self.tr("TIN (triangles with Z)"), [SOURCE_POLYGON]),
            self.tr(
                "PolygonZ or MultiPolygonZ features of triangles, or TIN geometries; features or parts that are "
                "not triangles (other polygons, holes, collinear corners) are left out and counted in "
                "NON_TRIANGLES, and a TIN without a CRS is refused when the DEM has one."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.TOLERANCE, self.tr("Tolerance ε to mark (z units)"), NUMBER_DOUBLE, optional=True, minValue=0.0
            ),
            self.tr(
                "when set, ε is marked on the histogram, scales the error raster's colour ramp, and the report "
                "says whether every valid cell is within it."
            ),
        )
        self.add(
            QgsProcessingParameterRasterDestination(self.OUTPUT_ERROR, self.tr("Error raster (TIN − DEM)")),
            self.tr(
                "TIN − DEM at every valid cell centre (positive where the TIN is above the DEM), on the DEM's "
                "grid, Float32, nodata where the cell is nodata or outside every triangle; it opens with a "
                "diverging colour ramp centred on 0."
            ),
        )
        self.add(
            QgsProcessingParameterFileDestination(
                self.OUTPUT_HTML,
                self.tr("HTML report"),
                self.tr("HTML files (*.html)"),
                optional=True,
                createByDefault=False,
            ),
            self.tr(
                "a single HTML file with its pictures embedded: hillshades of the DEM and of the TIN, the error "
                "map, the error histogram, the wireframe and the numbers (the pictures need matplotlib)."
            ),
        )
        for name, label, help_text in self.NUMBERS:
            self.add_output(QgsProcessingOutputNumber(name, self.tr(label)), self.tr(help_text))

    def checkParameterValues(self, parameters, context):
        tolerance = self.optional_number(parameters, self.TOLERANCE, context)
        if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
            return False, self.tr(
                "The tolerance ε must be a finite number greater than 0, got {}: set TOLERANCE to the "
                "vertical error you accept, or leave it empty."
            ).format(parameters.get(self.TOLERANCE))  # as given: "ten" reads as 0
        return super().checkParameterValues(parameters, context)

    def processAlgorithm(self, parameters, context, feedback):
        layer, grid = self.dem_layer_and_grid(parameters, context)
        source = self.parameterAsSource(parameters, self.TIN, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.TIN))
        tolerance = self.optional_number(parameters, self.TOLERANCE, context)
        crs = self._tin_crs(layer.crs(), source.sourceCrs(), feedback)
        steps = QgsProcessingMultiStepFeedback(3, feedback)
        error_path = self.parameterAsOutputLayer(parameters, self.OUTPUT_ERROR, context)
        html_path = self.parameterAsFileOutput(parameters, self.OUTPUT_HTML, context)
        with self.core_errors():
            check_geotiff_path(error_path)  # before the work

        steps.setProgressText(self.tr("Reading the triangles…"))
        with self.core_errors():
            corners, n_non_triangles = triangle_corners(source, crs, context.transformContext(), steps)
            if steps.isCanceled():
                raise QgsProcessingException(self.tr("Cancelled: no output was written."))
            vertices, triangles, n_non_triangles = measurable_tin(corners, n_non_triangles, "the TIN layer")
            steps.setCurrentStep(1)
            steps.setProgressText(self.tr("Measuring the TIN at every valid cell…"))
            measured = measure_tin(grid, vertices, triangles, is_cancelled=steps.isCanceled)

        steps.setCurrentStep(2)
        steps.setProgressText(self.tr("Writing the results…"))
        error_range = measured.ramp_range(tolerance)
        with self.outputs_removed_on_failure():
            write_geotiff(
                error_path,
                measured.error,
                grid.geotransform,
                layer.crs().toWkt(),
                nodata=math.nan,
                outputs=self.outputs,
            )
            write_style_beside(self.outputs, error_path, ERROR_STYLE, error_range)
            if html_path:
                if not write_report(
                    html_path,
                    grid,
                    measured,
                    vertices,
                    triangles,
                    tolerance,
                    n_non_triangles,
                    geographic=layer.crs().isGeographic(),
                    title=self.tr("TIN error report: {}").format(source.sourceName()),
                    outputs=self.outputs,
                ):
                    feedback.pushWarning(MISSING_MATPLOTLIB)
            if steps.isCanceled():
                raise QgsProcessingException(self.tr("Cancelled: no output was written."))
        set_up_on_completion(
            context, error_path, style=ERROR_STYLE, value_range=error_range, name=self.tr("Error (TIN − DEM)")
        )

        results = {self.OUTPUT_ERROR: error_path, **measured.named_results(n_non_triangles)}
        if html_path:
            results[self.OUTPUT_HTML] = html_path
        feedback.pushInfo(
            self.tr(
                "{} triangles, {} vertices over {} valid cells: maximum |error| {:g}, RMSE {:g}, 95th percentile "
                "{:g}; {} valid cells uncovered, {} cells where triangles disagree, {} non-triangles."
            ).format(
                measured.triangle_count,
                measured.vertex_count,
                measured.n_valid,
                measured.max_error,
                measured.rmse,
                measured.p95_error,
                measured.n_uncovered,
                measured.n_overlap,
                n_non_triangles,
            )
        )
        if tolerance is not None:
            within = measured.max_error <= tolerance and measured.n_uncovered == 0
            feedback.pushInfo(
                self.tr("Every valid cell is within ε = {:g}.").format(tolerance)
                if within
                else self.tr("The TIN is NOT within ε = {:g} at every valid cell.").format(tolerance)
            )
        return results

    def _tin_crs(self, dem_crs, tin_crs, feedback):
        """The CRS to read the TIN in: the DEM's, saying when that reprojects it."""
        if _is_known(dem_crs) and not _is_known(tin_crs):
            raise QgsProcessingException(
                self.tr(
                    "The TIN layer has no CRS (or an unknown one) while the DEM is in {}: set the TIN layer's CRS "
                    "(Layer Properties → Source → Assigned coordinate reference system) and run again."
                ).format(dem_crs.authid() or dem_crs.description())
            )
        if not _is_known(dem_crs):
            if _is_known(tin_crs):
                feedback.pushWarning(
                    self.tr("The DEM has no CRS: the TIN's coordinates ({}) are taken to be the DEM's.").format(
                        tin_crs.authid()
                    )
                )
            return tin_crs
        if tin_crs != dem_crs:
            feedback.pushInfo(
                self.tr("The TIN is in {} and the DEM in {}: the TIN is reprojected to the DEM's CRS.").format(
                    tin_crs.authid() or tin_crs.description(), dem_crs.authid() or dem_crs.description()
                )
            )
        return dem_crs


# The CRS names the GeoPackage standard gives layers of no known CRS (srs_id 0 and -1).
_GEOPACKAGE_UNDEFINED = {"Undefined geographic SRS", "Undefined cartesian SRS"}


def _is_known(crs):
    return crs.isValid() and crs.description() not in _GEOPACKAGE_UNDEFINED
