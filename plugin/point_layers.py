"""What the point-layer algorithms share: their group, and reading a point source into arrays."""

import math

import numpy as np
from qgis.core import QgsProcessingException, QgsWkbTypes

from .checked_algorithm import CheckedAlgorithm


class PointAlgorithm(CheckedAlgorithm):
    """Base of the algorithms of the "Partition" group, which read a point layer."""

    def group(self):
        return self.tr("Partition")

    def groupId(self):
        return "partition"

    def point_source(self, parameters, name, context):
        source = self.parameterAsSource(parameters, name, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, name))
        return source

    def read_points(self, source, feedback, value_of=None):
        """x, y, feature ids and, with ``value_of(feature)``, one value per point, in feature order.

        Multipoint features give one point per part.  Raises QgsProcessingException for a feature
        without geometry.
        """
        xs, ys, fids, values = [], [], [], []
        for feature in source.getFeatures():
            if feedback.isCanceled():
                raise QgsProcessingException(self.tr("Cancelled: no output was written."))
            geometry = feature.geometry()
            if geometry.isNull() or geometry.isEmpty():
                raise QgsProcessingException(
                    self.tr("Feature {} has no geometry: remove it or give it a point.").format(feature.id())
                )
            value = value_of(feature) if value_of is not None else None
            for part in geometry.vertices():
                xs.append(part.x())
                ys.append(part.y())
                fids.append(feature.id())
                values.append(value if value_of is not None else part.z())
        return np.array(xs, dtype=np.float64), np.array(ys, dtype=np.float64), np.array(fids, dtype=np.int64), values


def elevations(algorithm, source, z_field, values, fids):
    """The elevations read by :meth:`PointAlgorithm.read_points` as floats, or a
    QgsProcessingException naming the first feature whose Z is missing or not a number."""
    if not z_field and not QgsWkbTypes.hasZ(source.wkbType()):
        raise QgsProcessingException(
            algorithm.tr("The point layer has no Z coordinates: choose the field that holds the elevations (Z_FIELD).")
        )
    z = np.empty(len(values), dtype=np.float64)
    for i, value in enumerate(values):
        try:
            z[i] = float(value)
        except (TypeError, ValueError):
            z[i] = math.nan
        if not math.isfinite(z[i]):
            where = algorithm.tr("field {}").format(z_field) if z_field else algorithm.tr("its Z coordinate")
            raise QgsProcessingException(
                algorithm.tr(
                    "Feature {} has no numeric elevation in {} (got {!r}): fill it in or remove the feature."
                ).format(fids[i], where, value)
            )
    return z
