"""Processing algorithm demsimplifier:simplifydem, "Simplify DEM to TIN"."""

import math
import time

from qgis.core import (
    QgsProcessingContext,
    QgsProcessingOutputNumber,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFileDestination,
    QgsProcessingException,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
    QgsProcessingUtils,
)

from ..core.compiled import NUMBA_AVAILABLE
from ..core.patches.simplify import simplify_patches
from ..core.realism.choose import Objective
from ..core.realism.tin_choice import RESERVE, realistic_tin, refinement_tolerance
from ..core.tiles import Mesh2dmSink, simplify_raster
from ..core.tiles.estimate import DEFAULT_MAX_HOURS
from ..core.tiles.layout import check_tile_size
from ..core.tin.mesh2dm import write_2dm
from ..core.tin.simplify import simplify_grid
from .checked_algorithm import CheckedAlgorithm
from .compat import NUMBER_DOUBLE, NUMBER_INTEGER, PARAMETER_ADVANCED, SOURCE_POINT, SOURCE_POLYGON
from .features import (
    block_triangle_rows, block_vertex_rows, triangle_fields_with_void, triangle_rows, vertex_fields, vertex_rows,
)
from .postprocessing import set_up_on_completion
from .realism_algorithm import report_choice, require_cone_solver
from .tiled_run import LayerStream, raster_source, tiling_reason

# The enum options of METHOD and NODATA_MODE, in their order.
METHODS = ("optimized", "greedy", "partition", "auto", "smallest")
NODATA_MODES = ("outline", "holes", "fill")
# REALISM's options: the objective chosen inside the reserve's slack (None keeps the fitted elevations).
REALISMS = (None, Objective.EXTREMA, Objective.PATCHES, Objective.AREA, Objective.STEEPNESS)

# The TIN opens graduated by slope, half transparent over the DEM; resources/styles also has
# tin_max_error.qml, graduated by each triangle's share of the largest error.
TIN_STYLE = "tin_slope.qml"


class SimplifyDemAlgorithm(CheckedAlgorithm):
    TOLERANCE = "TOLERANCE"
    MAX_VERTICES = "MAX_VERTICES"
    METHOD = "METHOD"
    NODATA_MODE = "NODATA_MODE"
    OUTLINE_TOLERANCE = "OUTLINE_TOLERANCE"
    REALISM = "REALISM"
    RESERVE = "RESERVE"
    OUTPUT = "OUTPUT"
    OUTPUT_VERTICES = "OUTPUT_VERTICES"
    OUTPUT_MESH = "OUTPUT_MESH"
    VERTEX_COUNT = "VERTEX_COUNT"
    TRIANGLE_COUNT = "TRIANGLE_COUNT"
    MAX_ERROR = "MAX_ERROR"
    REALISM_BEFORE = "REALISM_BEFORE"
    REALISM_AFTER = "REALISM_AFTER"
    MEMORY_LIMIT = "MEMORY_LIMIT"
    TILE_SIZE = "TILE_SIZE"
    WORKERS = "WORKERS"
    MAX_HOURS = "MAX_HOURS"
    DASK_SCHEDULER = "DASK_SCHEDULER"
    TILE_COUNT = "TILE_COUNT"

    def name(self):
        return "simplifydem"

    def displayName(self):
        return self.tr("Simplify DEM to TIN")

    def tags(self):
        return self.tr("tin,triangulation,mesh,terrain,dem,elevation,simplify,error,tolerance").split(",")

    def shortHelpString(self):
        return self.tr(
            "Approximates a DEM band by a triangulated irregular network (TIN) whose surface is "
            "within a vertical tolerance ε of every valid cell centre of the DEM.\n\n"
            "Guarantee: for every valid cell, |TIN(x, y) − z| ≤ ε, where (x, y) is the cell "
            "centre and z its value. An independent check measures this at every valid cell after "
            "the triangulation is built; if it fails, the algorithm stops with an error instead of "
            "writing a wrong result. The guarantee does not hold when a vertex budget stops the "
            "refinement first (see Maximum vertices).\n\n"
            "Every vertex is at a DEM cell centre; errors are measured at valid cells only.\n\n"
            "DEM: the elevation raster. It must be north-up; warp rotated or sheared rasters first. "
            "The nodata settings of the layer (source and user nodata) are honoured.\n"
            "Elevation band: the band holding elevations.\n"
            "Tolerance ε: the largest vertical error you accept, in the DEM's z units (for example "
            "metres); greater than 0. A smaller ε gives more triangles.\n"
            "Maximum vertices: a size cap; 0 means none. When the cap is reached before ε, the run "
            "succeeds with a warning, MAX_ERROR reports the error achieved, and ε is not "
            "guaranteed.\n"
            "Method: Optimized (the default) chooses each vertex's elevation to fit the cells "
            "around it (a Chebyshev fit, never farther than ε from any valid cell) and flips "
            "edges where that fits the data better than the Delaunay rule, which needs fewer "
            "vertices; Greedy keeps every vertex at its cell's value and the triangulation "
            "Delaunay, as greedy insertion tools such as pydelatin do; Smallest runs Optimized, "
            "fitting large triangles too before it splits them, then removes every vertex whose "
            "hole, re-triangulated, keeps ε (3-44 % fewer vertices, in about twice the time, up to 4 times); "
            "Partition finds the planar patches of the DEM (roofs, terraces, fields, engineered "
            "ground) and outlines each by a few corners on its plane, the rest refined as "
            "Optimized does, in one triangulation without cracks (the partition method of Agarwal & Suri at DEM scale: ε is guaranteed, "
            "not the exact method's size bound); Automatic keeps a patch only where it measured "
            "fewer corners than the vertices Optimized puts on its cells, so it stays at about "
            "Optimized's size on natural terrain. The log says how many patches were found and "
            "kept.\n"
            "Nodata: what triangles may do over nodata cells. Outline (the default): triangles may "
            "cover nodata cells within the outline tolerance of a valid cell, so the TIN follows "
            "the data's outline within that distance and every valid cell, lone cells and "
            "one-cell strips included, is inside a triangle. Holes: no triangle contains a nodata "
            "cell centre; voids stay exact holes, and lone valid cells can only be vertices. "
            "Fill: one TIN over the whole raster extent, voids bridged (what 3D viewers want); "
            "their triangles are flagged by over_void = 1. Separate valid regions give separate "
            "TINs in the same layer unless the outline or fill bridges them.\n"
            "Outline tolerance: for Outline, how many cells (diagonal neighbours count as 1) a "
            "covered nodata cell may be from a valid cell.\n"
            "Realism: optionally, make the TIN more realistic without losing ε: it is refined to "
            "(1 − reserve)·ε, then every vertex's elevation is chosen inside its slack (the room each "
            "vertex has before the TIN leaves ε somewhere) for fewest local extrema, fewest coplanar "
            "patches, smallest surface area or least maximum steepness (the last two need the Python "
            "package clarabel), and the result is checked at every valid cell. See Realistic TIN "
            "elevations for the methods.\n"
            "Reserve: the fraction r of ε kept for Realism (default 0.25): more room to choose, at the "
            "cost of the vertices a refinement to (1 − r)·ε needs.\n"
            "TIN: one PolygonZ feature per triangle, in the DEM's CRS, with its vertex ids (v1, v2, "
            "v3), max_error and n_samples over the cell centres inside it, slope_deg and "
            "aspect_deg (degrees clockwise from north, downslope; NULL for flat triangles), and "
            "over_void (1 for a triangle over nodata cells); with Partition and Automatic, also "
            "patch_id, the planar patch the triangle lies on (NULL for the gaps between patches and "
            "the refined regions).\n"
            "TIN vertices: optional PointZ layer of the vertices with vertex_id, z (the chosen "
            "elevation), sample_z (the DEM value at that cell, NULL on nodata) and the DEM row and "
            "col they come from.\n"
            "Memory limit: MiB the run may use besides QGIS itself; 0 takes three quarters of the "
            "memory available. A raster that does not fit is cut into tiles sized from it, with "
            "shared seams: every seam is simplified once within ε and both tiles keep its vertices, "
            "so the TIN has no cracks or T-junctions and the guarantee holds at every cell; the log "
            "says how the raster was tiled. The smallest tiles are 64 cells a side: the limit must "
            "leave room for them (about 130 MiB per worker).\n"
            "Tile size: cells a tile side (at least 3); 0 sizes tiles from the memory limit. Setting "
            "it tiles the raster even when it would fit.\n"
            "Workers: processes that simplify tiles at once, 0 for every core; 1 runs them in QGIS "
            "itself.\n"
            "Dask scheduler: the address of a Dask scheduler (e.g. tcp://10.0.0.5:8786) to run the "
            "tiles on a cluster instead; its workers must reach the raster's path and import this "
            "plugin's package; needs dask.distributed. Empty: local processes.\n"
            "Time limit: a tiled run expected to take longer (its cells and tiles on the workers, at a "
            "rate measured without numba at a small ε) is refused before it starts; 0 accepts any. The "
            "log says how long the run should take.\n"
            "A tiled run takes the Optimized or Greedy method, no vertex budget and no Realism.\n"
            "A GeoPackage output is written directly, in one transaction; other formats go "
            "through QGIS's writer, with the same content. Outputs are written beside their files and "
            "replace them together only once all are complete: a failure, a cancel or a kill leaves "
            "the previous files as they were, and no output may overwrite the DEM.\n"
            "TIN mesh: optional 2DM mesh file, loaded as a mesh layer when the algorithm "
            "completes.\n\n"
            "The vertex count, triangle count and achieved maximum error are also returned as "
            "VERTEX_COUNT, TRIANGLE_COUNT and MAX_ERROR, and the number of tiles (1 when whole) as "
            "TILE_COUNT, for use in models; with Realism, "
            "REALISM_BEFORE and REALISM_AFTER give its objective for the refined elevations and the "
            "chosen ones (a count, an area in squared map units, metres on a geographic CRS, or a slope "
            "in degrees); they are left out of the results when Realism is None or was skipped.\n\n"
            "Speed: with the Python package numba installed in QGIS's Python, the refinement and the "
            "check run as compiled loops, 2-3 times faster on large DEMs, with the same result; "
            "without it the log says how to install it."
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.addParameter(
            QgsProcessingParameterNumber(
                self.TOLERANCE, self.tr("Tolerance ε (z units)"), NUMBER_DOUBLE, 1.0, minValue=0.0
            )
        )
        self.addParameter(
            QgsProcessingParameterNumber(
                self.MAX_VERTICES, self.tr("Maximum vertices (0 = no limit)"), NUMBER_INTEGER, 0, minValue=0
            )
        )
        self.addParameter(
            QgsProcessingParameterEnum(
                self.METHOD, self.tr("Method"),
                [self.tr("Optimized (fewer vertices)"), self.tr("Greedy"), self.tr("Partition (planar patches)"),
                 self.tr("Automatic (patches where they pay)"), self.tr("Smallest (Optimized, then decimation; slower)")],
                defaultValue=0,
            )
        )
        self.addParameter(
            QgsProcessingParameterEnum(
                self.NODATA_MODE, self.tr("Nodata"),
                [self.tr("Outline (follow within the outline tolerance)"), self.tr("Holes (exact)"),
                 self.tr("Fill (bridge voids)")],
                defaultValue=0,
            )
        )
        self.addParameter(
            QgsProcessingParameterNumber(
                self.OUTLINE_TOLERANCE, self.tr("Outline tolerance (cells)"), NUMBER_INTEGER, 1, minValue=0
            )
        )
        self.addParameter(
            QgsProcessingParameterEnum(
                self.REALISM, self.tr("Realism"),
                [self.tr("None"), self.tr("Fewest local extrema"), self.tr("Fewest coplanar patches"),
                 self.tr("Smallest surface area"), self.tr("Least maximum steepness")],
                defaultValue=0,
            )
        )
        self.addParameter(
            QgsProcessingParameterNumber(
                self.RESERVE, self.tr("Reserve (fraction of ε kept for Realism)"), NUMBER_DOUBLE, RESERVE,
                minValue=0.0, maxValue=0.99,
            )
        )
        # The tiled run's settings: advanced, as their defaults suit every raster.
        for parameter in (
            QgsProcessingParameterNumber(
                self.MEMORY_LIMIT, self.tr("Memory limit (MiB, 0 = from the available memory)"), NUMBER_INTEGER, 0,
                minValue=0,
            ),
            QgsProcessingParameterNumber(
                self.TILE_SIZE, self.tr("Tile size (cells, 0 = from the memory limit)"), NUMBER_INTEGER, 0, minValue=0
            ),
            QgsProcessingParameterNumber(self.WORKERS, self.tr("Workers (0 = every core)"), NUMBER_INTEGER, 0, minValue=0),
            QgsProcessingParameterNumber(
                self.MAX_HOURS, self.tr("Time limit of a tiled run (expected hours, 0 = none)"), NUMBER_DOUBLE,
                DEFAULT_MAX_HOURS, minValue=0.0,
            ),
            QgsProcessingParameterString(
                self.DASK_SCHEDULER, self.tr("Dask scheduler (address; empty = local processes)"), "", optional=True
            ),
        ):
            parameter.setFlags(parameter.flags() | PARAMETER_ADVANCED)
            self.addParameter(parameter)
        self.add_layer_output(self.OUTPUT, self.tr("TIN"), SOURCE_POLYGON)
        self.add_layer_output(self.OUTPUT_VERTICES, self.tr("TIN vertices"), SOURCE_POINT, optional=True)
        self.addParameter(
            QgsProcessingParameterFileDestination(
                self.OUTPUT_MESH, self.tr("TIN mesh"), self.tr("2DM mesh (*.2dm)"),
                optional=True, createByDefault=False,
            )
        )
        self.addOutput(QgsProcessingOutputNumber(self.VERTEX_COUNT, self.tr("Number of vertices")))
        self.addOutput(QgsProcessingOutputNumber(self.TRIANGLE_COUNT, self.tr("Number of triangles")))
        self.addOutput(QgsProcessingOutputNumber(self.MAX_ERROR, self.tr("Maximum vertical error")))
        self.addOutput(QgsProcessingOutputNumber(self.REALISM_BEFORE, self.tr("Realism objective before")))
        self.addOutput(QgsProcessingOutputNumber(self.REALISM_AFTER, self.tr("Realism objective after")))
        self.addOutput(QgsProcessingOutputNumber(self.TILE_COUNT, self.tr("Number of tiles")))

    def checkParameterValues(self, parameters, context):
        tolerance = self.parameterAsDouble(parameters, self.TOLERANCE, context)
        if not (math.isfinite(tolerance) and tolerance > 0):
            return False, self.tr(
                "The tolerance ε must be a finite number greater than 0, got {}: set TOLERANCE to the "
                "largest vertical error you accept, in the DEM's z units."
            ).format(parameters.get(self.TOLERANCE))  # as given: "ten" reads as 0
        try:
            check_tile_size(self.parameterAsInt(parameters, self.TILE_SIZE, context))
        except ValueError as error:
            return False, self.tr("{}: set TILE_SIZE to 0 or at least 3.").format(str(error).capitalize())
        return super().checkParameterValues(parameters, context)

    def processAlgorithm(self, parameters, context, feedback):
        started = time.perf_counter()
        if not NUMBA_AVAILABLE:
            self.say_missing_package("numba", feedback)
        layer = self.parameterAsRasterLayer(parameters, self.INPUT, context)
        if layer is None:
            raise QgsProcessingException(self.invalidRasterError(parameters, self.INPUT))
        reason = tiling_reason(
            layer, self.parameterAsInt(parameters, self.MEMORY_LIMIT, context),
            self.parameterAsInt(parameters, self.TILE_SIZE, context),
            self.parameterAsString(parameters, self.DASK_SCHEDULER, context).strip(),
        )
        if reason is not None:
            return self.process_tiled(parameters, context, feedback, layer, reason, started)
        layer, grid = self.dem_layer_and_grid(parameters, context)
        tolerance = self.parameterAsDouble(parameters, self.TOLERANCE, context)
        max_vertices = self.parameterAsInt(parameters, self.MAX_VERTICES, context)
        method = METHODS[self.parameterAsEnum(parameters, self.METHOD, context)]
        nodata_mode = NODATA_MODES[self.parameterAsEnum(parameters, self.NODATA_MODE, context)]
        outline_tolerance = self.parameterAsInt(parameters, self.OUTLINE_TOLERANCE, context)
        mesh_path = self.parameterAsFileOutput(parameters, self.OUTPUT_MESH, context)
        realism = REALISMS[self.parameterAsEnum(parameters, self.REALISM, context)]
        if realism is not None:
            require_cone_solver(self, realism)
        with self.core_errors():
            refined = tolerance if realism is None else refinement_tolerance(
                tolerance, self.parameterAsDouble(parameters, self.RESERVE, context))

        feedback.setProgressText(self.tr("Simplifying the DEM…"))
        with self.core_errors():
            if method in ("partition", "auto"):
                tin = simplify_patches(
                    grid, refined, max_vertices, geographic=layer.crs().isGeographic(),
                    progress=feedback.setProgress, is_cancelled=feedback.isCanceled,
                    nodata_mode=nodata_mode, outline_tolerance=outline_tolerance, measured=method == "auto",
                )
                self.log_patches(tin.stats, tin.n_patches, feedback)
            else:
                tin = simplify_grid(
                    grid, refined, max_vertices, geographic=layer.crs().isGeographic(),
                    progress=feedback.setProgress, is_cancelled=feedback.isCanceled,
                    method=method, nodata_mode=nodata_mode, outline_tolerance=outline_tolerance,
                )
        tin, realism_results = self.choose_realism(grid, tin, tolerance, realism, layer.crs().isGeographic(), feedback)
        if not tin.within_tolerance:
            feedback.pushWarning(
                self.tr(
                    "The vertex budget of {} was reached before the tolerance: ε = {:g} was NOT "
                    "reached, the achieved maximum error is {:g}. Raise MAX_VERTICES, or set it to 0, "
                    "to guarantee ε."
                ).format(max_vertices, tolerance, tin.max_error)
            )

        crs = layer.crs()
        results = {
            self.VERTEX_COUNT: len(tin.vertices),
            self.TRIANGLE_COUNT: len(tin.triangles),
            self.MAX_ERROR: tin.max_error,
            self.TILE_COUNT: 1,
            **realism_results,
        }
        with self.outputs_removed_on_failure():
            results[self.OUTPUT] = self.write_layer(parameters, self.OUTPUT, context, triangle_rows(tin), crs, feedback)
            set_up_on_completion(context, results[self.OUTPUT], style=TIN_STYLE)
            vertices_id = self.write_layer(
                parameters, self.OUTPUT_VERTICES, context, vertex_rows(tin), crs, feedback
            )
            if mesh_path:
                with self.core_errors():
                    write_2dm(mesh_path, tin.vertices, tin.triangles, outputs=self.outputs)
        if vertices_id is not None:
            results[self.OUTPUT_VERTICES] = vertices_id
        if mesh_path:
            project = self.destination_project(parameters, self.OUTPUT_MESH, context)
            if project is not None:
                self.load_mesh_on_completion(mesh_path, crs, project, context)
            results[self.OUTPUT_MESH] = mesh_path

        seconds = time.perf_counter() - started
        feedback.pushInfo(
            self.tr("TIN of {} vertices and {} triangles from {} samples; maximum error {:g} (ε = {:g}); {:.2f} s.")
            .format(len(tin.vertices), len(tin.triangles), tin.n_samples, tin.max_error, tolerance, seconds)
        )
        return results

    def process_tiled(self, parameters, context, feedback, layer, reason, started):
        """The run of a raster that is tiled (see :mod:`.tiled_run`): checked, then streamed."""
        method = METHODS[self.parameterAsEnum(parameters, self.METHOD, context)]
        if method not in ("optimized", "greedy"):
            raise QgsProcessingException(self.tr(
                "The raster is tiled ({}), and the {} method needs it whole: choose Optimized or Greedy, or give "
                "a memory limit it fits in.").format(reason, method))
        if self.parameterAsInt(parameters, self.MAX_VERTICES, context):
            raise QgsProcessingException(self.tr(
                "The raster is tiled ({}), and a vertex budget needs it whole: set Maximum vertices to 0.").format(reason))
        if REALISMS[self.parameterAsEnum(parameters, self.REALISM, context)] is not None:
            raise QgsProcessingException(self.tr(
                "The raster is tiled ({}), and Realism needs the whole TIN: set Realism to None.").format(reason))
        tolerance = self.parameterAsDouble(parameters, self.TOLERANCE, context)
        mesh_path = self.parameterAsFileOutput(parameters, self.OUTPUT_MESH, context)
        crs = layer.crs()
        with self.core_errors():
            source = raster_source(layer, self.parameterAsInt(parameters, self.BAND, context))
        feedback.pushInfo(self.tr("Tiled run: {}.").format(reason))
        feedback.setProgressText(self.tr("Simplifying the DEM tile by tile…"))
        with self.outputs_removed_on_failure():
            streams = [
                LayerStream(self, parameters, self.OUTPUT, context, crs, block_triangle_rows, triangle_fields_with_void(),
                            "PolygonZ"),
                LayerStream(self, parameters, self.OUTPUT_VERTICES, context, crs, block_vertex_rows, vertex_fields(),
                            "PointZ"),
            ]
            if mesh_path:
                streams.append(Mesh2dmSink(mesh_path, self.outputs))
            with self.core_errors():
                run = simplify_raster(
                    None, tolerance, source=source, sinks=streams,
                    memory_limit=self.parameterAsInt(parameters, self.MEMORY_LIMIT, context),
                    tile_size=self.parameterAsInt(parameters, self.TILE_SIZE, context),
                    workers=self.parameterAsInt(parameters, self.WORKERS, context),
                    max_hours=self.parameterAsDouble(parameters, self.MAX_HOURS, context),
                    client=self.parameterAsString(parameters, self.DASK_SCHEDULER, context).strip() or None,
                    method=method, nodata_mode=NODATA_MODES[self.parameterAsEnum(parameters, self.NODATA_MODE, context)],
                    outline_tolerance=self.parameterAsInt(parameters, self.OUTLINE_TOLERANCE, context),
                    geographic=crs.isGeographic(), progress=feedback.setProgress, is_cancelled=feedback.isCanceled,
                    log=lambda line: feedback.pushInfo(self.tr("Tiled run: {}.").format(line)),
                )
        results = {
            self.VERTEX_COUNT: run.n_vertices, self.TRIANGLE_COUNT: run.n_triangles, self.MAX_ERROR: run.max_error,
            self.TILE_COUNT: run.tile_count, self.OUTPUT: streams[0].destination_id,
        }
        set_up_on_completion(context, results[self.OUTPUT], style=TIN_STYLE)
        if streams[1].destination_id is not None:
            results[self.OUTPUT_VERTICES] = streams[1].destination_id
        if mesh_path:
            project = self.destination_project(parameters, self.OUTPUT_MESH, context)
            if project is not None:
                self.load_mesh_on_completion(mesh_path, crs, project, context)
            results[self.OUTPUT_MESH] = mesh_path
        feedback.pushInfo(
            self.tr("TIN of {} vertices and {} triangles from {} samples in {} tiles ({} seam vertices); maximum "
                    "error {:g} (ε = {:g}); {:.2f} s.")
            .format(run.n_vertices, run.n_triangles, run.n_samples, run.tile_count, run.n_seam_vertices,
                    run.max_error, tolerance, time.perf_counter() - started)
        )
        return results

    def choose_realism(self, grid, tin, tolerance, objective, geographic, feedback):
        """The TIN with its elevations chosen for ``objective`` inside its slack for ε, and the
        REALISM_* results (none, and the TIN as it is, without an objective or when the vertex budget
        left the TIN without slack: the results leave them out rather than report NaN)."""
        unchosen = {}
        if objective is None:
            return tin, unchosen
        if tin.max_error > tolerance:
            feedback.pushWarning(
                self.tr("Realism skipped: the vertex budget left the TIN {:g} from the DEM, beyond ε = {:g}, so it "
                        "has no slack to choose in.").format(tin.max_error, tolerance)
            )
            return tin, unchosen
        feedback.setProgressText(self.tr("Choosing realistic elevations: {}…").format(objective.label))
        with self.core_errors():
            tin, choice = realistic_tin(grid, tin, tolerance, objective, geographic=geographic,
                                        is_cancelled=feedback.isCanceled)
        report_choice(self, feedback, choice)
        return tin, {self.REALISM_BEFORE: choice.before, self.REALISM_AFTER: choice.after}

    def load_mesh_on_completion(self, path, crs, project, context):
        """Have QGIS load the 2DM file at ``path`` into ``project`` as a mesh layer in ``crs`` when
        the run ends.

        A 2DM file stores no CRS, so the layer is given the DEM's once loaded.
        """
        details = QgsProcessingContext.LayerDetails(
            self.tr("TIN mesh"), project, self.OUTPUT_MESH, QgsProcessingUtils.LayerHint.Mesh
        )
        context.addLayerToLoadOnCompletion(path, details)
        set_up_on_completion(context, path, crs=crs)
