"""Processing algorithm demsimplifier:exporttin, "Export TIN to 3D or LandXML"."""

import math
import os

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
)

from ..core.exports import WRITERS
from ..core.exports.landxml import breakline_chains, constrained_edges
from ..core.exports.tin_layer import COLOURINGS, export_tin, layer_mesh, takes
from ..core.layers import CONSTRAINED_FIELD
from .checked_algorithm import CheckedAlgorithm
from .compat import FIELD_PARAMETER_NUMERIC, NUMBER_DOUBLE, SOURCE_POLYGON
from .help import short_help
from .tin_source import triangles_and_values

# The file filter of OUTPUT, one format per extension of the core's writers.
FORMATS = (
    ("glTF 2.0 binary", ".glb"),
    ("Wavefront OBJ", ".obj"),
    ("Stanford PLY", ".ply"),
    ("STL", ".stl"),
    ("LandXML 1.2", ".xml"),
)
DEFAULT_BASE_DEPTH = 10.0


class ExportTinAlgorithm(CheckedAlgorithm):
    OUTPUT = "OUTPUT"
    Z_FACTOR = "Z_FACTOR"
    COLORS = "COLORS"
    COLOR_FIELD = "COLOR_FIELD"
    BASE = "BASE"
    BASE_DEPTH = "BASE_DEPTH"
    # The results, as (name, label, help).
    NUMBERS = (
        (
            "VERTEX_COUNT",
            "Number of vertices",
            "the number of distinct vertices written (corners equal in x, y, z are one).",
        ),
        (
            "TRIANGLE_COUNT",
            "Number of triangles",
            "the number of triangles written (the surface's; a closed base adds its own).",
        ),
    )

    def name(self):
        return "exporttin"

    def displayName(self):
        return self.tr("Export TIN to 3D or LandXML")

    def tags(self):
        return self.tr("tin,export,3d,gltf,glb,obj,ply,stl,landxml,civil 3d,blender,3d print,mesh").split(",")

    def shortHelpString(self):
        return short_help(
            self,
            self.tr(
                "Writes any layer of triangles (this plugin's TINs or another tool's) as a 3D scene or a civil design "
                "surface, the format chosen by the file's extension: .glb (binary glTF 2.0: three.js, Blender, "
                "Unreal, deck.gl), .obj with its .mtl, .ply, .stl (optionally closed into a solid for 3D printing) or "
                ".xml (a LandXML 1.2 TIN surface for Civil 3D, OpenRoads, 12d).\n\n"
                "The 3D formats hold the TIN in metres about a local origin (the bounding box's centre, the lowest "
                "elevation), the origin and the layer's CRS recorded in the file; LandXML holds the CRS's own "
                "northings, eastings and elevations, exactly. Corners equal in x, y and z become one vertex. "
                "Elevations are taken in the CRS's linear unit (metres for a geographic CRS)."
            ),
        )

    def initAlgorithm(self, config=None):
        self.add(
            QgsProcessingParameterFeatureSource(self.INPUT, self.tr("TIN (triangles with Z)"), [SOURCE_POLYGON]),
            self.tr(
                "PolygonZ or MultiPolygonZ features of triangles, or TIN geometries, of any tool; features or parts "
                "that are not triangles are left out with a warning. The file is written in the layer's CRS."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.Z_FACTOR, self.tr("Vertical exaggeration"), NUMBER_DOUBLE, defaultValue=1.0, minValue=0.0
            ),
            self.tr(
                "the factor the elevations are stretched by about the lowest one, which stays where it is; 1 keeps "
                "the true elevations (what civil design wants)."
            ),
        )
        self.add_choice(
            self.COLORS,
            self.tr("Vertex colours (.glb, .ply)"),
            COLOURINGS,
            self.tr(
                "none (a matte grey), each vertex's elevation over a terrain ramp (green lowlands, tan, white "
                "peaks), or the colour field's values over that ramp; only .glb and .ply have vertex colours."
            ),
        )
        self.add(
            QgsProcessingParameterField(
                self.COLOR_FIELD,
                self.tr("Colour field"),
                parentLayerParameterName=self.INPUT,
                type=FIELD_PARAMETER_NUMERIC,
                optional=True,
            ),
            self.tr(
                "the numeric field coloured when the vertex colours are the colour field's values (slope_deg of "
                "this plugin's TINs, say); a vertex takes the mean of its triangles' values."
            ),
        )
        self.add(
            QgsProcessingParameterBoolean(self.BASE, self.tr("Closed base (.stl)"), False),
            self.tr(
                "close the surface into a watertight solid, walls down from its edges to a flat bottom, to 3D print "
                "it; only for .stl."
            ),
        )
        self.add(
            QgsProcessingParameterNumber(
                self.BASE_DEPTH,
                self.tr("Base depth below the lowest point (metres)"),
                NUMBER_DOUBLE,
                defaultValue=DEFAULT_BASE_DEPTH,
                minValue=0.0,
            ),
            self.tr("how far the solid's flat bottom lies below the lowest vertex (after the exaggeration)."),
            advanced=True,
        )
        self.add(
            QgsProcessingParameterFileDestination(
                self.OUTPUT,
                self.tr("3D or LandXML file"),
                ";;".join(f"{label} (*{extension})" for label, extension in FORMATS),
            ),
            self.tr(
                "the file to write, its format chosen by its extension: .glb, .obj (a .mtl of the same name is "
                "written beside it), .ply, .stl or .xml (LandXML 1.2, with the edges of a TIN made with "
                "breaklines, flat areas or a boundary, its constraint field, as breaklines)."
            ),
        )
        for name, label, help_text in self.NUMBERS:
            self.add_output(QgsProcessingOutputNumber(name, self.tr(label)), self.tr(help_text))

    def checkParameterValues(self, parameters, context):
        checked, message = super().checkParameterValues(parameters, context)  # numbers and choices first
        problem = self._option_problem(parameters, context) if checked else None
        return (False, problem) if problem is not None else (checked, message)

    def _option_problem(self, parameters, context):
        """What is wrong with the exaggeration, the base or the colours for the chosen format, or None."""
        z_factor = self.optional_number(parameters, self.Z_FACTOR, context)
        if z_factor is not None and not (math.isfinite(z_factor) and z_factor > 0):
            return self.tr(
                "Vertical exaggeration (Z_FACTOR): {} is not greater than 0: set Z_FACTOR to a positive factor, 1 "
                "for the true elevations."
            ).format(parameters.get(self.Z_FACTOR))
        depth = self.optional_number(parameters, self.BASE_DEPTH, context)
        if depth is not None and not (math.isfinite(depth) and depth > 0):
            return self.tr(
                "Base depth (BASE_DEPTH): {} is not greater than 0: set BASE_DEPTH to the metres between the lowest "
                "vertex and the solid's bottom."
            ).format(parameters.get(self.BASE_DEPTH))
        output = parameters.get(self.OUTPUT)
        extension = os.path.splitext(output)[1].lower() if isinstance(output, str) else ""
        if not extension:
            return None
        if self.parameterAsBoolean(parameters, self.BASE, context) and not takes(extension, "base_depth"):
            return self.tr(
                "A closed base (BASE) is for 3D printing, in .stl; {} has none: untick it or write an .stl."
            ).format(extension)
        colouring = self.parameter_choice(parameters, self.COLORS, COLOURINGS, context)
        if colouring != "none" and not takes(extension, "colours"):
            return self.tr(
                "{} has no vertex colours: set the vertex colours (COLORS) to none, or write a .glb or .ply."
            ).format(extension)
        if colouring == "field" and not self.parameterAsString(parameters, self.COLOR_FIELD, context):
            return self.tr(
                "The vertex colours are the colour field's values, but no colour field (COLOR_FIELD) is chosen: "
                "choose a numeric field of the TIN layer."
            )
        return None

    def processAlgorithm(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, self.INPUT, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.INPUT))
        path = self.parameterAsFileOutput(parameters, self.OUTPUT, context)
        extension = os.path.splitext(path)[1].lower()
        if extension not in WRITERS:
            raise QgsProcessingException(
                self.tr("Cannot write a TIN as {} ({}): give the file one of the extensions {}.").format(
                    extension or self.tr("a file without extension"), path, ", ".join(WRITERS)
                )
            )
        problem = self._option_problem({**parameters, self.OUTPUT: path}, context)
        if problem is not None:  # a model's step, whose parameters were not checked
            raise QgsProcessingException(problem)
        colouring = self.parameter_choice(parameters, self.COLORS, COLOURINGS, context)
        field = self.parameterAsString(parameters, self.COLOR_FIELD, context) if colouring == "field" else None
        # A TIN made with constraints records its constrained edges, which LandXML keeps as breaklines
        # (a format of breaklines has no vertex colours, so the one field read is either).
        constrained = CONSTRAINED_FIELD[0]
        breakline_field = (
            constrained if takes(extension, "breaklines") and source.fields().lookupField(constrained) >= 0 else None
        )
        crs = source.sourceCrs()

        feedback.setProgressText(self.tr("Reading the triangles…"))
        with self.core_errors():
            corners, n_non_triangles, values = triangles_and_values(
                source, crs, context.transformContext(), feedback, field or breakline_field
            )
            if feedback.isCanceled():
                raise QgsProcessingException(self.tr("Cancelled: no output was written."))
            mesh = layer_mesh(
                corners,
                n_non_triangles,
                crs.toWkt() if crs.isValid() else "",
                self.tr("The TIN layer"),
                colouring,
                values if field else None,
            )
            breaklines = breakline_chains(mesh, constrained_edges(corners, values)) if breakline_field else ()
        if n_non_triangles:
            feedback.pushWarning(
                self.tr("{} features or parts are not triangles and were left out.").format(n_non_triangles)
            )
        if not crs.isValid():
            feedback.pushWarning(self.tr("The TIN layer has no CRS: its x, y and z are taken as metres."))

        feedback.setProgressText(self.tr("Writing {}…").format(os.path.basename(path)))
        base = self.parameterAsBoolean(parameters, self.BASE, context)
        with self.outputs_removed_on_failure():
            notes = export_tin(
                path,
                mesh,
                z_factor=self.parameterAsDouble(parameters, self.Z_FACTOR, context),
                base_depth=self.parameterAsDouble(parameters, self.BASE_DEPTH, context) if base else None,
                surface_name=source.sourceName(),
                outputs=self.outputs,
                breaklines=breaklines,
            )
        for note in notes:
            feedback.pushWarning(note)
        if breakline_field:
            feedback.pushInfo(
                self.tr("{} breaklines written, joined from the edges the {} field marks.").format(
                    len(breaklines), constrained
                )
            )
        feedback.pushInfo(
            self.tr("{} vertices and {} triangles written as {} in {}.").format(
                len(mesh.vertices),
                len(mesh.triangles),
                extension,
                crs.authid() or crs.description() or self.tr("no CRS"),
            )
        )
        return {self.OUTPUT: path, "VERTEX_COUNT": len(mesh.vertices), "TRIANGLE_COUNT": len(mesh.triangles)}
