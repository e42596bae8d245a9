"""Processing algorithm demsimplifier:simplifydem, "Simplify DEM to TIN"."""

import time

from qgis.core import (
    QgsProcessingContext,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
    QgsProcessingUtils,
)

from ..core.compiled import NUMBA_AVAILABLE
from ..core.dem_options import (
    BREAKLINE_TYPE,
    DEFAULT_MAX_HOURS,
    DEFAULT_METHOD,
    METHOD,
    NODATA_MODE,
    REALISM,
    RESERVE,
    SimplifyOptions,
    check_tile_size,
    check_tolerance,
)
from ..core.dem_tin import finish_run, simplify_dem
from ..core.errors import InputError
from ..core.realism.elevation_choice import Objective
from ..core.tiles import Mesh2dmSink
from ..core.tin.mesh2dm import write_2dm
from .checked_algorithm import CheckedAlgorithm
from .compat import FIELD_PARAMETER_NUMERIC, NUMBER_DOUBLE, NUMBER_INTEGER, SOURCE_LINE, SOURCE_POINT, SOURCE_POLYGON
from .constraint_layers import ConstraintReader
from .features import (
    block_triangle_rows,
    block_vertex_rows,
    constrained_triangle_fields,
    triangle_fields_with_void,
    triangle_rows,
    vertex_fields,
    vertex_rows,
)
from .help import short_help
from .postprocessing import set_up_on_completion, tolerance_label
from .raster import layer_geotransform
from .realism_shared import report_choice, require_cone_solver
from .styles import CONSTRAINED_TIN_STYLE, MESH_STYLE, TIN_STYLE, VERTEX_STYLE, elevation_range, write_style_beside
from .tiled_run import LayerDem, LayerStream


class SimplifyDemAlgorithm(CheckedAlgorithm):
    TOLERANCE = "TOLERANCE"
    MAX_VERTICES = "MAX_VERTICES"
    METHOD = "METHOD"
    NODATA_MODE = "NODATA_MODE"
    OUTLINE_TOLERANCE = "OUTLINE_TOLERANCE"
    REALISM = "REALISM"
    RESERVE = "RESERVE"
    BREAKLINES = "BREAKLINES"
    BREAKLINE_TYPE = "BREAKLINE_TYPE"
    FLAT_AREAS = "FLAT_AREAS"
    FLAT_Z_FIELD = "FLAT_Z_FIELD"
    BOUNDARY = "BOUNDARY"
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
        return short_help(
            self,
            self.tr(
                "Approximates a DEM band by a triangulated irregular network (TIN) whose surface is within a vertical "
                "tolerance ε of every valid cell centre.\n\n"
                "Guarantee: for every valid cell, |TIN(x, y) − z| ≤ ε, where (x, y) is the cell centre and z its "
                "value. An independent check measures this at every valid cell once the TIN is built; if it fails, the "
                "run stops with an error instead of writing a wrong result. A vertex budget reached first (Maximum "
                "vertices) lifts the guarantee, with a warning. Every vertex stands at a cell centre; nodata cells are "
                "never measured, and Nodata says what triangles may do over them.\n\n"
                "A raster too large for memory is simplified in tiles with shared seams: one TIN without cracks, with "
                "the same guarantee. With the Python package numba installed in QGIS's Python the run is 2-3 times "
                "faster, with the same TIN."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add_dem_parameters()
        self.add(
            QgsProcessingParameterNumber(
                self.TOLERANCE, self.tr("Tolerance ε (z units)"), NUMBER_DOUBLE, 1.0, minValue=0.0
            ),
            self.tr(
                "the largest vertical error you accept, in the DEM's z units (metres, say); greater than 0, and a "
                "smaller ε gives more triangles."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.MAX_VERTICES, self.tr("Maximum vertices (0 = no limit)"), NUMBER_INTEGER, 0, minValue=0
            ),
            self.tr(
                "a cap on the TIN's size, 0 for none; when it is reached before ε the run succeeds with a "
                "warning, MAX_ERROR reports the error achieved and ε is not guaranteed."
            ),
        )
        self.add_choice(
            self.METHOD,
            self.tr("Method"),
            METHOD,
            self.tr(
                "Smallest (the default) runs Optimized, then removes every vertex it can: about a fifth fewer "
                "vertices than Optimized (half on urban DSMs), in 1.0-2.0 times its time (median 1.3); "
                "Optimized fits each vertex's elevation to the cells around it and flips edges where that fits "
                "better, for fewer vertices than Greedy; Greedy keeps every vertex at its cell's value in a "
                "Delaunay triangulation, as pydelatin does; Partition outlines the DEM's planar patches (roofs, "
                "terraces) by a few corners and refines the rest; Automatic keeps a patch only where it "
                "measured fewer corners than Optimized's vertices on its cells."
            ),
            default=DEFAULT_METHOD,
        )
        self.add_choice(
            self.NODATA_MODE,
            self.tr("Nodata"),
            NODATA_MODE,
            self.tr(
                "what triangles may do over nodata cells: Outline lets them cover nodata cells within the "
                "outline tolerance of a valid cell, so that every valid cell is inside a triangle; Holes keeps "
                "voids exact holes (a lone valid cell is then only a vertex); Fill bridges the voids, for one TIN "
                "over the whole extent whose triangles over nodata have over_void = 1."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.OUTLINE_TOLERANCE, self.tr("Outline tolerance (cells)"), NUMBER_INTEGER, 1, minValue=0
            ),
            self.tr(
                "for Outline, how many cells (diagonal neighbours count as 1) a covered nodata cell may be from a "
                "valid cell; 0 is the same as Holes."
            ),
        )
        self.add_choice(
            self.REALISM,
            self.tr("Realism"),
            REALISM,
            self.tr(
                "None keeps the fitted elevations; the others choose every vertex's elevation inside its slack "
                "for ε (the room it has before the TIN leaves ε somewhere) for fewest local extrema, fewest "
                "coplanar patches, smallest surface area or least maximum steepness (the last two need the Python "
                "package clarabel), and check the result at every valid cell again."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.RESERVE,
                self.tr("Reserve (fraction of ε kept for Realism)"),
                NUMBER_DOUBLE,
                RESERVE,
                minValue=0.0,
                maxValue=0.99,
            ),
            self.tr(
                "the fraction r of ε kept for Realism: the TIN is refined to (1 − r)·ε, so that every vertex may "
                "move by at least r·ε, at the cost of the vertices the finer refinement needs."
            ),
        )
        self.add_constraint_parameters()
        # The tiled run's settings: advanced, as their defaults suit every raster.
        self.add(
            QgsProcessingParameterNumber(
                self.MEMORY_LIMIT,
                self.tr("Memory limit (MiB, 0 = from the available memory)"),
                NUMBER_INTEGER,
                0,
                minValue=0,
            ),
            self.tr(
                "MiB the run may use besides QGIS itself, 0 for three quarters of the memory available; a raster "
                "that does not fit is cut into tiles with shared seams, and the smallest tiles (64 cells a side) "
                "need about 130 MiB a worker."
            ),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterNumber(
                self.TILE_SIZE, self.tr("Tile size (cells, 0 = from the memory limit)"), NUMBER_INTEGER, 0, minValue=0
            ),
            self.tr(
                "cells a tile side, seams included, at least 3; 0 sizes the tiles from the memory limit, and "
                "another value tiles the raster even when it would fit."
            ),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterNumber(
                self.WORKERS, self.tr("Workers (0 = every core)"), NUMBER_INTEGER, 0, minValue=0
            ),
            self.tr("processes that simplify tiles at once, 0 for every core; 1 runs them inside QGIS itself."),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterNumber(
                self.MAX_HOURS,
                self.tr("Time limit (expected hours of a tiled run, 0 = none)"),
                NUMBER_DOUBLE,
                DEFAULT_MAX_HOURS,
                minValue=0.0,
            ),
            self.tr(
                "a tiled run expected to take longer (from its cells and tiles, at a rate measured without numba "
                "at a small ε) is refused before it starts; 0 accepts any, and the log says how long the run "
                "should take."
            ),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterString(
                self.DASK_SCHEDULER, self.tr("Dask scheduler (address; empty = local processes)"), "", optional=True
            ),
            self.tr(
                "the address of a Dask scheduler (e.g. tcp://10.0.0.5:8786) to run the tiles on instead of local "
                "processes; it needs dask.distributed here, and the scheduler and every worker need the library "
                "installed, of this plugin's version (pip install dem-simplifier[dask], from the wheel make wheel "
                "builds), and must reach the raster's path (a shared folder or /vsicurl/)."
            ),
            advanced=True,
        )
        self.add_layer_output(
            self.OUTPUT,
            self.tr("TIN"),
            SOURCE_POLYGON,
            self.tr(
                "one PolygonZ feature per triangle, in the DEM's CRS, with tri_id, its vertex ids v1, v2, v3 "
                "(counter-clockwise), max_error and n_samples over the valid cell centres in it, slope_deg, "
                "aspect_deg (degrees clockwise from north, downslope; NULL when flat), over_void (1 over nodata), "
                "with Partition and Automatic, patch_id (its planar patch, NULL outside patches) and, with "
                "breaklines, flat areas or a boundary, constraint (which of its edges lie on them: 1 for v1-v2, "
                "2 for v2-v3, 4 for v3-v1, added up)."
            ),
        )
        self.add_layer_output(
            self.OUTPUT_VERTICES,
            self.tr("TIN vertices"),
            SOURCE_POINT,
            self.tr(
                "a PointZ layer of the vertices with vertex_id, z (the chosen elevation), sample_z (the DEM's "
                "value at that cell, NULL on nodata) and the DEM row and col they stand on."
            ),
            optional=True,
        )
        self.add(
            QgsProcessingParameterFileDestination(
                self.OUTPUT_MESH,
                self.tr("TIN mesh"),
                self.tr("2DM mesh (*.2dm)"),
                optional=True,
                createByDefault=False,
            ),
            self.tr("the TIN as a 2DM mesh file, loaded as a mesh layer in the DEM's CRS when the run completes."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.VERTEX_COUNT, self.tr("Number of vertices")),
            self.tr("the number of the TIN's vertices."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.TRIANGLE_COUNT, self.tr("Number of triangles")),
            self.tr("the number of the TIN's triangles."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.MAX_ERROR, self.tr("Maximum vertical error")),
            self.tr(
                "the largest |TIN − DEM| at a valid cell centre, as the independent check measured it: "
                "at most ε unless a vertex budget stopped the refinement."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.REALISM_BEFORE, self.tr("Realism objective before")),
            self.tr(
                "Realism's objective for the refined elevations (a count, an area in squared map units, square "
                "metres on a geographic CRS, or a slope in degrees); left out of the results when Realism is None "
                "or was skipped."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.REALISM_AFTER, self.tr("Realism objective after")),
            self.tr(
                "Realism's objective for the chosen elevations; left out of the results when Realism is None or "
                "was skipped."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.TILE_COUNT, self.tr("Number of tiles")),
            self.tr("the number of tiles the raster was simplified in, 1 when whole."),
        )

    def add_constraint_parameters(self):
        """Declare the vector constraints: breaklines and their type, flat areas and their z
        field, and a boundary."""
        self.add(
            QgsProcessingParameterFeatureSource(self.BREAKLINES, self.tr("Breaklines"), [SOURCE_LINE], optional=True),
            self.tr(
                "lines the TIN must follow (road edges, ridges, river banks): each segment becomes TIN edges "
                "that no other edge crosses, its vertices and the lines' crossings become TIN vertices (snapped "
                "to at most 1/16 of a cell), and the layer is reprojected to the DEM's CRS; breaklines, flat "
                "areas and a boundary work in whole and tiled runs (TILE_SIZE, WORKERS, MEMORY_LIMIT, a Dask "
                "cluster), in every nodata mode; with them a tile needs about 3 times the memory."
            ),
        )
        self.add_choice(
            self.BREAKLINE_TYPE,
            self.tr("Breakline type"),
            BREAKLINE_TYPE,
            self.tr(
                "Hard lines give the TIN their elevations, the lines' Z where the layer has Z, else the DEM's "
                "along them, and the TIN stays within ε of every valid cell; Soft lines only force the TIN's "
                "edges, the elevations along them left to the refinement."
            ),
            advanced=True,
            optional=True,
        )
        self.add(
            QgsProcessingParameterFeatureSource(
                self.FLAT_AREAS, self.tr("Flat areas"), [SOURCE_POLYGON], optional=True
            ),
            self.tr(
                "polygons the TIN makes exactly flat (lakes, reservoirs: hydro-flattening), at the elevation "
                "Flat area elevation field gives: horizontal triangles over the whole polygon, its outline a "
                "breakline; the DEM cells inside are not measured for ε."
            ),
        )
        self.add(
            QgsProcessingParameterField(
                self.FLAT_Z_FIELD,
                self.tr("Flat area elevation field (empty: lowest DEM value inside)"),
                None,
                self.FLAT_AREAS,
                FIELD_PARAMETER_NUMERIC,
                optional=True,
            ),
            self.tr(
                "the numeric field of Flat areas holding each area's elevation, in the DEM's z units; left "
                "empty, or NULL for a feature, the lowest valid DEM value inside the polygon, as hydro-flattening "
                "takes it."
            ),
        )
        self.add(
            QgsProcessingParameterFeatureSource(self.BOUNDARY, self.tr("Boundary"), [SOURCE_POLYGON], optional=True),
            self.tr(
                "polygons the TIN is clipped to, as an outer boundary (their holes kept): the TIN covers exactly "
                "their area within the DEM's valid data, its outline on the boundary."
            ),
        )

    def constraints(self, parameters, context, feedback, layer):
        """The run's breaklines, flat areas and boundary as the core's ``Constraints``, in the
        grid of the DEM ``layer`` (empty when none is given)."""
        layers = {}
        for name in (self.BREAKLINES, self.FLAT_AREAS, self.BOUNDARY):
            if parameters.get(name) in (None, ""):
                continue
            source = self.parameterAsSource(parameters, name, context)
            if source is None:
                raise QgsProcessingException(self.invalidSourceError(parameters, name))
            layers[name] = (name, source)
        flat_z_field = self.parameterAsString(parameters, self.FLAT_Z_FIELD, context)
        if flat_z_field and self.FLAT_AREAS not in layers:
            raise QgsProcessingException(
                self.tr(
                    "Flat area elevation field (FLAT_Z_FIELD) is {!r}, but no Flat areas (FLAT_AREAS) layer is given: "
                    "choose the layer of flat areas, or leave the field empty."
                ).format(flat_z_field)
            )
        reader = ConstraintReader(layer.crs(), layer_geotransform(layer), context.transformContext(), feedback)
        with self.core_errors():
            return reader.constraints(
                breaklines=layers.get(self.BREAKLINES),
                hard=self.parameter_choice(parameters, self.BREAKLINE_TYPE, BREAKLINE_TYPE, context) == "hard",
                flat_areas=layers.get(self.FLAT_AREAS),
                flat_z_field=flat_z_field,
                boundary=layers.get(self.BOUNDARY),
            )

    def checkParameterValues(self, parameters, context):
        # Core's checks, worded for the dialog: the value as given ("ten" reads as 0).
        try:
            check_tolerance(self.parameterAsDouble(parameters, self.TOLERANCE, context))
        except InputError:
            return False, self.tr(
                "The tolerance ε must be a finite number greater than 0, got {}: set TOLERANCE to the "
                "largest vertical error you accept, in the DEM's z units."
            ).format(parameters.get(self.TOLERANCE))
        try:
            check_tile_size(self.parameterAsInt(parameters, self.TILE_SIZE, context))
        except InputError as error:
            return False, self.tr("{}: set TILE_SIZE to 0 or at least 3.").format(str(error).capitalize())
        return super().checkParameterValues(parameters, context)

    def simplify_options(self, parameters, context):
        """The run's core options, from its parameters."""
        with self.core_errors():
            return SimplifyOptions(
                tolerance=self.parameterAsDouble(parameters, self.TOLERANCE, context),
                max_vertices=self.parameterAsInt(parameters, self.MAX_VERTICES, context),
                method=self.parameter_choice(parameters, self.METHOD, METHOD, context),
                nodata_mode=self.parameter_choice(parameters, self.NODATA_MODE, NODATA_MODE, context),
                outline_tolerance=self.parameterAsInt(parameters, self.OUTLINE_TOLERANCE, context),
                realism=self.parameter_choice(parameters, self.REALISM, REALISM, context),
                reserve=self.parameterAsDouble(parameters, self.RESERVE, context),
                memory_limit=self.parameterAsInt(parameters, self.MEMORY_LIMIT, context),
                tile_size=self.parameterAsInt(parameters, self.TILE_SIZE, context),
                workers=self.parameterAsInt(parameters, self.WORKERS, context),
                max_hours=self.parameterAsDouble(parameters, self.MAX_HOURS, context),
                scheduler=self.parameterAsString(parameters, self.DASK_SCHEDULER, context),
            )

    def processAlgorithm(self, parameters, context, feedback):
        started = time.perf_counter()
        if not NUMBA_AVAILABLE:
            self.say_missing_package("numba", feedback)
        layer = self.parameterAsRasterLayer(parameters, self.INPUT, context)
        if layer is None:
            raise QgsProcessingException(self.invalidRasterError(parameters, self.INPUT))
        options = self.simplify_options(parameters, context)
        if options.realism is not None:
            require_cone_solver(self, Objective(options.realism))
        constraints = self.constraints(parameters, context, feedback, layer)
        band = self.parameterAsInt(parameters, self.BAND, context)
        mesh_path = self.parameterAsFileOutput(parameters, self.OUTPUT_MESH, context)
        mesh_range = elevation_range(layer, band) if mesh_path else None
        crs = layer.crs()

        feedback.setProgressText(self.tr("Simplifying the DEM…"))
        with self.outputs_removed_on_failure():
            # A tiled run streams its TIN into these, tile by tile; a whole run writes it below.
            streams = [
                LayerStream(
                    self,
                    parameters,
                    self.OUTPUT,
                    context,
                    crs,
                    block_triangle_rows,
                    constrained_triangle_fields() if constraints else triangle_fields_with_void(),
                    "PolygonZ",
                    CONSTRAINED_TIN_STYLE if constraints else TIN_STYLE,
                ),
                LayerStream(
                    self,
                    parameters,
                    self.OUTPUT_VERTICES,
                    context,
                    crs,
                    block_vertex_rows,
                    vertex_fields(),
                    "PointZ",
                    VERTEX_STYLE,
                ),
            ]
            if mesh_path:
                streams.append(Mesh2dmSink(mesh_path, self.outputs))
            with self.core_errors():
                run = simplify_dem(
                    LayerDem(layer, band),
                    options,
                    constraints=constraints,
                    geographic=crs.isGeographic(),
                    sinks=streams,
                    progress=feedback.setProgress,
                    is_cancelled=feedback.isCanceled,
                    log=lambda line: feedback.pushInfo(self.tr("Tiled run: {}.").format(line)),
                )
                if run.tiling_reason is not None and mesh_path:
                    write_style_beside(self.outputs, mesh_path, MESH_STYLE, mesh_range)
        written = (layer, band, crs, mesh_path, mesh_range, started)
        if run.tiling_reason is not None:
            return self.tiled_results(parameters, context, feedback, run, streams, options, *written)
        return self.write_whole(parameters, context, feedback, run, options, *written)

    def write_whole(
        self, parameters, context, feedback, run, options, layer, band, crs, mesh_path, mesh_range, started
    ):
        """Choose the whole run's realistic elevations, write its outputs and return its results."""
        tolerance = options.tolerance
        if run.graph is not None:  # the conforming stage keeps no planar patches
            feedback.pushInfo(
                self.tr("Constraints: {} TIN edges lie on the breaklines, flat area outlines and boundary.").format(
                    len(run.tin.breakline_segments)
                )
            )
        elif options.method in ("partition", "auto"):
            self.log_patches(run.tin.stats, run.tin.n_patches, feedback)
        finished = self.choose_realism(run, options, crs.isGeographic(), feedback)
        tin = finished.tin
        if finished.budget_reached:
            feedback.pushWarning(
                self.tr(
                    "The vertex budget of {} was reached before the tolerance: ε = {:g} was NOT "
                    "reached, the achieved maximum error is {:g}. Raise MAX_VERTICES, or set it to 0, "
                    "to guarantee ε."
                ).format(options.max_vertices, tolerance, tin.max_error)
            )

        results = finished.named_results()
        label = tolerance_label(tolerance, layer, band)
        style = TIN_STYLE if run.graph is None else CONSTRAINED_TIN_STYLE
        with self.outputs_removed_on_failure():
            results[self.OUTPUT] = self.write_layer(
                parameters, self.OUTPUT, context, triangle_rows(tin), crs, feedback, style
            )
            set_up_on_completion(context, results[self.OUTPUT], style=style, name=self.tr("TIN ({})").format(label))
            vertices_id = self.write_layer(
                parameters, self.OUTPUT_VERTICES, context, vertex_rows(tin), crs, feedback, VERTEX_STYLE
            )
            set_up_on_completion(context, vertices_id, style=VERTEX_STYLE, name=self.tr("TIN vertices"))
            if mesh_path:
                with self.core_errors():
                    write_2dm(mesh_path, tin.vertices, tin.triangles, outputs=self.outputs)
                    write_style_beside(self.outputs, mesh_path, MESH_STYLE, mesh_range)
        if vertices_id is not None:
            results[self.OUTPUT_VERTICES] = vertices_id
        self.load_mesh_result(parameters, context, results, mesh_path, crs, mesh_range, label)

        seconds = time.perf_counter() - started
        feedback.pushInfo(
            self.tr(
                "TIN of {} vertices and {} triangles from {} samples; maximum error {:g} (ε = {:g}); {:.2f} s."
            ).format(len(tin.vertices), len(tin.triangles), tin.n_samples, tin.max_error, tolerance, seconds)
        )
        return results

    def tiled_results(
        self, parameters, context, feedback, run, streams, options, layer, band, crs, mesh_path, mesh_range, started
    ):
        """The results of the tiled run ``run``, whose TIN ``streams`` wrote, its layers set up to load."""
        results = {**finish_run(run, options).named_results(), self.OUTPUT: streams[0].destination_id}
        label = tolerance_label(options.tolerance, layer, band)
        style = TIN_STYLE if run.graph is None else CONSTRAINED_TIN_STYLE
        set_up_on_completion(context, results[self.OUTPUT], style=style, name=self.tr("TIN ({})").format(label))
        set_up_on_completion(context, streams[1].destination_id, style=VERTEX_STYLE, name=self.tr("TIN vertices"))
        if streams[1].destination_id is not None:
            results[self.OUTPUT_VERTICES] = streams[1].destination_id
        self.load_mesh_result(parameters, context, results, mesh_path, crs, mesh_range, label)
        feedback.pushInfo(
            self.tr(
                "TIN of {} vertices and {} triangles from {} samples in {} tiles ({} seam vertices); maximum "
                "error {:g} (ε = {:g}); {:.2f} s."
            ).format(
                run.tin.n_vertices,
                run.tin.n_triangles,
                run.tin.n_samples,
                run.tin.tile_count,
                run.tin.n_seam_vertices,
                run.tin.max_error,
                options.tolerance,
                time.perf_counter() - started,
            )
        )
        return results

    def load_mesh_result(self, parameters, context, results, mesh_path, crs, mesh_range, label):
        """Add the 2DM file at ``mesh_path`` (if asked for) to ``results`` and have it loaded as
        the TIN mesh when the run completes."""
        if not mesh_path:
            return
        project = self.destination_project(parameters, self.OUTPUT_MESH, context)
        if project is not None:
            self.load_mesh_on_completion(
                mesh_path,
                crs,
                project,
                context,
                style=MESH_STYLE,
                value_range=mesh_range,
                name=self.tr("TIN mesh ({})").format(label),
                hidden=context.willLoadLayerOnCompletion(results[self.OUTPUT]),
            )
        results[self.OUTPUT_MESH] = mesh_path

    def choose_realism(self, run, options, geographic, feedback):
        """The whole run ``run`` finished (:func:`..core.dem_tin.finish_run`): its elevations chosen
        for REALISM inside their slack for ε, said in the log, or a warning that the vertex budget
        left the TIN without slack (the results then leave REALISM_* out rather than report NaN)."""

        def choosing(objective):
            feedback.setProgressText(self.tr("Choosing realistic elevations: {}…").format(objective.label))

        with self.core_errors():
            finished = finish_run(
                run, options, geographic=geographic, choosing=choosing, is_cancelled=feedback.isCanceled
            )
        if finished.realism_skipped:
            feedback.pushWarning(
                self.tr(
                    "Realism skipped: the vertex budget left the TIN {:g} from the DEM, beyond ε = {:g}, so it "
                    "has no slack to choose in."
                ).format(finished.tin.max_error, options.tolerance)
            )
        if finished.choice is not None:
            report_choice(self, feedback, finished.choice)
        return finished

    def load_mesh_on_completion(self, path, crs, project, context, **setup):
        """Have QGIS load the 2DM file at ``path`` into ``project`` as a mesh layer in ``crs`` when
        the run ends, set up as :func:`.postprocessing.set_up_on_completion` says with ``setup``.

        A 2DM file stores no CRS, so the layer is given the DEM's once loaded.
        """
        details = QgsProcessingContext.LayerDetails(
            self.tr("TIN mesh"), project, self.OUTPUT_MESH, QgsProcessingUtils.LayerHint.Mesh
        )
        context.addLayerToLoadOnCompletion(path, details)
        set_up_on_completion(context, path, crs=crs, **setup)
