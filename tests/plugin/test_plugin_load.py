"""The plugin entry point and its provider, as QGIS loads them with and without a GUI."""

import configparser
from pathlib import Path

import pytest

import dem_simplifier

METADATA = Path(__file__).resolve().parents[2] / "metadata.txt"


def registered(provider_id):
    from qgis.core import QgsApplication

    return QgsApplication.processingRegistry().providerById(provider_id)


@pytest.mark.parametrize("with_iface", [False, True], ids=["qgis_process", "desktop"])
def test_plugin_registers_and_removes_provider(unregistered_provider, qgis_iface, with_iface):
    plugin = dem_simplifier.classFactory(qgis_iface if with_iface else None)
    assert registered(unregistered_provider) is None

    if with_iface:
        plugin.initGui()
    else:
        plugin.initProcessing()
    assert registered(unregistered_provider) is plugin.provider
    plugin.initProcessing()  # QGIS may call both; the provider is registered once
    assert registered(unregistered_provider) is plugin.provider

    plugin.unload()
    assert registered(unregistered_provider) is None


def test_provider_metadata(provider):
    metadata = configparser.ConfigParser(interpolation=None)
    metadata.read(METADATA, encoding="utf-8")

    registered_provider = registered(provider)
    assert registered_provider.name() == "DEM Simplifier"
    assert registered_provider.versionInfo() == metadata["general"]["version"] == "0.2.0"
    assert not registered_provider.icon().isNull()
    assert Path(registered_provider.svgIconPath()).is_file()


def test_provider_loads_algorithms_and_models(provider):
    from qgis.core import QgsProcessingModelAlgorithm

    algorithms = registered(provider).algorithms()
    ids = [algorithm.id() for algorithm in algorithms]
    assert len(ids) == len(set(ids)), "algorithm ids are unique"
    assert {
        "demsimplifier:simplifydem",
        "demsimplifier:sampledem",
        "demsimplifier:tinerror",
        "demsimplifier:Steep triangles",
    } <= set(ids)
    models = [algorithm for algorithm in algorithms if isinstance(algorithm, QgsProcessingModelAlgorithm)]
    assert len(models) == len(list((METADATA.parent / "resources" / "models").glob("*.model3"))), "every model loads"
