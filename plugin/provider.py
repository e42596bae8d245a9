"""The DEM Simplifier Processing provider: its algorithms and the models shipped with it."""

import configparser
from pathlib import Path

from qgis.core import QgsApplication, QgsMessageLog, QgsProcessingModelAlgorithm, QgsProcessingProvider
from qgis.PyQt.QtGui import QIcon

from .algorithm import ICONS
from .bichromatic_partition import BichromaticPartitionAlgorithm
from .checked_algorithm import parameter_problem
from .export_tin import ExportTinAlgorithm
from .postprocessing import set_up_model_outputs
from .realistic_elevations import RealisticElevationsAlgorithm
from .realistic_profile import RealisticProfileAlgorithm
from .remove_extrema import RemoveExtremaAlgorithm
from .sample_dem import SampleDemAlgorithm
from .simplify_dem import SimplifyDemAlgorithm
from .simplify_points import SimplifyPointsAlgorithm
from .terrain_tiles import TerrainTilesAlgorithm
from .tin_error import TinErrorAlgorithm

PLUGIN_DIR = Path(__file__).resolve().parent.parent
MODELS = PLUGIN_DIR / "resources" / "models"


def plugin_version():
    """The ``version`` of metadata.txt."""
    metadata = configparser.ConfigParser(interpolation=None)
    metadata.read(PLUGIN_DIR / "metadata.txt", encoding="utf-8")
    return metadata["general"]["version"]


class ShippedModel(QgsProcessingModelAlgorithm):
    """A model of resources/models, filed in the toolbox group of the plugin's own algorithms.

    A .model3 file names its group only by its display name (``model_group``), which QGIS also
    uses as the group id, so "Terrain" would make a second group beside the algorithms' "terrain".
    ``group_id`` is the id of the algorithms' group of that name.  A model parameter left out of
    the parameters of a run (``qgis_process``, ``processing.run``) takes its default, as in the
    dialog, rather than the child algorithm's own default; an output left out takes its default, a
    temporary layer, as the plugin's algorithms do.  Its outputs get the default styles of the
    plugin's layers (:func:`.postprocessing.set_up_model_outputs`).
    """

    def __init__(self, group_id=""):
        super().__init__()
        self._group_id = group_id

    def groupId(self):
        return self._group_id or super().groupId()

    def createInstance(self):
        model = ShippedModel(self._group_id)
        model.loadVariant(self.toVariant())
        model.setSourceFilePath(self.sourceFilePath())
        return model

    def checkParameterValues(self, parameters, context):
        """Also refuse an output that cannot be written, before the first step runs, as the
        plugin's algorithms do (:func:`.checked_algorithm.parameter_problem`)."""
        checked, message = super().checkParameterValues(parameters, context)
        problem = parameter_problem(self, parameters, context) if checked else None
        return (False, problem) if problem is not None else (checked, message)

    def processAlgorithm(self, parameters, context, feedback):
        parameters = dict(parameters)
        for definition in self.parameterDefinitions():
            name = definition.name()
            if parameters.get(name) is None and definition.defaultValue() is not None:
                parameters[name] = definition.defaultValue()
        results = super().processAlgorithm(parameters, context, feedback)
        set_up_model_outputs(self, results, context)
        return results


class DemSimplifierProvider(QgsProcessingProvider):
    def id(self):
        return "demsimplifier"

    def name(self):
        return "DEM Simplifier"

    def icon(self):
        return QIcon(self.svgIconPath())

    def svgIconPath(self):
        return str(ICONS / "dem_simplifier.svg")

    def versionInfo(self):
        return plugin_version()

    def supportedOutputRasterLayerExtensions(self):
        return ["tif"]

    def loadAlgorithms(self):
        for algorithm in (
            SimplifyDemAlgorithm(),
            SampleDemAlgorithm(),
            SimplifyPointsAlgorithm(),
            BichromaticPartitionAlgorithm(),
            TinErrorAlgorithm(),
            RemoveExtremaAlgorithm(),
            RealisticProfileAlgorithm(),
            RealisticElevationsAlgorithm(),
            ExportTinAlgorithm(),
            TerrainTilesAlgorithm(),
        ):
            self.addAlgorithm(algorithm)
        self._load_models()
        registry = QgsApplication.processingRegistry()
        if registry.providerById(self.id()) is None and not getattr(self, "_reload_when_added", False):
            # A model resolves its child algorithms through the registry, which lists this
            # provider only once it has loaded: models read now lack their children, and with them
            # their destination parameters.  Read them again once the provider is registered.
            self._reload_when_added = True
            registry.providerAdded.connect(self._provider_added)

    def _provider_added(self, provider_id):
        if provider_id != self.id():
            return
        QgsApplication.processingRegistry().providerAdded.disconnect(self._provider_added)
        self._reload_when_added = False
        self.refreshAlgorithms()

    def _load_models(self):
        group_ids = {algorithm.group(): algorithm.groupId() for algorithm in self.algorithms()}
        for path in sorted(MODELS.glob("*.model3")):
            model = ShippedModel()
            if model.fromFile(str(path)):
                model._group_id = group_ids.get(model.group(), "")
                self.addAlgorithm(model)
            else:
                QgsMessageLog.logMessage(f"Cannot read the model {path}", self.name())
