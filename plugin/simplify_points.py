"""Processing algorithm demsimplifier:simplifypoints, "Simplify points to TIN"."""

import math

import numpy as np
from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingOutputString,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterNumber,
    QgsRectangle,
    QgsWkbTypes,
)

from ..core.constraints.vector_files import field_z
from ..core.errors import InputError
from ..core.partition.flat_terrain import FLAT_TERRAIN_LIMIT, polygon_triangles
from ..core.partition.greedy_cover import GREEDY_COVER_LIMIT
from ..core.points.point_tin import EXACT_LIMIT, METHODS, simplify_points
from .compat import FIELD_PARAMETER_NUMERIC, NUMBER_DOUBLE, SOURCE_POINT, SOURCE_POLYGON
from .constraint_layers import LayerReader, common_z
from .features import point_vertex_rows, triangle_rows
from .help import short_help
from .point_layers import PointAlgorithm, elevations
from .postprocessing import set_up_on_completion, tolerance_label
from .styles import TIN_STYLE, VERTEX_STYLE


class SimplifyPointsAlgorithm(PointAlgorithm):
    Z_FIELD = "Z_FIELD"
    TOLERANCE = "TOLERANCE"
    METHOD = "METHOD"
    FLAT_AREAS = "FLAT_AREAS"
    FLAT_Z_FIELD = "FLAT_Z_FIELD"
    OUTPUT = "OUTPUT"
    OUTPUT_VERTICES = "OUTPUT_VERTICES"
    VERTEX_COUNT = "VERTEX_COUNT"
    PIECE_COUNT = "PIECE_COUNT"
    TRIANGLE_COUNT = "TRIANGLE_COUNT"
    MAX_ERROR = "MAX_ERROR"
    METHOD_USED = "METHOD_USED"

    def name(self):
        return "simplifypoints"

    def displayName(self):
        return self.tr("Simplify points to TIN")

    def tags(self):
        return self.tr("tin,points,scattered,lidar,partition,agarwal,suri,simplify,tolerance").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Approximates scattered elevation points by a TIN whose surface is within a vertical tolerance ε of "
                "every point: |TIN(x, y) − z| ≤ ε. An independent check measures this at every input point at the end "
                "of every run and stops with an error instead of writing a wrong result.\n\n"
                "Guarantee: ε, for every method; the exact partition (Agarwal & Suri, Theorem 6.3) also has "
                "O(K_o log K_o) pieces, K_o the size of an optimal terrain, for up to {exact} distinct points. The "
                "other methods guarantee ε only, and take larger point sets. Any point layout works, DEM samples on a "
                "grid included; points at the same x, y are merged, and their elevations must be within 2ε of each "
                "other.\n\n"
                "With flat areas the TIN is also within ε everywhere over them (Theorem 7.4, up to {flat} "
                "corners and points)."
            ).format(exact=EXACT_LIMIT, flat=FLAT_TERRAIN_LIMIT),
        )

    def initAlgorithm(self, config=None):
        self.add(
            QgsProcessingParameterFeatureSource(self.INPUT, self.tr("Input points"), [SOURCE_POINT]),
            self.tr("a point layer; the parts of multipoint features count as points."),
        )
        self.add(
            QgsProcessingParameterField(
                self.Z_FIELD,
                self.tr("Elevation field (empty: the geometries' Z)"),
                None,
                self.INPUT,
                FIELD_PARAMETER_NUMERIC,
                optional=True,
            ),
            self.tr("the numeric field holding the elevations; left empty, the geometries' Z."),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.TOLERANCE, self.tr("Tolerance ε (z units)"), NUMBER_DOUBLE, 1.0, minValue=0.0
            ),
            self.tr("the largest vertical error you accept, in z units; greater than 0."),
        )
        self.add_choice(
            self.METHOD,
            self.tr("Method"),
            METHODS,
            self.tr(
                "Automatic takes the exact partition up to its limit, above it the partition at DEM scale for "
                "points on a grid and refinement for others; Exact partition is the optimal compliant partition "
                "into trapezoids that each fit a plane within ε (at most {exact} points); Greedy cover covers the "
                "points greedily by such trapezoids (at most {greedy}); Refinement is greedy insertion on a "
                "Delaunay triangulation (any number); Partition at DEM scale outlines the planar patches of points "
                'on a regular grid as "Simplify DEM to TIN" does (any number).'
            ).format(exact=EXACT_LIMIT, greedy=GREEDY_COVER_LIMIT),
        )
        self.add(
            QgsProcessingParameterFeatureSource(
                self.FLAT_AREAS, self.tr("Flat areas"), [SOURCE_POLYGON], optional=True
            ),
            self.tr(
                "optional polygons (holes allowed) over which the TIN must stay within ε of each polygon's "
                "elevation everywhere, not only at points: lakes, reservoirs, building pads. They must not overlap, "
                "and each must reach into the points' extent; reprojected to the points' CRS. Taken by the exact "
                "partition only (Automatic chooses it), for up to {} polygon corners and points together."
            ).format(FLAT_TERRAIN_LIMIT),
        )
        self.add(
            QgsProcessingParameterField(
                self.FLAT_Z_FIELD,
                self.tr("Flat area elevation field (empty: the polygons' Z)"),
                None,
                self.FLAT_AREAS,
                FIELD_PARAMETER_NUMERIC,
                optional=True,
            ),
            self.tr(
                "the numeric field of the flat areas holding each polygon's elevation; left empty, each polygon's "
                "Z, which must be the same at all its vertices."
            ),
        )
        self.add_layer_output(
            self.OUTPUT,
            self.tr("TIN"),
            SOURCE_POLYGON,
            self.tr(
                'one PolygonZ feature per triangle with the fields of "Simplify DEM to TIN": tri_id, v1, v2, v3, '
                "max_error and n_samples over the input points in it, slope_deg, aspect_deg, over_void (always 0: "
                "point sets have no nodata) and, for the partition at DEM scale, patch_id."
            ),
        )
        self.add_layer_output(
            self.OUTPUT_VERTICES,
            self.tr("TIN vertices"),
            SOURCE_POINT,
            self.tr(
                "a PointZ layer of the vertices with vertex_id, z and point_fid, the input feature at the vertex "
                "(NULL for a vertex at no input point: a partition piece's corner, or a node of the grid without "
                "a point)."
            ),
            optional=True,
        )
        self.add_output(
            QgsProcessingOutputNumber(self.VERTEX_COUNT, self.tr("Number of vertices")),
            self.tr("the number of the TIN's vertices."),
        )
        self.add_output(
            QgsProcessingOutputNumber(
                self.PIECE_COUNT,
                self.tr("Number of partition pieces holding a point (planar patches; 0 for refinement)"),
            ),
            self.tr(
                "the partition's pieces that hold a point, the planar patches for the partition at DEM scale, "
                "0 for refinement."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.TRIANGLE_COUNT, self.tr("Number of triangles")),
            self.tr("the number of the TIN's triangles."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.MAX_ERROR, self.tr("Maximum vertical error")),
            self.tr(
                "the largest |TIN − z| at an input point and over the flat areas, as the independent checks "
                "measured it."
            ),
        )
        self.add_output(
            QgsProcessingOutputString(self.METHOD_USED, self.tr("Method used")),
            self.tr("the method that ran (exact, greedy_cover, refinement or partition), the one Automatic chose."),
        )

    def checkParameterValues(self, parameters, context):
        tolerance = self.parameterAsDouble(parameters, self.TOLERANCE, context)
        if not (math.isfinite(tolerance) and tolerance > 0):
            return False, self.tr(
                "The tolerance ε must be a finite number greater than 0, got {}: set TOLERANCE to the "
                "largest vertical error you accept, in z units."
            ).format(parameters.get(self.TOLERANCE))  # as given: "ten" reads as 0
        return super().checkParameterValues(parameters, context)

    def processAlgorithm(self, parameters, context, feedback):
        source = self.point_source(parameters, self.INPUT, context)
        z_field = self.parameterAsString(parameters, self.Z_FIELD, context)
        tolerance = self.parameterAsDouble(parameters, self.TOLERANCE, context)
        method = self.parameter_choice(parameters, self.METHOD, METHODS, context)
        value_of = (lambda feature: feature[z_field]) if z_field else None
        x, y, fids, values = self.read_points(source, feedback, value_of)
        z = elevations(self, source, z_field, values, fids)
        flat_triangles, flat_heights = self.flat_areas(parameters, context, feedback, source.sourceCrs(), x, y)

        feedback.setProgressText(self.tr("Simplifying the points…"))
        with self.core_errors():
            tin = simplify_points(
                x,
                y,
                z,
                tolerance,
                method,
                geographic=source.sourceCrs().isGeographic(),
                progress=feedback.setProgress,
                is_cancelled=feedback.isCanceled,
                flat_triangles=flat_triangles,
                flat_heights=flat_heights,
            )
        crs = source.sourceCrs()
        results = {
            self.VERTEX_COUNT: len(tin.vertices),
            self.PIECE_COUNT: tin.n_pieces,
            self.TRIANGLE_COUNT: len(tin.triangles),
            self.MAX_ERROR: tin.max_error,
            self.METHOD_USED: tin.method,
        }
        with self.outputs_removed_on_failure():
            results[self.OUTPUT] = self.write_layer(
                parameters, self.OUTPUT, context, triangle_rows(tin), crs, feedback, TIN_STYLE
            )
            set_up_on_completion(
                context,
                results[self.OUTPUT],
                style=TIN_STYLE,
                name=self.tr("TIN ({})").format(tolerance_label(tolerance)),
            )
            vertices_id = self.write_layer(
                parameters, self.OUTPUT_VERTICES, context, point_vertex_rows(tin, fids), crs, feedback, VERTEX_STYLE
            )
            set_up_on_completion(context, vertices_id, style=VERTEX_STYLE, name=self.tr("TIN vertices"))
        if vertices_id is not None:
            results[self.OUTPUT_VERTICES] = vertices_id
        if tin.stats is not None:
            self.log_patches(tin.stats, tin.n_pieces, feedback)
            pieces = self.tr(" with {} planar patches").format(tin.n_pieces)
        else:
            pieces = self.tr(" from {} partition pieces").format(tin.n_pieces) if tin.n_pieces else ""
        feedback.pushInfo(
            self.tr(
                "Method {}: TIN of {} vertices and {} triangles{} for {} points; maximum error {:g} (ε = {:g})."
            ).format(tin.method, len(tin.vertices), len(tin.triangles), pieces, tin.n_points, tin.max_error, tolerance)
        )
        return results

    def flat_areas(self, parameters, context, feedback, crs, x, y):
        """FLAT_AREAS as horizontal triangles ``(t, 3, 2)`` and heights ``(t,)`` in ``crs``; None,
        None without them.

        The layer is read as simplifydem reads its own (:class:`.constraint_layers.LayerReader`);
        each polygon's z is FLAT_Z_FIELD's value, or without a field its vertices' common Z.
        Refused, naming the feature, besides the reader's refusals: no z, a polygon wholly outside
        the points' extent, and two polygons that overlap in more than their boundaries.
        """
        source = self.parameterAsSource(parameters, self.FLAT_AREAS, context)
        if source is None or not len(x):
            return None, None
        z_field = self.parameterAsString(parameters, self.FLAT_Z_FIELD, context)
        if not z_field and not QgsWkbTypes.hasZ(source.wkbType()):
            raise QgsProcessingException(
                self.tr("{} has no Z coordinates: choose the field that holds each flat area's elevation ({}).").format(
                    self.FLAT_AREAS, self.FLAT_Z_FIELD
                )
            )
        extent = QgsRectangle(float(x.min()), float(y.min()), float(x.max()), float(y.max()))
        reader = LayerReader(crs, context.transformContext(), feedback, whose="the points'")
        triangles, heights, kept = [], [], []
        with self.core_errors():
            for fid, geometry, value in reader.geometries(self.FLAT_AREAS, source, z_field):
                polygons = reader.polygons(self.FLAT_AREAS, fid, geometry)
                if not geometry.boundingBox().intersects(extent):
                    raise ValueError(
                        f"feature {fid} of {self.FLAT_AREAS} lies outside the points' extent: move it over the points "
                        "or remove it"
                    )
                for other_fid, other in kept:
                    if geometry.intersects(other) and geometry.intersection(other).area() > 0:
                        raise ValueError(
                            f"features {other_fid} and {fid} of {self.FLAT_AREAS} overlap: flat areas must not overlap "
                            "(merge or cut them)"
                        )
                if z_field:
                    z = field_z(self.FLAT_AREAS, fid, z_field, value)
                else:
                    z = common_z(self.FLAT_AREAS, fid, geometry, self.FLAT_Z_FIELD)
                for rings in polygons:
                    try:
                        parts = polygon_triangles([np.column_stack(ring) for ring in rings])
                    except InputError as error:
                        raise ValueError(f"feature {fid} of {self.FLAT_AREAS}: {error}") from None
                    triangles.append(parts)
                    heights.append(np.full(len(parts), z))
                kept.append((fid, geometry))
        if not triangles:
            return None, None
        feedback.pushInfo(
            self.tr("Flat areas: {} triangles from {} polygon features (Theorem 7.4).").format(
                sum(map(len, triangles)), len(kept)
            )
        )
        return np.concatenate(triangles), np.concatenate(heights)
