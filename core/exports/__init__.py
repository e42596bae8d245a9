"""Exports of a TIN to the formats of 3D scenes and civil design, from one :class:`.mesh.ExportMesh`."""
