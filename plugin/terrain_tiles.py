"""Processing algorithm demsimplifier:terraintiles, "DEM to Cesium terrain tiles"."""

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
)

from ..core.dem_options import NODATA_MODE, check_tolerance
from ..core.errors import InputError
from ..core.terrain_tiles import write_pyramid
from ..core.terrain_tiles.pyramid import DEFAULT_NODATA_MODE
from .checked_algorithm import CheckedAlgorithm
from .compat import NUMBER_DOUBLE, NUMBER_INTEGER
from .help import short_help
from .tiled_run import raster_source

# MAX_ZOOM's value for "the level whose tile spacing matches the DEM's cell size".
AUTOMATIC_MAX_ZOOM = -1


class TerrainTilesAlgorithm(CheckedAlgorithm):
    TOLERANCE = "TOLERANCE"
    MIN_ZOOM = "MIN_ZOOM"
    MAX_ZOOM = "MAX_ZOOM"
    NODATA_MODE = "NODATA_MODE"
    VERTEX_NORMALS = "VERTEX_NORMALS"
    METADATA = "METADATA"
    MEMORY_LIMIT = "MEMORY_LIMIT"
    WORKERS = "WORKERS"
    DASK_SCHEDULER = "DASK_SCHEDULER"
    OUTPUT = "OUTPUT"
    TILE_COUNT = "TILE_COUNT"
    LEVELS = "LEVELS"
    BYTES = "BYTES"

    def name(self):
        return "terraintiles"

    def displayName(self):
        return self.tr("DEM to Cesium terrain tiles")

    def tags(self):
        return self.tr("cesium,quantized-mesh,terrain,tiles,3d,globe,web,tin,dem,elevation,tolerance").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Writes a DEM band as a pyramid of Cesium quantized-mesh-1.0 terrain tiles (geographic tiling, "
                "EPSG:4326, TMS) in a folder with its layer.json, for CesiumJS's CesiumTerrainProvider or any "
                "server of Cesium terrain.\n\n"
                "Guarantee: each tile's TIN is within its level's error of every valid cell of the level's grid "
                "(the DEM in EPSG:4326 at the level's sample spacing): ε at the maximum zoom, doubled at each level "
                "up but never above Cesium's own geometric error for the level, so that Cesium refines where it "
                "should; layer.json states each level's error. Neighbouring tiles share exactly the "
                "same border vertices, so the terrain has no cracks. Tiles entirely in nodata are not written, but for "
                "the parents of written tiles, which Cesium needs: the ellipsoid where the DEM gives their level no "
                "triangle. "
                "A DEM in another CRS is reprojected to EPSG:4326, its heights in metres."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.add(
            QgsProcessingParameterNumber(
                self.TOLERANCE, self.tr("Tolerance ε at the maximum zoom (metres)"), NUMBER_DOUBLE, 1.0, minValue=0.0
            ),
            self.tr(
                "the largest vertical error of the most detailed tiles, in the DEM's z units (metres); greater "
                "than 0. Each level up doubles it, up to Cesium's own geometric error for that level."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.MIN_ZOOM,
                self.tr("Minimum zoom level"),
                NUMBER_INTEGER,
                0,
                minValue=0,
            ),
            self.tr(
                "the coarsest level made from the DEM; below it only its tiles' ancestors are written, on the "
                "ellipsoid, down to the two root tiles Cesium starts from."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.MAX_ZOOM,
                self.tr("Maximum zoom level (-1 = from the cell size)"),
                NUMBER_INTEGER,
                AUTOMATIC_MAX_ZOOM,
                minValue=AUTOMATIC_MAX_ZOOM,
            ),
            self.tr(
                "the most detailed level written, where the error is ε; -1 for the level whose tile spacing "
                "matches the DEM's cell size."
            ),
        )
        self.add_choice(
            self.NODATA_MODE,
            self.tr("Nodata"),
            NODATA_MODE,
            self.tr(
                "what the triangles of a tile partly on nodata do: Fill gives the nodata cells the nearest valid "
                "heights (Cesium draws no globe where a tile has no triangle), Outline covers nodata cells next to "
                "valid ones, Holes keeps voids as holes; tiles entirely on nodata are never written."
            ),
            default=DEFAULT_NODATA_MODE,
        )
        self.add(
            QgsProcessingParameterBoolean(
                self.VERTEX_NORMALS,
                self.tr("Vertex normals (octvertexnormals extension)"),
                False,
            ),
            self.tr(
                "write oct-encoded vertex normals into every tile, for lighting in Cesium "
                "(requestVertexNormals: true); the tiles grow by 2 bytes a vertex."
            ),
        )
        self.add(
            QgsProcessingParameterBoolean(
                self.METADATA,
                self.tr("Metadata (metadata extension)"),
                True,
            ),
            self.tr(
                "write the metadata extension into every tile: JSON with its level and the level's error, and on "
                "every 10th level its descendants' availability (layer.json's metadataAvailability, as Cesium "
                "reads it)."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.MEMORY_LIMIT,
                self.tr("Memory limit (MiB, 0 = from the available memory)"),
                NUMBER_INTEGER,
                0,
                minValue=0,
            ),
            self.tr(
                "MiB the run may use besides QGIS itself, 0 for three quarters of the memory available; the DEM is "
                "read a block of tiles at a time within it."
            ),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterNumber(
                self.WORKERS,
                self.tr("Workers (0 = every core)"),
                NUMBER_INTEGER,
                0,
                minValue=0,
            ),
            self.tr("processes that make tiles at once, 0 for every core; 1 runs them inside QGIS itself."),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterString(
                self.DASK_SCHEDULER, self.tr("Dask scheduler (address; empty = local processes)"), "", optional=True
            ),
            self.tr(
                "the address of a Dask scheduler (e.g. tcp://10.0.0.5:8786) to make every level's tiles on instead "
                "of local processes; it needs dask.distributed here, and the scheduler and every worker need the "
                "library installed, of this plugin's version (pip install dem-simplifier[dask], from the wheel make "
                "wheel builds). The workers read the levels' rasters, written beside the terrain tiles folder: put "
                "that folder on a path they all reach (a shared folder)."
            ),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterFolderDestination(self.OUTPUT, self.tr("Terrain tiles folder")),
            self.tr(
                "the folder of the pyramid: layer.json and <zoom>/<x>/<y>.terrain, each tile gzipped (serve them "
                "with Content-Encoding: gzip); written whole when the run succeeds, replacing what it held."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.TILE_COUNT, self.tr("Number of tiles")),
            self.tr("the number of tiles written, over every level."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.LEVELS, self.tr("Number of levels")),
            self.tr("the number of zoom levels written, from the minimum to the maximum zoom."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.BYTES, self.tr("Size of the tiles (bytes)")),
            self.tr("the bytes of every tile written, gzipped, as they are stored and served."),
        )

    def checkParameterValues(self, parameters, context):
        try:
            check_tolerance(self.parameterAsDouble(parameters, self.TOLERANCE, context))
        except InputError:
            return False, self.tr(
                "The tolerance ε must be a finite number greater than 0, got {}: set TOLERANCE to the largest "
                "vertical error of the most detailed tiles, in metres."
            ).format(parameters.get(self.TOLERANCE))
        return super().checkParameterValues(parameters, context)

    def processAlgorithm(self, parameters, context, feedback):
        layer = self.parameterAsRasterLayer(parameters, self.INPUT, context)
        if layer is None:
            raise QgsProcessingException(self.invalidRasterError(parameters, self.INPUT))
        folder = self.parameterAsFileOutput(parameters, self.OUTPUT, context)
        max_zoom = self.parameterAsInt(parameters, self.MAX_ZOOM, context)
        feedback.setProgressText(self.tr("Writing terrain tiles…"))
        with self.core_errors():
            pyramid = write_pyramid(
                raster_source(layer, self.parameterAsInt(parameters, self.BAND, context)),
                folder,
                self.parameterAsDouble(parameters, self.TOLERANCE, context),
                min_zoom=self.parameterAsInt(parameters, self.MIN_ZOOM, context),
                max_zoom=None if max_zoom == AUTOMATIC_MAX_ZOOM else max_zoom,
                nodata_mode=self.parameter_choice(parameters, self.NODATA_MODE, NODATA_MODE, context),
                normals=self.parameterAsBool(parameters, self.VERTEX_NORMALS, context),
                metadata=self.parameterAsBool(parameters, self.METADATA, context),
                memory_limit=self.parameterAsInt(parameters, self.MEMORY_LIMIT, context),
                workers=self.parameterAsInt(parameters, self.WORKERS, context),
                scheduler=self.parameterAsString(parameters, self.DASK_SCHEDULER, context),
                progress=feedback.setProgress,
                is_cancelled=feedback.isCanceled,
                log=lambda line: feedback.pushInfo(self.tr("Terrain tiles: {}.").format(line)),
            )
        feedback.pushInfo(
            self.tr("{} tiles of levels {} to {}, {} bytes, in {}.").format(
                pyramid.n_tiles, pyramid.min_zoom, pyramid.max_zoom, pyramid.n_bytes, pyramid.folder
            )
        )
        return {
            self.OUTPUT: folder,
            self.TILE_COUNT: pyramid.n_tiles,
            self.LEVELS: len(pyramid.levels),
            self.BYTES: pyramid.n_bytes,
        }
