"""Rasters far larger than their data, for the refusals of runs that would take days."""

from osgeo import gdal
from terrain import fractal_terrain

from dem_simplifier.core.outputs import write_geotiff

GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)


def huge_vrt(tmp_path, side=200_000):
    """A VRT of ``side`` x ``side`` cells whose only data is a small GeoTIFF in its corner."""
    small = tmp_path / "corner.tif"
    write_geotiff(small, fractal_terrain(129, seed=1), GEOTRANSFORM)
    path = tmp_path / "huge.vrt"
    path.write_text(f"""<VRTDataset rasterXSize="{side}" rasterYSize="{side}">
  <GeoTransform>{", ".join(map(str, GEOTRANSFORM))}</GeoTransform>
  <VRTRasterBand dataType="Float32" band="1">
    <NoDataValue>-9999</NoDataValue>
    <SimpleSource>
      <SourceFilename relativeToVRT="1">corner.tif</SourceFilename>
      <SourceBand>1</SourceBand>
      <SrcRect xOff="0" yOff="0" xSize="129" ySize="129"/>
      <DstRect xOff="0" yOff="0" xSize="129" ySize="129"/>
    </SimpleSource>
  </VRTRasterBand>
</VRTDataset>
""")
    assert gdal.Open(str(path)).RasterXSize == side
    return path
