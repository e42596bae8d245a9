"""Processing algorithm demsimplifier:bichromaticpartition, "Red/blue disjoint triangle partition"."""

import json

import numpy as np
from qgis.core import (
    QgsExpression,
    QgsFeatureRequest,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingOutputString,
    QgsProcessingParameterExpression,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFileDestination,
)

from ..core.partition.bichromatic import EXACT_LIMIT, METHODS, bichromatic_partition
from ..core.partition.greedy_cover import GREEDY_COVER_LIMIT
from .compat import SOURCE_POINT, SOURCE_POLYGON, WKB_POLYGON
from .features import partition_features, partition_fields
from .help import short_help
from .point_layers import PointAlgorithm
from .postprocessing import set_up_on_completion
from .styles import PARTITION_STYLE

ALL_ATTRIBUTES = QgsFeatureRequest.ALL_ATTRIBUTES  # what referencedColumns() holds for an expression using every field


class BichromaticPartitionAlgorithm(PointAlgorithm):
    BLUE = "BLUE_EXPRESSION"
    METHOD = "METHOD"
    OUTPUT = "OUTPUT"
    OUTPUT_TREE = "OUTPUT_TREE"
    TRIANGLE_COUNT = "TRIANGLE_COUNT"
    PIECE_COUNT = "PIECE_COUNT"
    METHOD_USED = "METHOD_USED"

    def name(self):
        return "bichromaticpartition"

    def displayName(self):
        return self.tr("Red/blue disjoint triangle partition")

    def tags(self):
        return self.tr("bichromatic,red,blue,partition,triangles,decision tree,classification,agarwal,suri").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Finds pairwise disjoint triangles that cover every blue point and contain no red point (Agarwal & "
                "Suri, Theorem 6.4), and a linear decision tree that labels every blue point +1 and every red point −1 "
                "(Theorem 6.5).\n\n"
                "Guarantee: an independent check runs at the end of every run: every blue point is covered, no red "
                "point is inside a triangle, no two triangles overlap, and the decision tree, where there is one, "
                "labels every point right. The exact "
                "partition also has O(K_o log K_o) pieces, K_o the fewest triangles any solution needs, for up to "
                "{exact} blue points; the rectangles and the Delaunay merge take any number of points, with no bound "
                "against the optimum. Any point layout works, DEM samples on a grid included."
            ).format(exact=EXACT_LIMIT),
        )

    def initAlgorithm(self, config=None):
        self.add(
            QgsProcessingParameterFeatureSource(self.INPUT, self.tr("Input points"), [SOURCE_POINT]),
            self.tr("the red and the blue points, in one point layer."),
        )
        self.add(
            QgsProcessingParameterExpression(self.BLUE, self.tr("Blue points (expression)"), None, self.INPUT),
            self.tr(
                "an expression, true for blue points and false for red ones (for example \"class\" = 'forest'); "
                "NULL is refused."
            ),
        )
        self.add_choice(
            self.METHOD,
            self.tr("Method"),
            METHODS,
            self.tr(
                "Automatic is exact up to {exact} distinct blue points, else the rectangles; Exact partition is "
                "the optimal compliant partition (at most {exact} blue points); Greedy cover has no size "
                "guarantee beyond O((K_o log K_o)²) (at most {greedy} blue points); Rectangles covers each "
                "all-blue leaf of an axis-parallel decision tree by its box (10⁵ points in seconds); Delaunay "
                "merge merges the all-blue Delaunay triangles into convex pieces (10⁴ points in seconds, no "
                "decision tree)."
            ).format(exact=EXACT_LIMIT, greedy=GREEDY_COVER_LIMIT),
        )
        self.add_layer_output(
            self.OUTPUT,
            self.tr("Partition"),
            SOURCE_POLYGON,
            self.tr("one polygon per triangle with tri_id, piece_id (its piece, of one or two triangles) and area."),
        )
        self.add(
            QgsProcessingParameterFileDestination(
                self.OUTPUT_TREE,
                self.tr("Decision tree"),
                self.tr("JSON (*.json)"),
                optional=True,
                createByDefault=False,
            ),
            self.tr(
                'a JSON file of nested nodes {"line": {"through": [[x, y], [x, y]], "coefficients": [a, b, '
                'c]}, "positive": …, "non_positive": …} whose leaves are {"label": 1} or {"label": -1}: a '
                'point goes to "positive" when a x + b y + c > 0 (not written by the Delaunay merge).'
            ),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.TRIANGLE_COUNT, self.tr("Number of triangles")),
            self.tr("the number of the partition's triangles, at most two a piece."),
        )
        self.add_output(
            QgsProcessingOutputNumber(self.PIECE_COUNT, self.tr("Number of pieces")),
            self.tr("the number of the partition's pieces."),
        )
        self.add_output(
            QgsProcessingOutputString(self.METHOD_USED, self.tr("Method used")),
            self.tr(
                "the method that ran (exact, greedy_cover, rectangles or delaunay_merge), the one Automatic chose."
            ),
        )

    def processAlgorithm(self, parameters, context, feedback):
        source = self.point_source(parameters, self.INPUT, context)
        expression = QgsExpression(self.parameterAsExpression(parameters, self.BLUE, context))
        if expression.hasParserError():
            raise QgsProcessingException(
                self.tr("The blue-point expression is invalid: {}; correct it, e.g. \"class\" = 'forest'.").format(
                    expression.parserErrorString().strip()
                )
            )
        unknown = sorted(set(expression.referencedColumns()) - set(source.fields().names()) - {"", ALL_ATTRIBUTES})
        if unknown:
            raise QgsProcessingException(
                self.tr(
                    "The blue-point expression uses {}, which the input points do not have (their fields: {}): "
                    "name one of their fields."
                ).format(
                    ", ".join(f'"{name}"' for name in unknown), ", ".join(source.fields().names()) or self.tr("none")
                )
            )
        expression_context = self.createExpressionContext(parameters, context, source)
        expression.prepare(expression_context)

        def colour(feature):
            expression_context.setFeature(feature)
            value = expression.evaluate(expression_context)
            if expression.hasEvalError() or value is None:
                raise QgsProcessingException(
                    self.tr(
                        "The blue-point expression gives no true or false for feature {}{}: make it true for blue "
                        "and false for red points."
                    ).format(
                        feature.id(), ": " + expression.evalErrorString() if expression.hasEvalError() else " (NULL)"
                    )
                )
            # Comparisons give 1 and 0; any other value (a number, a text) is no colour.
            if isinstance(value, bool) or (isinstance(value, (int, float)) and value in (0, 1)):
                return bool(value)
            raise QgsProcessingException(
                self.tr(
                    "The blue-point expression gives {!r} for feature {}, not true or false: make it a condition, "
                    "for example \"class\" = 'forest'."
                ).format(value, feature.id())
            )

        x, y, _, blue = self.read_points(source, feedback, colour)
        blue = np.array(blue, dtype=bool)
        xy = np.column_stack([x, y])
        method = self.parameter_choice(parameters, self.METHOD, METHODS, context)
        tree_path = self.parameterAsFileOutput(parameters, self.OUTPUT_TREE, context)

        with self.core_errors():
            result = bichromatic_partition(
                xy[~blue], xy[blue], method, progress=feedback.setProgress, is_cancelled=feedback.isCanceled
            )
        if result.method == "rectangles" and method == "auto":
            feedback.pushInfo(
                self.tr("{} blue points are above the exact limit of {}: the rectangles were used.").format(
                    int(blue.sum()), EXACT_LIMIT
                )
            )
        if result.n_zero_area:
            feedback.pushInfo(
                self.tr(
                    "{} pieces have zero area (segments or points through blue points that no wider "
                    "piece can take without a red point): they are written as thin quadrilaterals."
                ).format(result.n_zero_area)
            )
        if tree_path and result.tree is None:
            feedback.pushWarning(
                self.tr(
                    "The Delaunay merge builds no decision tree: no tree file was written. Use another "
                    "method for a tree."
                )
            )
        results = {
            self.TRIANGLE_COUNT: len(result.triangles),
            self.PIECE_COUNT: result.n_pieces,
            self.METHOD_USED: result.method,
        }
        with self.outputs_removed_on_failure():
            fields = partition_fields()
            results[self.OUTPUT] = self.write_sink(
                parameters,
                self.OUTPUT,
                context,
                fields,
                WKB_POLYGON,
                source.sourceCrs(),
                partition_features(result, fields),
                len(result.triangles),
                feedback,
                PARTITION_STYLE,
            )
            set_up_on_completion(context, results[self.OUTPUT], style=PARTITION_STYLE, name=self.tr("Partition"))
            if tree_path and result.tree is not None:
                with open(self.staged_path(tree_path), "w", encoding="utf-8") as stream:
                    json.dump(result.tree.to_json(), stream, indent=1)
                results[self.OUTPUT_TREE] = tree_path
        nodes = self.tr("; decision tree of {} nodes").format(result.tree.n_nodes) if result.tree is not None else ""
        feedback.pushInfo(
            self.tr("Method {}: {} pieces as {} triangles cover {} blue points and avoid {} red points{}.").format(
                result.method, result.n_pieces, len(result.triangles), int(blue.sum()), int((~blue).sum()), nodes
            )
        )
        return results
