"""Processing algorithm demsimplifier:removeextrema, "Remove pits and peaks within uncertainty"."""

import math
import time

import numpy as np
from qgis.core import (
    Qgis,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterRasterDestination,
)

from ..core.outputs import check_geotiff_path, write_geotiff
from ..core.realism.raster import CONNECTIVITIES, MODES, remove_extrema
from .help import short_help
from .postprocessing import set_up_on_completion
from .realism_shared import RealismAlgorithm
from .styles import ELEVATION_STYLE, write_style_beside


class RemoveExtremaAlgorithm(RealismAlgorithm):
    MODE = "MODE"
    CONNECTIVITY = "CONNECTIVITY"
    BOUNDARY_DRAINS = "BOUNDARY_DRAINS"
    OUTPUT = "OUTPUT"
    # The results, as (name, help); each labelled by its name ("Pits before").
    RESULTS = (
        ("PITS_BEFORE", "the number of pits in the input DEM."),
        ("PITS_AFTER", "the number of pits left."),
        ("PEAKS_BEFORE", "the number of peaks in the input DEM."),
        ("PEAKS_AFTER", "the number of peaks left."),
        ("MAX_CHANGE", "the largest change of a cell, in z units."),
        ("MEAN_CHANGE", "the mean change over the valid cells, in z units."),
        ("CELLS_CHANGED", "the number of cells whose elevation changed."),
    )

    def name(self):
        return "removeextrema"

    def displayName(self):
        return self.tr("Remove pits and peaks within uncertainty")

    def tags(self):
        return self.tr("pits,sinks,fill,depressions,peaks,extrema,hydrology,uncertainty,dem,realistic").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Removes spurious pits (sinks) and/or peaks from a DEM without moving any cell outside its "
                "uncertainty: each elevation is only known to lie within ± the uncertainty, and the algorithm chooses "
                "inside those intervals a surface with as few local minima and/or maxima as possible. Unlike a sink "
                "fill, no cell changes by more than its uncertainty. A pit (peak) is a plateau, connected cells of "
                "equal elevation, whose neighbours are all higher (lower).\n\n"
                "Guarantee: every output cell lies within its interval; nodata stays nodata. For pits alone (or peaks "
                "alone) the number left is the smallest possible (Gray, Kammer, Löffler & Silveira, Removing Local "
                "Extrema from Imprecise Terrains): no choice inside the intervals removes the pits that remain. "
                "Removing both is NP-hard; Pits and peaks alternates the two optimal passes, a heuristic."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.add_uncertainty_parameters()
        self.add_choice(
            self.MODE, self.tr("Remove"), MODES, self.tr("the local minima (pits), the local maxima (peaks), or both.")
        )
        self.add_choice(
            self.CONNECTIVITY,
            self.tr("Connectivity"),
            CONNECTIVITIES,
            self.tr(
                "8: cells sharing a side or a corner are neighbours, as in SAGA's and GRASS's fill tools; 4: "
                "sides only."
            ),
        )
        self.add(
            QgsProcessingParameterBoolean(self.BOUNDARY_DRAINS, self.tr("Edges and nodata drain"), True),
            self.tr(
                "plateaus touching the raster's edge or nodata are open (water leaves the DEM there; the terrain "
                "may continue beyond) and count neither as pits nor as peaks."
            ),
        )
        self.add(
            QgsProcessingParameterRasterDestination(self.OUTPUT, self.tr("Realistic DEM")),
            self.tr(
                "the chosen DEM, as a GeoTIFF (.tif) on the same grid, CRS and nodata, Float32 (Float64 if the "
                "input is); it may not be the input DEM."
            ),
        )
        for name, help_text in self.RESULTS:
            self.add_output(QgsProcessingOutputNumber(name, name.replace("_", " ").capitalize()), self.tr(help_text))

    def processAlgorithm(self, parameters, context, feedback):
        started = time.perf_counter()
        layer, grid = self.dem_layer_and_grid(parameters, context)
        band = self.parameterAsInt(parameters, self.BAND, context)
        mode = self.parameter_choice(parameters, self.MODE, MODES, context)
        connectivity = self.parameter_choice(parameters, self.CONNECTIVITY, CONNECTIVITIES, context)
        drains = self.parameterAsBoolean(parameters, self.BOUNDARY_DRAINS, context)
        wide = layer.dataProvider().dataType(band) == Qgis.DataType.Float64
        dtype = np.float64 if wide else np.float32

        output = self.parameterAsOutputLayer(parameters, self.OUTPUT, context)
        with self.core_errors():
            check_geotiff_path(output)  # before the work

        feedback.setProgressText(self.tr("Choosing elevations…"))
        with self.core_errors():
            # The intervals are passed on, not kept: core lets go of them once narrowed.
            result = remove_extrema(
                grid,
                self.grid_intervals(parameters, context, grid),
                mode,
                connectivity,
                drains,
                dtype,
                progress=feedback.setProgress,
                is_cancelled=feedback.isCanceled,
            )
        nodata = self._nodata(layer, band)
        z_range = result.value_range(grid.valid)
        with self.outputs_removed_on_failure():
            values = np.where(grid.valid, result.z, np.nan)
            write_geotiff(
                output, values, grid.geotransform, layer.crs().toWkt(), nodata=nodata, dtype=dtype, outputs=self.outputs
            )
            write_style_beside(self.outputs, output, ELEVATION_STYLE, z_range)
        set_up_on_completion(context, output, style=ELEVATION_STYLE, value_range=z_range, name=self.tr("Realistic DEM"))
        results = {self.OUTPUT: output, **result.named_results()}
        feedback.pushInfo(
            self.tr(
                "Pits {} → {}, peaks {} → {} ({}-connected); {} cells changed, by at most {:g} (mean {:g}); {:.2f} s."
            ).format(
                result.pits_before,
                result.pits_after,
                result.peaks_before,
                result.peaks_after,
                connectivity,
                result.cells_changed,
                result.max_change,
                result.mean_change,
                time.perf_counter() - started,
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
