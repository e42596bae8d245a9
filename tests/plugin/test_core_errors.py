"""The one place the core's exceptions become the message Processing shows (``core_errors``)."""

import pytest

from dem_simplifier.core.errors import Cancelled, InputError, InternalError, OutputError


@pytest.fixture
def algorithm(qgis_app):
    from dem_simplifier.plugin.sample_dem import SampleDemAlgorithm

    return SampleDemAlgorithm()


def shown(algorithm, error):
    """The message of the QgsProcessingException that ``error`` becomes inside ``core_errors``."""
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException) as raised:
        with algorithm.core_errors():
            raise error
    return str(raised.value)


@pytest.mark.parametrize("kind", [InputError, OutputError, ValueError])
def test_input_and_output_errors_show_their_message_as_a_sentence(algorithm, kind):
    message = shown(algorithm, kind("the stride is a whole number of cells >= 1, got 0."))
    assert message == "The stride is a whole number of cells >= 1, got 0."


def test_a_cancel_says_nothing_was_written(algorithm):
    assert shown(algorithm, Cancelled()) == "Cancelled: no output was written."


def test_an_internal_error_is_shown_as_a_bug_to_report(algorithm):
    message = shown(algorithm, InternalError("internal error: greedy insertion did not converge"))
    assert message.startswith("Internal error: greedy insertion did not converge. ")
    assert "bug in DEM Simplifier" in message and "report it" in message


def test_other_exceptions_pass_through(algorithm):
    with pytest.raises(KeyError):
        with algorithm.core_errors():
            raise KeyError("not the core's")
