"""PyQGIS spellings that differ between QGIS 3.22, 3.40 and QGIS 4 (Qt 6).

QGIS 3.30 moved the geometry types to ``Qgis.WkbType``, QGIS 3.36 moved the Processing enums to
the ``Qgis`` namespace and QGIS 3.38 switched field types from ``QVariant.Type`` to
``QMetaType.Type``; QGIS 4 drops the old spellings.  The rest of the plugin uses only the names
defined here, so following a new QGIS release means editing this module alone.
"""

from qgis.core import (
    Qgis,
    QgsCoordinateReferenceSystem,
    QgsFeatureSink,
    QgsProcessing,
    QgsProcessingParameterDefinition,
    QgsProcessingParameterNumber,
    QgsRasterBandStats,
    QgsWkbTypes,
)
from qgis.PyQt.QtCore import QMetaType, QVariant

if hasattr(Qgis, "WkbType"):  # QGIS >= 3.30
    WKB_POINT_Z = Qgis.WkbType.PointZ
    WKB_POLYGON_Z = Qgis.WkbType.PolygonZ
    WKB_POLYGON = Qgis.WkbType.Polygon
    WKB_LINESTRING_Z = Qgis.WkbType.LineStringZ
else:
    WKB_POINT_Z = QgsWkbTypes.Type.PointZ
    WKB_POLYGON_Z = QgsWkbTypes.Type.PolygonZ
    WKB_POLYGON = QgsWkbTypes.Type.Polygon
    WKB_LINESTRING_Z = QgsWkbTypes.Type.LineStringZ

if hasattr(Qgis, "GeometryType"):  # QGIS >= 3.30
    GEOMETRY_POINT = Qgis.GeometryType.Point
    GEOMETRY_LINE = Qgis.GeometryType.Line
    GEOMETRY_POLYGON = Qgis.GeometryType.Polygon
else:
    GEOMETRY_POINT = QgsWkbTypes.GeometryType.PointGeometry
    GEOMETRY_LINE = QgsWkbTypes.GeometryType.LineGeometry
    GEOMETRY_POLYGON = QgsWkbTypes.GeometryType.PolygonGeometry

# QgsProcessingParameterField's data type: Qgis.ProcessingFieldParameterDataType from QGIS 3.36.
if hasattr(Qgis, "ProcessingFieldParameterDataType"):
    FIELD_PARAMETER_NUMERIC = Qgis.ProcessingFieldParameterDataType.Numeric
else:
    from qgis.core import QgsProcessingParameterField

    FIELD_PARAMETER_NUMERIC = QgsProcessingParameterField.DataType.Numeric

if hasattr(Qgis, "ProcessingSourceType"):  # QGIS >= 3.36
    SOURCE_POINT = Qgis.ProcessingSourceType.VectorPoint
    SOURCE_LINE = Qgis.ProcessingSourceType.VectorLine
    SOURCE_POLYGON = Qgis.ProcessingSourceType.VectorPolygon
    NUMBER_INTEGER = Qgis.ProcessingNumberParameterType.Integer
    NUMBER_DOUBLE = Qgis.ProcessingNumberParameterType.Double
    PARAMETER_OPTIONAL = Qgis.ProcessingParameterFlag.Optional
    PARAMETER_ADVANCED = Qgis.ProcessingParameterFlag.Advanced
else:
    SOURCE_POINT = QgsProcessing.SourceType.TypeVectorPoint
    SOURCE_LINE = QgsProcessing.SourceType.TypeVectorLine
    SOURCE_POLYGON = QgsProcessing.SourceType.TypeVectorPolygon
    NUMBER_INTEGER = QgsProcessingParameterNumber.Type.Integer
    NUMBER_DOUBLE = QgsProcessingParameterNumber.Type.Double
    PARAMETER_OPTIONAL = QgsProcessingParameterDefinition.Flag.FlagOptional
    PARAMETER_ADVANCED = QgsProcessingParameterDefinition.Flag.FlagAdvanced

if Qgis.versionInt() >= 33800:
    FIELD_INT = QMetaType.Type.Int
    FIELD_DOUBLE = QMetaType.Type.Double
else:
    FIELD_INT = QVariant.Type.Int
    FIELD_DOUBLE = QVariant.Type.Double

if hasattr(Qgis, "CrsWktVariant"):  # QGIS >= 3.36
    WKT_PREFERRED = Qgis.CrsWktVariant.Preferred
else:
    WKT_PREFERRED = QgsCoordinateReferenceSystem.WktVariant.WKT_PREFERRED

if hasattr(Qgis, "RasterBandStatistic"):  # QGIS >= 3.36
    STATISTICS_MIN_MAX = Qgis.RasterBandStatistic.Min | Qgis.RasterBandStatistic.Max
else:
    STATISTICS_MIN_MAX = QgsRasterBandStats.Stats.Min | QgsRasterBandStats.Stats.Max

# The scoped spelling works from QGIS 3.22 on; QGIS 4 removed the unscoped QgsFeatureSink.FastInsert.
FAST_INSERT = QgsFeatureSink.Flag.FastInsert

if hasattr(Qgis, "ProcessingModelChildParameterSource"):  # QGIS >= 3.36
    MODEL_PARAMETER_SOURCE = Qgis.ProcessingModelChildParameterSource.ModelParameter
else:
    from qgis.core import QgsProcessingModelChildParameterSource

    MODEL_PARAMETER_SOURCE = QgsProcessingModelChildParameterSource.Source.ModelParameter
