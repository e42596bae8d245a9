"""Processing algorithm demsimplifier:sampledem, "Sample DEM to points"."""

from qgis.core import QgsProcessingParameterNumber

from ..core.sampling import sample_points
from .checked_algorithm import CheckedAlgorithm
from .compat import NUMBER_INTEGER, SOURCE_POINT, WKB_POINT_Z
from .features import sample_features, sample_fields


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
        return self.tr(
            "Turns the valid cells of a DEM band into a PointZ layer of their cell centres: the "
            "samples that \"Simplify DEM to TIN\" approximates, read the same way.\n\n"
            "DEM: the elevation raster. It must be north-up; warp rotated or sheared rasters first. "
            "The nodata settings of the layer (source and user nodata) are honoured, and nodata "
            "cells give no point.\n"
            "Elevation band: the band holding elevations.\n"
            "Stride: keep only the cells whose row and column are multiples of the stride, and the "
            "first and last rows and columns holding valid cells, with the outermost valid cell at "
            "both ends of every kept row and column, so the samples (and a TIN of them) span the "
            "valid cells' whole extent; 1 keeps every valid cell.\n"
            "Samples: one PointZ feature per kept cell, in the DEM's CRS, with its elevation z and "
            "its DEM row and col. Points come in row-major order."
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.addParameter(
            QgsProcessingParameterNumber(self.STRIDE, self.tr("Stride (cells)"), NUMBER_INTEGER, 1, minValue=1)
        )
        self.add_layer_output(self.OUTPUT, self.tr("Samples"), SOURCE_POINT)

    def processAlgorithm(self, parameters, context, feedback):
        layer, grid = self.dem_layer_and_grid(parameters, context)
        with self.core_errors():
            samples = sample_points(grid, self.parameterAsInt(parameters, self.STRIDE, context), edges=True)
        fields = sample_fields()
        with self.outputs_removed_on_failure():
            dest_id = self.write_sink(
                parameters, self.OUTPUT, context, fields, WKB_POINT_Z, layer.crs(),
                sample_features(samples, fields), len(samples.z), feedback,
            )
        feedback.pushInfo(self.tr("{} sample points.").format(len(samples.z)))
        return {self.OUTPUT: dest_id}
