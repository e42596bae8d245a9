"""simplifydem's layer for core, and its layers streamed tile by tile when core tiles the run.

Only translation lives here: the layer as the DEM of :func:`..core.dem_tin.simplify_dem`
(:class:`LayerDem`: read whole through QGIS, or its file and nodata settings as a core
``RasterSource``), and each layer output as a sink of the core's blocks (:class:`LayerStream`),
written straight into a GeoPackage as :meth:`.algorithm.DemAlgorithm.write_layer` does, or
through the feature sink.
"""

import numpy as np
from qgis.core import QgsRasterRange

from ..core.gpkg import LayerWriter
from ..core.tiles import RasterSource
from .compat import FIELD_DOUBLE, WKB_POINT_Z, WKB_POLYGON_Z, WKT_PREFERRED
from .postprocessing import stored_style
from .raster import dem_grid


class LayerDem:
    """Band ``band`` of the raster layer ``layer`` as the DEM of :func:`..core.dem_tin.simplify_dem`:
    read whole through QGIS, as every algorithm reads a DEM, or as a core ``RasterSource`` for a
    tiled run (:func:`raster_source`)."""

    def __init__(self, layer, band):
        self.layer, self.band = layer, band

    @property
    def shape(self):
        return self.layer.height(), self.layer.width()

    def grid(self):
        return dem_grid(self.layer, self.band)

    def raster_source(self):
        return raster_source(self.layer, self.band)


def raster_source(layer, band):
    """The core ``RasterSource`` of band ``band`` of ``layer``, with the layer's nodata settings
    (source nodata on or off, user nodata ranges) and scale and offset.

    Raises
    ------
    ValueError
        For a layer that GDAL does not read (workers open the file themselves), or a bad band.
    """
    if layer.providerType() != "gdal":
        raise ValueError(
            f"{layer.name()} comes from the {layer.providerType()} provider: a tiled run reads a file GDAL opens; "
            "save the layer as a GeoTIFF first (Export > Save As)"
        )
    if not 1 <= band <= layer.bandCount():
        raise ValueError(f"band {band} does not exist: {layer.name()} has {layer.bandCount()} band(s)")
    provider = layer.dataProvider()
    source = RasterSource.open(layer.source(), band)
    use_nodata = provider.sourceHasNoDataValue(band) and provider.useSourceNoDataValue(band)
    excluded = tuple(
        (r.min(), r.max(), r.bounds() in (QgsRasterRange.BoundsType.IncludeMinAndMax, QgsRasterRange.BoundsType.IncludeMin),
         r.bounds() in (QgsRasterRange.BoundsType.IncludeMinAndMax, QgsRasterRange.BoundsType.IncludeMax))
        for r in provider.userNoDataValues(band)
    )
    return RasterSource(
        path=source.path, band=band, shape=source.shape, geotransform=source.geotransform, crs_wkt=source.crs_wkt,
        nodata=provider.sourceNoDataValue(band) if use_nodata else None,
        scale=provider.bandScale(band), offset=provider.bandOffset(band), excluded=excluded,
    )


class LayerStream:
    """The layer output ``name`` of ``algorithm`` as a sink of core ``TinBlock`` s: ``rows_of(block)``
    gives each block's :class:`.features.LayerRows`.  Entered once the input is checked, inside the
    algorithm's :meth:`.algorithm.DemAlgorithm.outputs_removed_on_failure`, it stages the output
    with the run's others (registered to load on completion, as
    :meth:`.algorithm.DemAlgorithm.write_layer` does) with the default style ``style`` (a file in
    resources/styles); an optional output the user did not ask for takes nothing."""

    def __init__(self, algorithm, parameters, name, context, crs, rows_of, fields, geometry, style=None):
        self.algorithm, self.parameters, self.name, self.context = algorithm, parameters, name, context
        self.crs, self.rows_of, self.fields, self.geometry, self.style = crs, rows_of, fields, geometry, style
        self.destination_id = None
        self._writer = self._sink = None

    def __enter__(self):
        algorithm, name, context = self.algorithm, self.name, self.context
        target = algorithm.geopackage_target(self.parameters, name, context)
        wkb = WKB_POLYGON_Z if self.geometry == "PolygonZ" else WKB_POINT_Z
        if target is None:
            self._sink, self.destination_id = algorithm.open_sink(self.parameters, name, context, self.fields, wkb,
                                                                  self.crs, self.style)
            return self
        dtypes = [(f.name(), np.float64 if f.type() == FIELD_DOUBLE else np.int64) for f in self.fields]
        self._writer = LayerWriter(target.path, target.layer, self.crs.toWkt(WKT_PREFERRED), self.geometry, dtypes,
                                   target.replace_file, algorithm.outputs,
                                   None if self.style is None else stored_style(self.style, wkb))
        self.destination_id = target.destination_id
        return self

    def add(self, block):
        if self._writer is None and self._sink is None:
            return
        rows = self.rows_of(block)
        if self._writer is not None:
            self._writer.append(rows.blobs(self._writer.srs_id, slice(None)), rows.columns)
        else:
            for feature in rows.features():
                self._sink.addFeature(feature)

    def __exit__(self, kind, value, traceback):
        if self._writer is not None:
            self._writer.__exit__(kind, value, traceback)
        if self._sink is not None:
            self._sink.close()  # closes the file, so that it can be checked and moved, or removed
            if kind is None:
                with self.algorithm.core_errors():
                    self._sink.store_style()
        return False
