<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>
<qgis version="3.22.16-Białowieża" styleCategories="Symbology">
  <mesh-renderer-settings>
    <active-dataset-group vector="-1" scalar="0"/>
    <scalar-settings max-val="1" group="0" interpolation-method="none" opacity="0.80000000000000004" min-val="0">
      <colorrampshader maximumValue="1" classificationMode="1" minimumValue="0" labelPrecision="6" clip="0" colorRampType="INTERPOLATED">
        <colorramp type="gradient" name="[source]">
          <Option type="Map">
            <Option type="QString" name="color1" value="43,131,186,255"/>
            <Option type="QString" name="color2" value="215,25,28,255"/>
            <Option type="QString" name="discrete" value="0"/>
            <Option type="QString" name="rampType" value="gradient"/>
            <Option type="QString" name="stops" value="0.25;171,221,164,255:0.5;255,255,191,255:0.75;253,174,97,255"/>
          </Option>
          <prop v="43,131,186,255" k="color1"/>
          <prop v="215,25,28,255" k="color2"/>
          <prop v="0" k="discrete"/>
          <prop v="gradient" k="rampType"/>
          <prop v="0.25;171,221,164,255:0.5;255,255,191,255:0.75;253,174,97,255" k="stops"/>
        </colorramp>
        <item color="#2b83ba" value="0" label="0" alpha="255"/>
        <item color="#abdda4" value="0.25" label="0.25" alpha="255"/>
        <item color="#ffffbf" value="0.5" label="0.5" alpha="255"/>
        <item color="#fdae61" value="0.75" label="0.75" alpha="255"/>
        <item color="#d7191c" value="1" label="1" alpha="255"/>
        <rampLegendSettings suffix="" useContinuousLegend="1" direction="0" maximumLabel="" prefix="" orientation="2" minimumLabel="">
          <numericFormat id="basic">
            <Option type="Map">
              <Option type="QChar" name="decimal_separator" value=""/>
              <Option type="int" name="decimals" value="6"/>
              <Option type="int" name="rounding_type" value="0"/>
              <Option type="bool" name="show_plus" value="false"/>
              <Option type="bool" name="show_thousand_separator" value="true"/>
              <Option type="bool" name="show_trailing_zeros" value="false"/>
              <Option type="QChar" name="thousand_separator" value=""/>
            </Option>
          </numericFormat>
        </rampLegendSettings>
      </colorrampshader>
      <edge-settings stroke-width-unit="0">
        <mesh-stroke-width maximum-value="10" use-absolute-value="0" width-varying="0" fixed-width="0.26000000000000001" minimum-value="0" maximum-width="3" minimum-width="0.26000000000000001" ignore-out-of-range="0"/>
      </edge-settings>
    </scalar-settings>
    <mesh-settings-native enabled="1" color="40,40,40,140" line-width-unit="MM" line-width="0.10000000000000001"/>
    <mesh-settings-edge enabled="0" color="0,0,0,255" line-width-unit="MM" line-width="0.26000000000000001"/>
    <mesh-settings-triangular enabled="0" color="0,0,0,255" line-width-unit="MM" line-width="0.26000000000000001"/>
    <averaging-3d method="0">
      <multi-vertical-layers-settings end-layer-index="1" start-layer-index="1"/>
    </averaging-3d>
  </mesh-renderer-settings>
  <name-to-global-index global-index="0" name="Bed Elevation"/>
  <mesh-simplify-settings enabled="0" mesh-resolution="5" reduction-factor="10"/>
  <blendMode>0</blendMode>
</qgis>
