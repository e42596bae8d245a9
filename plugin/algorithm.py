"""What the DEM Simplifier algorithms share: the DEM input, error translation and sink writing."""

import functools
from contextlib import contextmanager
from pathlib import Path
from typing import ClassVar

from osgeo import gdal
from qgis.core import (
    QgsProcessing,
    QgsProcessingAlgorithm,
    QgsProcessingException,
    QgsProcessingOutputLayerDefinition,
    QgsProcessingParameterBand,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterRasterLayer,
    QgsProviderRegistry,
)
from qgis.PyQt.QtCore import QCoreApplication
from qgis.PyQt.QtGui import QIcon

from ..core.errors import Cancelled, InternalError, OutputError
from ..core.gpkg import check_layer_name
from ..core.install import missing_note
from ..core.outputs import OutputSet, output_error, refuse_overlapping_outputs
from ..core.tiles.workers import terminate_as_cancel
from .compat import PARAMETER_ADVANCED
from .help import reference_url
from .layer_output import PROVIDER_URI, WKB_TYPES, LayerOutput, destination_value, geopackage_destination, output_file
from .raster import dem_grid, unreadable_raster_file

ICONS = Path(__file__).resolve().parent.parent / "resources" / "icons"


class DemAlgorithm(QgsProcessingAlgorithm):
    """Base of the algorithms that read one band of a DEM raster layer.

    Subclasses set ``ICON`` (a file in resources/icons) and implement the usual
    ``QgsProcessingAlgorithm`` methods; ``initAlgorithm`` declares every parameter and output
    with its one-sentence help (:meth:`add`, :meth:`add_output`, :meth:`add_dem_parameters`,
    :meth:`add_layer_output`), from which :mod:`.help` makes ``shortHelpString`` and the
    reference page that ``helpUrl`` points to.
    """

    INPUT = "INPUT"
    BAND = "BAND"
    ICON = "dem_simplifier.svg"
    # The run's OutputSet inside outputs_removed_on_failure, None elsewhere.
    outputs = None
    # The run's feedback while processAlgorithm runs, None elsewhere.
    _feedback = None

    def __init_subclass__(cls, **kwargs):
        """Every algorithm's ``processAlgorithm`` takes SIGTERM as a cancel (:func:`_sigterm_cancels`)."""
        super().__init_subclass__(**kwargs)
        if "processAlgorithm" in cls.__dict__:
            cls.processAlgorithm = _sigterm_cancels(cls.__dict__["processAlgorithm"])

    def __init__(self):
        super().__init__()
        # The help of each result (number, string) output, by name: QgsProcessingOutputDefinition has none.
        self.output_help = {}

    def tr(self, string):
        return QCoreApplication.translate("DemSimplifier", string)

    def createInstance(self):
        return type(self)()

    def group(self):
        return self.tr("Terrain")

    def groupId(self):
        return "terrain"

    def icon(self):
        return QIcon(self.svgIconPath())

    def svgIconPath(self):
        return str(ICONS / self.ICON)

    def helpUrl(self):
        return reference_url(self.name())

    def add(self, parameter, help, advanced=False):
        """Declare ``parameter`` with ``help``, its one sentence (written to follow its label and a
        colon) in the help panel, its tooltip and its reference page; ``advanced`` files it under
        the dialog's advanced parameters."""
        parameter.setHelp(help)
        if advanced:
            parameter.setFlags(parameter.flags() | PARAMETER_ADVANCED)
        self.addParameter(parameter)

    def add_output(self, output, help):
        """Declare the result ``output`` (a ``QgsProcessingOutputNumber``, say) with its one-sentence help."""
        self.output_help[output.name()] = help
        self.addOutput(output)

    def add_choice(self, name, description, choices, help, advanced=False, default=None, optional=False):
        """Declare the enum ``name`` of ``choices``, core's ``(key, label)`` pairs: the dialog lists
        the labels, translated, and the default is the choice whose key is ``default`` (the first
        when None).  An ``optional`` enum takes its default where a model or a call leaves it out
        (a choice added after models were saved)."""
        options = [self.tr(label) for _, label in choices]
        index = 0 if default is None else [key for key, _ in choices].index(default)
        enum = QgsProcessingParameterEnum(name, description, options=options, defaultValue=index, optional=optional)
        self.add(enum, help, advanced)

    def parameter_choice(self, parameters, name, choices, context):
        """The key of ``choices`` (as :meth:`add_choice` declared them) that the enum ``name`` chose."""
        return choices[self.parameterAsEnum(parameters, name, context)][0]

    def optional_number(self, parameters, name, context):
        """The optional number ``name``, None when it is left empty, whatever ``parameterAsDouble``
        makes of a missing optional number on this QGIS version."""
        value = parameters.get(name)
        if value is None or (isinstance(value, str) and not value.strip()):
            return None
        return self.parameterAsDouble(parameters, name, context)

    def add_dem_parameters(self, help=None):
        """Declare the DEM (``help`` says what it is for, when not the DEM to work on) and its band."""
        self.add(
            QgsProcessingParameterRasterLayer(self.INPUT, self.tr("DEM")),
            help
            or self.tr(
                "the elevation raster; it must be north-up (warp a rotated or sheared raster first), and "
                "the layer's nodata settings (source and user nodata) are honoured."
            ),
        )
        self.add(
            QgsProcessingParameterBand(self.BAND, self.tr("Elevation band"), 1, self.INPUT),
            self.tr("the band holding the elevations."),
        )

    def add_layer_output(self, name, description, source_type, help, optional=False):
        """Declare a feature sink written to a file (a GeoPackage by default), never to a
        memory layer, so that even a temporary result survives the session."""
        sink = QgsProcessingParameterFeatureSink(
            name, description, source_type, optional=optional, createByDefault=not optional
        )
        sink.setSupportsNonFileBasedOutput(False)
        self.add(sink, help)

    def destination_project(self, parameters, name, context):
        """The project that the file output ``name`` is loaded into on completion, or None.

        The algorithm dialog passes a ``QgsProcessingOutputLayerDefinition`` whose
        ``destinationProject`` is set only when "Open output file after running algorithm" is
        checked; a plain value (``processing.run``, ``qgis_process``, a model) goes to the
        context's project, if it has one.
        """
        value = parameters.get(name)
        if isinstance(value, QgsProcessingOutputLayerDefinition):
            return value.destinationProject
        return context.project()

    def dem_layer_and_grid(self, parameters, context):
        """The INPUT layer and its BAND as a core ``DemGrid``, read before any output exists."""
        layer = self.parameterAsRasterLayer(parameters, self.INPUT, context)
        if layer is None:
            raise QgsProcessingException(self.invalidRasterError(parameters, self.INPUT))
        with self.core_errors():
            return layer, dem_grid(layer, self.parameterAsInt(parameters, self.BAND, context))

    @contextmanager
    def core_errors(self):
        """Turn the core's exceptions (:mod:`..core.errors`) into ``QgsProcessingException`` for
        the user: the one place where they are translated.

        A cancel says that nothing was written.  An ``InputError`` or ``OutputError`` message
        names the problem and what to do about it, as do the ``ValueError`` of the plugin's own
        checks of layers and fields; an ``InternalError`` adds that it is a bug to report.
        """
        try:
            yield
        except Cancelled:
            raise QgsProcessingException(self.tr("Cancelled: no output was written.")) from None
        except (InternalError, ValueError) as error:
            message = str(error).rstrip(".")
            message = f"{message[:1].upper()}{message[1:]}."
            if not isinstance(error, InternalError):
                raise QgsProcessingException(message) from None
            bug = self.tr(
                "This is a bug in DEM Simplifier, not a problem with the input: report it with the data that shows it."
            )
            raise QgsProcessingException(f"{message} {bug}") from error

    def log_patches(self, stats, n_patches, feedback):
        """Say what the partition method at DEM scale found and kept (``stats`` of its
        ``PatchTin``, ``n_patches`` kept as polygons)."""
        feedback.pushInfo(
            self.tr(
                "Partition: {} pieces, {} planar patches of which {} kept as polygons ({} corners, {} cells); "
                "the rest refined; {} vertices before merging corners."
            ).format(
                stats["pieces"],
                stats["large_patches"],
                n_patches,
                stats["patch_corners"],
                stats["patch_cells"],
                stats["refined_vertices"],
            )
        )
        if "patches_refined_instead" in stats:
            feedback.pushInfo(
                self.tr(
                    "Automatic: {} patches were left to the refinement, where it measured fewer vertices "
                    "than their corners."
                ).format(stats["patches_refined_instead"])
            )

    def checkParameterValues(self, parameters, context):
        """Refuse, before the run, a raster file GDAL cannot read (QGIS would say "not found"),
        and an output that would overwrite an input or another output."""
        for definition in self.parameterDefinitions():
            if definition.type() == "raster" and not definition.isDestination():
                problem = unreadable_raster_file(parameters.get(definition.name()))
                if problem is not None:
                    return False, problem
        try:
            refuse_overlapping_outputs(self._input_files(parameters, context), self._output_files(parameters, context))
        except OutputError as error:
            return False, f"{str(error)[:1].upper()}{str(error)[1:]}."
        return super().checkParameterValues(parameters, context)

    def prepareAlgorithm(self, parameters, context, feedback):
        """The same refusal for a caller that runs the algorithm without checking its parameters."""
        with self.core_errors():
            refuse_overlapping_outputs(self._input_files(parameters, context), self._output_files(parameters, context))
        return True

    def _input_files(self, parameters, context):
        """``(file, layer or None, description)`` of every input read from a file."""
        files = []
        for definition in self.parameterDefinitions():
            if definition.isDestination() or parameters.get(definition.name()) in (None, ""):
                continue
            kind, name = definition.type(), definition.name()
            if kind == "file":
                files.append((self.parameterAsFile(parameters, name, context), None, definition.description()))
                continue
            if kind == "raster":
                layers = [self.parameterAsRasterLayer(parameters, name, context)]
            elif kind in ("source", "vector"):
                layers = [self.parameterAsVectorLayer(parameters, name, context)]
            elif kind in ("layer", "mesh"):
                layers = [self.parameterAsLayer(parameters, name, context)]
            elif kind == "multilayer":
                layers = self.parameterAsLayerList(parameters, name, context)
            else:
                continue
            for layer in filter(None, layers):
                parts = QgsProviderRegistry.instance().decodeUri(layer.providerType(), layer.source())
                if parts.get("path"):
                    files.append((parts["path"], parts.get("layerName") or None, definition.description()))
        return files

    def _output_files(self, parameters, context):
        """``(file, layer or None, description)`` of every output the user sent to a file: the
        layer when it is added to a GeoPackage, None when the whole file is written."""
        files = []
        for definition in self.destinationParameterDefinitions():
            value = destination_value(parameters.get(definition.name()), context)
            if value in (None, QgsProcessing.TEMPORARY_OUTPUT):
                continue  # a temporary output is a new file
            target = geopackage_destination(definition, value, context) if definition.type() == "sink" else None
            if target is not None:
                if not target.replace_file:
                    check_layer_name(target.layer)
                files.append((target.path, None if target.replace_file else target.layer, definition.description()))
            elif not PROVIDER_URI.match(value):
                extension = definition.defaultFileExtension() if hasattr(definition, "defaultFileExtension") else ""
                if extension and not Path(value).suffix:
                    value = f"{value}.{extension}"  # as parameterAsOutputLayer completes it
                files.append((value, None, definition.description()))
        return files

    @contextmanager
    def outputs_removed_on_failure(self):
        """Write the outputs of the block as one: each is staged beside its destination and all
        are moved into place when the block succeeds (:class:`..core.outputs.OutputSet`); if it
        fails or is cancelled, every destination keeps what it held; a cancel (or a SIGTERM) that
        came after the block's last poll still publishes nothing.  Output errors (a missing
        folder, a full disk, another run writing the file) become ``QgsProcessingException``.

        Outputs that are not files (a PostGIS table, say) cannot be staged: they are removed on
        failure instead.
        """
        self.outputs = OutputSet()
        self._written = []
        try:
            with self.core_errors():
                try:
                    with self.outputs:
                        yield
                        if self._feedback is not None and self._feedback.isCanceled():
                            raise Cancelled()
                except OSError as error:
                    raise output_error(error.filename or self.tr("an output"), error) from None
        except BaseException:
            for destination, existed in reversed(self._written):
                _remove_output(destination, existed)
            raise
        finally:
            self.outputs, self._written = None, []

    def staged_path(self, path, check=None, companions=()):
        """Where to write the file output ``path`` inside :meth:`outputs_removed_on_failure`: a
        temporary moved to ``path`` with the run's other outputs (``check`` and ``companions`` as
        for :meth:`..core.outputs.OutputSet.stage`)."""
        with self.core_errors():
            return self.outputs.stage(path, check, companions)

    def remove_on_failure(self, destination, existed):
        """Have :meth:`outputs_removed_on_failure` remove the output ``destination`` (a sink's
        destination id) if the run fails: an output it cannot stage, such as a PostGIS table; its
        layer only when its file ``existed`` before the run."""
        self._written.append((destination, existed))

    def write_sink(self, parameters, name, context, fields, wkb_type, crs, features, count, feedback, style=None):
        """Write ``features`` (``count`` of them) to the feature sink ``name``, with the default
        style ``style`` (a file in resources/styles) (:class:`.layer_output.LayerOutput`).

        Returns the sink's destination id, or None for an optional sink the user did not ask for.
        Call it inside :meth:`outputs_removed_on_failure`.
        """
        with LayerOutput(self, parameters, name, context, fields, wkb_type, crs, style, features_only=True) as output:
            output.add_features(features, count, feedback)
        return output.destination_id

    def write_layer(self, parameters, name, context, rows, crs, feedback, style=None):
        """Write the :class:`.features.LayerRows` ``rows`` to the layer output ``name``: straight
        into the GeoPackage when the destination is one, else through the feature sink, with the
        same content and the default style ``style`` (a file in resources/styles) either way
        (:class:`.layer_output.LayerOutput`).

        Returns the destination id, or None for an optional output the user did not ask for;
        the written layer is registered to load on completion as the sink would register it.
        Call it inside :meth:`outputs_removed_on_failure`.
        """
        with LayerOutput(self, parameters, name, context, rows.fields, WKB_TYPES[rows.geometry], crs, style) as output:
            output.add(rows, feedback)
        return output.destination_id

    # The optional packages already said missing in this QGIS session, shared by every algorithm.
    packages_said_missing: ClassVar[set[str]] = set()

    def say_missing_package(self, name, feedback):
        """Log, once per QGIS session, the one line saying that the optional package ``name`` is
        missing and where to install it (:func:`..core.install.missing_note`)."""
        if name not in DemAlgorithm.packages_said_missing:
            DemAlgorithm.packages_said_missing.add(name)
            feedback.pushInfo(missing_note(name))


def _sigterm_cancels(process):
    """``process``, an algorithm's ``processAlgorithm``, with SIGTERM turned into a cancel of its
    feedback while it runs (in the main thread, as in qgis_process): the run stops at its next
    poll, removes its staged outputs and fails with "Cancelled", instead of dying with its outputs
    half written.  The previous handler is restored when it returns."""

    @functools.wraps(process)
    def process_algorithm(self, parameters, context, feedback):
        if feedback is None:
            return process(self, parameters, context, feedback)
        with terminate_as_cancel(feedback.cancel):
            self._feedback = feedback
            try:
                return process(self, parameters, context, feedback)
            finally:
                self._feedback = None

    return process_algorithm


def _remove_output(destination, existed):
    """Remove an output: its layer from a file that existed before, else the whole file.

    ``destination`` is a sink's destination id, a file path possibly with ``|layername=``, or the
    path of a file the algorithm wrote itself; ids of memory layers match no file and are left
    alone (they are discarded with the context).
    """
    path = output_file(destination)
    if not path.is_file():
        return
    layer = destination.partition("|layername=")[2]
    gdal.PushErrorHandler("CPLQuietErrorHandler")
    try:
        dataset = gdal.OpenEx(str(path), gdal.OF_UPDATE)
    except RuntimeError:  # GDAL exceptions are on
        dataset = None
    finally:
        gdal.PopErrorHandler()
    if dataset is None:  # not a GDAL dataset, e.g. an HTML report
        path.unlink()
        return
    if existed and layer:
        names = [dataset.GetLayer(i).GetName() for i in range(dataset.GetLayerCount())]
        if layer in names:
            dataset.DeleteLayer(names.index(layer))
        return
    # The driver removes every file of the dataset (a shapefile's .shx, .dbf, .prj…).
    driver = dataset.GetDriver()
    dataset = None
    driver.Delete(str(path))
