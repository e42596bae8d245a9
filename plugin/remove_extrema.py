"""Processing algorithm demsimplifier:removeextrema, "Remove pits and peaks within uncertainty"."""

import math
import time

import numpy as np
from qgis.core import (
    Qgis,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterEnum,
    QgsProcessingParameterRasterDestination,
)

from ..core.outputs import check_geotiff_path, write_geotiff
from ..core.realism.raster import MODES, remove_extrema
from .realism_algorithm import UNCERTAINTY_HELP, RealismAlgorithm

CONNECTIVITIES = (8, 4)


class RemoveExtremaAlgorithm(RealismAlgorithm):
    MODE = "MODE"
    CONNECTIVITY = "CONNECTIVITY"
    BOUNDARY_DRAINS = "BOUNDARY_DRAINS"
    OUTPUT = "OUTPUT"
    RESULTS = ("PITS_BEFORE", "PITS_AFTER", "PEAKS_BEFORE", "PEAKS_AFTER", "MAX_CHANGE", "MEAN_CHANGE", "CELLS_CHANGED")

    def name(self):
        return "removeextrema"

    def displayName(self):
        return self.tr("Remove pits and peaks within uncertainty")

    def tags(self):
        return self.tr("pits,sinks,fill,depressions,peaks,extrema,hydrology,uncertainty,dem,realistic").split(",")

    def shortHelpString(self):
        return self.tr(
            "Removes spurious pits (sinks) and/or peaks from a DEM without moving any cell outside its "
            "uncertainty: each cell's elevation is only known to lie within ± the uncertainty, and the "
            "algorithm chooses, inside those intervals, a surface with as few local minima and/or maxima as "
            "possible. Unlike a sink fill, no cell changes by more than its uncertainty.\n\n"
            "Guarantee: every output cell lies within its interval; nodata stays nodata. For pits alone "
            "(or peaks alone) the number left is the smallest possible (Gray, Kammer, Löffler & Silveira, "
            "Removing Local Extrema from Imprecise Terrains): the pits that remain cannot be removed by any "
            "choice inside the intervals. Removing both at once is NP-hard; mode \"both\" alternates the two "
            "optimal passes, a heuristic.\n\n"
            "A pit or peak is a plateau (connected cells of equal elevation) whose neighbours are all higher "
            "(lower).\n\n"
            "DEM: the elevation raster (north-up; nodata honoured).\n"
            "Elevation band: the band holding elevations.\n"
            + UNCERTAINTY_HELP +
            "Remove: pits, peaks, or both.\n"
            "Connectivity: 8 (cells sharing a side or a corner are neighbours, as in SAGA's and GRASS's fill "
            "tools) or 4 (sides only).\n"
            "Edges and nodata drain: plateaus touching the raster's edge or nodata are open (water leaves "
            "the DEM there; the terrain may continue beyond) and are counted neither as pits nor peaks.\n"
            "Output: the chosen DEM, on the same grid, CRS and nodata, Float32 (Float64 if the input is), as a "
            "GeoTIFF (.tif); it may not be the input DEM.\n\n"
            "Results: PITS_BEFORE, PITS_AFTER, PEAKS_BEFORE, PEAKS_AFTER, MAX_CHANGE and MEAN_CHANGE (z units, "
            "over valid cells) and CELLS_CHANGED."
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.add_uncertainty_parameters()
        self.addParameter(
            QgsProcessingParameterEnum(
                self.MODE, self.tr("Remove"), options=[self.tr("Pits"), self.tr("Peaks"), self.tr("Pits and peaks")],
                defaultValue=0,
            )
        )
        self.addParameter(
            QgsProcessingParameterEnum(
                self.CONNECTIVITY, self.tr("Connectivity"),
                options=[self.tr("8 neighbours"), self.tr("4 neighbours")], defaultValue=0,
            )
        )
        self.addParameter(QgsProcessingParameterBoolean(self.BOUNDARY_DRAINS, self.tr("Edges and nodata drain"), True))
        self.addParameter(QgsProcessingParameterRasterDestination(self.OUTPUT, self.tr("Realistic DEM")))
        for name in self.RESULTS:
            self.addOutput(QgsProcessingOutputNumber(name, name.replace("_", " ").capitalize()))

    def processAlgorithm(self, parameters, context, feedback):
        started = time.perf_counter()
        layer, grid = self.dem_layer_and_grid(parameters, context)
        band = self.parameterAsInt(parameters, self.BAND, context)
        intervals = self.grid_intervals(parameters, context, grid)
        mode = MODES[self.parameterAsEnum(parameters, self.MODE, context)]
        connectivity = CONNECTIVITIES[self.parameterAsEnum(parameters, self.CONNECTIVITY, context)]
        drains = self.parameterAsBoolean(parameters, self.BOUNDARY_DRAINS, context)
        wide = layer.dataProvider().dataType(band) == Qgis.DataType.Float64
        dtype = np.float64 if wide else np.float32

        output = self.parameterAsOutputLayer(parameters, self.OUTPUT, context)
        with self.core_errors():
            check_geotiff_path(output)  # before the work

        feedback.setProgressText(self.tr("Choosing elevations…"))
        with self.core_errors():
            result = remove_extrema(
                grid, intervals, mode, connectivity, drains, dtype,
                progress=feedback.setProgress, is_cancelled=feedback.isCanceled,
            )
        nodata = self._nodata(layer, band)
        with self.outputs_removed_on_failure():
            values = np.where(grid.valid, result.z, np.nan)
            write_geotiff(output, values, grid.geotransform, layer.crs().toWkt(), nodata=nodata, dtype=dtype,
                          outputs=self.outputs)
        results = {
            self.OUTPUT: output,
            "PITS_BEFORE": result.pits_before, "PITS_AFTER": result.pits_after,
            "PEAKS_BEFORE": result.peaks_before, "PEAKS_AFTER": result.peaks_after,
            "MAX_CHANGE": result.max_change, "MEAN_CHANGE": result.mean_change,
            "CELLS_CHANGED": result.cells_changed,
        }
        feedback.pushInfo(
            self.tr(
                "Pits {} → {}, peaks {} → {} ({}-connected); {} cells changed, by at most {:g} (mean {:g}); {:.2f} s."
            ).format(
                result.pits_before, result.pits_after, result.peaks_before, result.peaks_after, connectivity,
                result.cells_changed, result.max_change, result.mean_change, time.perf_counter() - started,
            )
        )
        return results

    @staticmethod
    def _nodata(layer, band):
        """The input's nodata value when it uses one, else NaN (the output's voids stay voids)."""
        provider = layer.dataProvider()
        if provider.sourceHasNoDataValue(band) and provider.useSourceNoDataValue(band):
            value = provider.sourceNoDataValue(band)
            if math.isfinite(value):
                return value
        return math.nan
