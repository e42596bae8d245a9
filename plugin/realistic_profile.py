"""Processing algorithm demsimplifier:realisticprofile, "Realistic elevation profile"."""

import numpy as np
from qgis.core import (
    QgsCoordinateTransform,
    QgsFeature,
    QgsField,
    QgsFields,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterNumber,
)

from ..core.realism.profile import profile_points, profile_summary, shortest_path_profile
from .compat import FIELD_DOUBLE, FIELD_INT, NUMBER_DOUBLE, SOURCE_LINE, WKB_LINESTRING_Z
from .features import line_z_geometry
from .help import short_help
from .postprocessing import set_up_on_completion
from .realism_shared import RealismAlgorithm
from .styles import PROFILE_STYLE

_STATISTICS = (
    ("n_vertices", FIELD_INT),
    ("extrema_before", FIELD_INT),
    ("extrema_after", FIELD_INT),
    ("length_before", FIELD_DOUBLE),
    ("length_after", FIELD_DOUBLE),
    ("max_slope_before", FIELD_DOUBLE),
    ("max_slope_after", FIELD_DOUBLE),
)


class RealisticProfileAlgorithm(RealismAlgorithm):
    LINES = "LINES"
    SPACING = "SPACING"
    OUTPUT = "OUTPUT"
    PROFILE_COUNT = "PROFILE_COUNT"

    def name(self):
        return "realisticprofile"

    def displayName(self):
        return self.tr("Realistic elevation profile")

    def tags(self):
        return self.tr("profile,section,line,elevation,uncertainty,shortest path,extrema,realistic,dem").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Drapes lines over a DEM and chooses, inside each elevation's uncertainty, the most realistic profile: "
                "the shortest path through the corridor of the intervals (Lubiw & Stroud, Computing Realistic Terrains "
                "from Imprecise Elevations, Section 2). By their Theorem 1 and Proposition 1 this one profile is at "
                "once optimal for the fewest local extrema (bumps and dips), the shortest length and the least "
                "steepness (lexicographically: the steepest slope, then the next…).\n\n"
                "Guarantee: every profile vertex lies within ± its uncertainty of the DEM cell under it."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add(
            QgsProcessingParameterFeatureSource(self.LINES, self.tr("Lines"), [SOURCE_LINE]),
            self.tr(
                "the lines to profile, reprojected to the DEM's CRS; each part of a multi-line gives its own profile."
            ),
        )
        self.add_dem_parameters()
        self.add_uncertainty_parameters()
        self.add(
            QgsProcessingParameterNumber(
                self.SPACING, self.tr("Spacing (0 = every cell crossed)"), NUMBER_DOUBLE, 0.0, minValue=0.0
            ),
            self.tr(
                "0 puts a vertex in every cell the line crosses (at the middle of its piece in the cell) and at "
                "both ends; a positive value puts one every so many distance units along the line (metres on a "
                "geographic CRS); vertices over nodata or off the DEM are left out."
            ),
        )
        self.add_layer_output(
            self.OUTPUT,
            self.tr("Realistic profiles"),
            SOURCE_LINE,
            self.tr(
                "LineStringZ features with the chosen elevations and the input's attributes (less a GeoPackage's "
                "fid), plus n_vertices, extrema_before and extrema_after (local extreme plateaus, ends included), "
                "length_before and length_after (3D length) and max_slope_before and max_slope_after (degrees), "
                "before meaning the DEM's own values."
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.PROFILE_COUNT, self.tr("Number of profiles")),
            self.tr("the number of profiles written, one per line part over at least two valid cells."),
        )

    def processAlgorithm(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, self.LINES, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.LINES))
        layer, grid = self.dem_layer_and_grid(parameters, context)
        intervals = self.grid_intervals(parameters, context, grid)
        spacing = self.parameterAsDouble(parameters, self.SPACING, context)
        crs = layer.crs()
        transform = QgsCoordinateTransform(source.sourceCrs(), crs, context.transformContext())
        # The input's attributes, less a GeoPackage "fid", which the parts of one line would repeat.
        kept = [i for i, field in enumerate(source.fields()) if field.name().lower() != "fid"]
        fields = QgsFields()
        for i in kept:
            fields.append(source.fields().at(i))
        for name, kind in _STATISTICS:
            fields.append(QgsField(name, kind))

        profiles, skipped = [], 0
        total = max(source.featureCount(), 1)
        for index, feature in enumerate(source.getFeatures()):
            if feedback.isCanceled():
                raise QgsProcessingException(self.tr("Cancelled: no output was written."))
            geometry = feature.geometry()
            if geometry.isNull():
                continue
            geometry.transform(transform)
            for part in geometry.asMultiPolyline() if geometry.isMultipart() else [geometry.asPolyline()]:
                line = np.array([(p.x(), p.y()) for p in part])
                with self.core_errors():
                    profile = self._profile(line, grid, intervals, spacing, crs.isGeographic())
                if profile is None:
                    skipped += 1
                    continue
                attributes = feature.attributes()
                profiles.append(([attributes[i] for i in kept], profile))
            feedback.setProgress(80.0 * (index + 1) / total)
        if not profiles:
            found = (
                self.tr("None of the {} line part(s) has two vertices over valid cells of the DEM").format(skipped)
                if skipped
                else self.tr("The line layer holds no line")
            )
            raise QgsProcessingException(
                self.tr(
                    "{}, so there is no profile to write: give lines that cross the DEM's valid cells, or check "
                    "the lines' CRS (the DEM's is {})."
                ).format(found, crs.authid() or crs.description() or self.tr("none"))
            )
        if skipped:
            feedback.pushWarning(
                self.tr(
                    "{} line part(s) have fewer than two vertices over valid DEM cells and give no profile."
                ).format(skipped)
            )

        def features():
            for attributes, (x, y, z, statistics) in profiles:
                out = QgsFeature(fields)
                out.setGeometry(line_z_geometry(x, y, z))
                out.setAttributes(list(attributes) + statistics)
                yield out

        with self.outputs_removed_on_failure():
            dest_id = self.write_sink(
                parameters,
                self.OUTPUT,
                context,
                fields,
                WKB_LINESTRING_Z,
                crs,
                features(),
                len(profiles),
                feedback,
                PROFILE_STYLE,
            )
            set_up_on_completion(context, dest_id, style=PROFILE_STYLE, name=self.tr("Realistic profiles"))
        feedback.pushInfo(self.tr("{} profiles.").format(len(profiles)))
        return {self.OUTPUT: dest_id, self.PROFILE_COUNT: len(profiles)}

    @staticmethod
    def _profile(line, grid, intervals, spacing, geographic):
        """``(x, y, z, statistics)`` of one line part's realistic profile, or None when fewer
        than two of its vertices fall on valid cells."""
        if len(line) < 2:
            return None
        x, y, distance, row, col = profile_points(line, grid.geotransform, grid.shape, spacing, geographic)
        keep = row >= 0
        keep[keep] = grid.valid[row[keep], col[keep]]
        if np.count_nonzero(keep) < 2:
            return None
        x, y, distance, row, col = x[keep], y[keep], distance[keep], row[keep], col[keep]
        reference = grid.z[row, col]
        chosen = shortest_path_profile(distance, intervals.lo[row, col], intervals.hi[row, col], reference)
        before, after = profile_summary(distance, reference), profile_summary(distance, chosen)
        statistics = [len(x), before[0], after[0], before[1], after[1], before[2], after[2]]
        return x, y, chosen, statistics
