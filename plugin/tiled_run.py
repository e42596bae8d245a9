"""simplifydem's layer for core, and its layers streamed tile by tile when core tiles the run.

Only translation lives here: the layer as the DEM of :func:`..core.dem_tin.simplify_dem`
(:class:`LayerDem`: read whole through QGIS, or its file and nodata settings as a core
``RasterSource``), and each layer output as a sink of the core's blocks (:class:`LayerStream`),
written by the same :class:`.layer_output.LayerOutput` as a whole run's.
"""

from qgis.core import QgsRasterRange

from ..core.tiles import RasterSource
from .layer_output import WKB_TYPES, LayerOutput
from .raster import check_band, dem_grid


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
    check_band(layer, band)
    provider = layer.dataProvider()
    source = RasterSource.open(layer.source(), band)
    use_nodata = provider.sourceHasNoDataValue(band) and provider.useSourceNoDataValue(band)
    excluded = tuple(
        (
            r.min(),
            r.max(),
            r.bounds() in (QgsRasterRange.BoundsType.IncludeMinAndMax, QgsRasterRange.BoundsType.IncludeMin),
            r.bounds() in (QgsRasterRange.BoundsType.IncludeMinAndMax, QgsRasterRange.BoundsType.IncludeMax),
        )
        for r in provider.userNoDataValues(band)
    )
    return RasterSource(
        path=source.path,
        band=band,
        shape=source.shape,
        geotransform=source.geotransform,
        crs_wkt=source.crs_wkt,
        nodata=provider.sourceNoDataValue(band) if use_nodata else None,
        scale=provider.bandScale(band),
        offset=provider.bandOffset(band),
        excluded=excluded,
    )


class LayerStream:
    """The layer output ``name`` of ``algorithm`` as a sink of core ``TinBlock`` s, written by a
    :class:`.layer_output.LayerOutput` (of ``fields`` and ``geometry``, with the default style
    ``style``) as :meth:`.algorithm.DemAlgorithm.write_layer` writes a whole run's: ``rows_of(block)``
    gives each block's :class:`.features.LayerRows`.  The run enters it once the input is checked,
    inside the algorithm's :meth:`.algorithm.DemAlgorithm.outputs_removed_on_failure`; an optional
    output the user did not ask for takes nothing."""

    def __init__(self, algorithm, parameters, name, context, crs, rows_of, fields, geometry, style=None):
        self.output = LayerOutput(algorithm, parameters, name, context, fields, WKB_TYPES[geometry], crs, style)
        self.rows_of = rows_of

    @property
    def destination_id(self):
        return self.output.destination_id

    def __enter__(self):
        self.output.__enter__()
        return self

    def add(self, block):
        if self.output.destination_id is not None:
            self.output.add(self.rows_of(block))

    def __exit__(self, kind, value, traceback):
        return self.output.__exit__(kind, value, traceback)
