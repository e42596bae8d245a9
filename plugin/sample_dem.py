"""Processing algorithm demsimplifier:sampledem, "Sample DEM to points"."""

from qgis.core import QgsProcessingParameterNumber

from ..core.sampling import sample_points
from .checked_algorithm import CheckedAlgorithm
from .compat import NUMBER_INTEGER, SOURCE_POINT, WKB_POINT_Z
from .features import sample_features, sample_fields
from .help import short_help
from .postprocessing import set_up_on_completion
from .styles import SAMPLE_STYLE


class SampleDemAlgorithm(CheckedAlgorithm):
    STRIDE = "STRIDE"
    OUTPUT = "OUTPUT"
    ICON = "sample_dem.svg"

    def name(self):
        return "sampledem"

    def displayName(self):
        return self.tr("Sample DEM to points")

    def tags(self):
        return self.tr("points,samples,cell centres,terrain,dem,elevation").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Turns the valid cells of a DEM band into a PointZ layer of their cell centres: the samples that "
                '"Simplify DEM to TIN" approximates, read the same way. Nodata cells give no point. It is the first '
                "step of the point-based tools: DEM, then points, then a partition or a TIN of scattered points."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.add(
            QgsProcessingParameterNumber(self.STRIDE, self.tr("Stride (cells)"), NUMBER_INTEGER, 1, minValue=1),
            self.tr(
                "keep the cells whose row and column are multiples of the stride, the first and last rows and "
                "columns holding valid cells, and the outermost valid cell at both ends of every kept row and "
                "column, so that the samples (and a TIN of them) span the valid cells' whole extent; 1 keeps every "
                "valid cell."
            ),
        )
        self.add_layer_output(
            self.OUTPUT,
            self.tr("Samples"),
            SOURCE_POINT,
            self.tr(
                "one PointZ feature per kept cell, at its centre in the DEM's CRS, with its elevation z and its "
                "DEM row and col, in row-major order."
            ),
        )

    def processAlgorithm(self, parameters, context, feedback):
        layer, grid = self.dem_layer_and_grid(parameters, context)
        with self.core_errors():
            samples = sample_points(grid, self.parameterAsInt(parameters, self.STRIDE, context), edges=True)
        fields = sample_fields()
        with self.outputs_removed_on_failure():
            dest_id = self.write_sink(
                parameters,
                self.OUTPUT,
                context,
                fields,
                WKB_POINT_Z,
                layer.crs(),
                sample_features(samples, fields),
                len(samples.z),
                feedback,
                SAMPLE_STYLE,
            )
            set_up_on_completion(context, dest_id, style=SAMPLE_STYLE, name=self.tr("Sample points"))
        feedback.pushInfo(self.tr("{} sample points.").format(len(samples.z)))
        return {self.OUTPUT: dest_id}
