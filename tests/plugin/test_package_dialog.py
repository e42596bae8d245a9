"""The optional packages' dialog, its menu entry, and the run log's one line about a missing package."""

import sys
import time

import pytest
from throwaway_python import TINY_ANSWER, imports_in, make_venv, make_wheel

import dem_simplifier
from dem_simplifier.core.install import (
    DIALOG_ACTION,
    DIALOG_PATH,
    OPTIONAL_PACKAGES,
    OptionalPackage,
    is_installed,
    missing_note,
    qgis_python,
)

TINY = "dem_simplifier_tiny_dialog"
# A guard against a hung install, not a timing requirement.
INSTALL_DEADLINE_SECONDS = 300


@pytest.fixture(scope="module")
def venv_python(tmp_path_factory):
    return str(make_venv(tmp_path_factory.mktemp("venv") / "venv"))


@pytest.fixture
def offline(monkeypatch):
    """pip run from here never reaches an index."""
    monkeypatch.setenv("PIP_NO_INDEX", "1")


def tiny_package(requirement):
    return OptionalPackage("tiny", requirement, TINY, "a one-module package made by the test", "nothing changes")


def open_dialog(**arguments):
    from dem_simplifier.plugin.package_dialog import PackageDialog

    dialog = PackageDialog(**arguments)
    dialog.show()
    return dialog


def wait_for_install(qgis_app, dialog):
    deadline = time.monotonic() + INSTALL_DEADLINE_SECONDS
    while dialog.installing():
        assert time.monotonic() < deadline, "the install did not end"
        qgis_app.processEvents()
        time.sleep(0.01)


def shown(widget, dialog):
    return widget.isVisibleTo(dialog)


def test_the_dialog_lists_the_three_packages_with_their_state(qgis_app, monkeypatch):
    from qgis.PyQt.QtWidgets import QLabel

    monkeypatch.setitem(sys.modules, "clarabel", None)  # as if it were not installed
    dialog = open_dialog()
    texts = [label.text() for label in dialog.findChildren(QLabel)]
    assert any(qgis_python() in text for text in texts), "it says which Python it installs into"
    for package in OPTIONAL_PACKAGES:
        assert f"<b>{package.name}</b>" in texts and package.purpose in texts
        installed = is_installed(package)
        assert dialog.state_labels[package.name].text() == ("installed" if installed else "not installed")
        button = dialog.install_buttons[package.name]
        assert shown(button, dialog) == (not installed)
        assert button.isEnabled()
    assert dialog.state_labels["clarabel"].text() == "not installed"
    assert not shown(dialog.output, dialog) and not shown(dialog.cancel_button, dialog)
    dialog.close()


def test_without_an_interpreter_the_dialog_says_why_and_installs_nothing(qgis_app, monkeypatch):
    from qgis.PyQt.QtWidgets import QLabel

    from dem_simplifier.plugin import package_dialog

    def no_python():
        raise ValueError("cannot find the Python interpreter QGIS runs on")

    monkeypatch.setattr(package_dialog, "qgis_python", no_python)
    monkeypatch.setitem(sys.modules, "clarabel", None)
    dialog = open_dialog()
    texts = [label.text() for label in dialog.findChildren(QLabel)]
    assert any("Cannot find the Python interpreter QGIS runs on." in text for text in texts)
    assert not dialog.install_buttons["clarabel"].isEnabled()
    dialog.close()


def test_install_runs_in_a_task_into_the_given_python_and_says_to_restart(qgis_app, venv_python, tmp_path, offline):
    from qgis.PyQt.QtWidgets import QDialogButtonBox

    dialog = open_dialog(python=venv_python, packages=(tiny_package(str(make_wheel(tmp_path, TINY))),))
    button = dialog.install_buttons["tiny"]
    assert dialog.state_labels["tiny"].text() == "not installed" and shown(button, dialog)

    button.click()
    assert dialog.installing(), "the install runs in the background; the dialog answers meanwhile"
    assert not button.isEnabled() and shown(dialog.cancel_button, dialog)
    assert not dialog.buttons.button(QDialogButtonBox.StandardButton.Close).isEnabled()
    dialog.reject()  # Escape: cancels, never closes while pip runs
    wait_for_install(qgis_app, dialog)
    assert dialog.isVisible()
    assert dialog.status.text() == "The install of tiny was cancelled."
    assert imports_in(venv_python, TINY) is None

    button.click()
    wait_for_install(qgis_app, dialog)
    output = dialog.output.toPlainText()
    assert dialog.status.text() == "tiny is installed: restart QGIS to use it.", output
    assert output.startswith(venv_python) and "Successfully installed" in output
    assert dialog.state_labels["tiny"].text() == "installed: restart QGIS to use it"
    assert not shown(button, dialog) and not shown(dialog.cancel_button, dialog)
    assert imports_in(venv_python, TINY) == TINY_ANSWER
    dialog.reject()
    assert not dialog.isVisible()


def test_a_failed_install_says_so_with_pip_output(qgis_app, venv_python, offline):
    dialog = open_dialog(python=venv_python, packages=(tiny_package("dem-simplifier-no-such-package"),))
    dialog.install_buttons["tiny"].click()
    wait_for_install(qgis_app, dialog)
    assert dialog.status.text() == "pip could not install tiny: its output above says why."
    assert "ERROR" in dialog.output.toPlainText() and "dem-simplifier-no-such-package" in dialog.output.toPlainText()
    assert dialog.state_labels["tiny"].text() == "not installed" and dialog.install_buttons["tiny"].isEnabled()
    dialog.close()


def test_the_plugin_menu_opens_the_dialog_and_unload_removes_it(unregistered_provider, qgis_iface, monkeypatch):
    from dem_simplifier.plugin.dem_simplifier_plugin import MENU

    added, removed = [], []
    monkeypatch.setattr(qgis_iface, "addPluginToMenu", lambda menu, action: added.append((menu, action)))
    monkeypatch.setattr(qgis_iface, "removePluginMenu", lambda menu, action: removed.append((menu, action)))
    plugin = dem_simplifier.classFactory(qgis_iface)
    plugin.initGui()
    [(menu, action)] = added
    assert menu == MENU and menu.replace("&", "") == DIALOG_PATH.split(" ▸ ")[1]
    assert action.text() == DIALOG_ACTION == DIALOG_PATH.split(" ▸ ")[2]

    action.trigger()
    dialog = plugin.package_dialog
    assert dialog is not None and dialog.isVisible()
    assert set(dialog.state_labels) == {package.name for package in OPTIONAL_PACKAGES}
    action.trigger()
    assert plugin.package_dialog is dialog, "one dialog, brought to the front"

    plugin.unload()
    assert removed == [(MENU, action)]
    assert plugin.package_dialog is None and plugin.package_action is None


def test_without_a_gui_there_is_no_menu(unregistered_provider):
    plugin = dem_simplifier.classFactory(None)
    plugin.initGui()  # as a caller that does not know it runs headless
    assert plugin.package_action is None and plugin.provider is not None
    plugin.unload()
    assert plugin.provider is None


def test_a_missing_numba_is_said_once_per_session_in_one_line(
    run, make_geotiff, tmp_path, recording_feedback, monkeypatch
):
    import numpy as np

    from dem_simplifier.plugin import simplify_dem
    from dem_simplifier.plugin.algorithm import DemAlgorithm

    monkeypatch.setattr(simplify_dem, "NUMBA_AVAILABLE", False)
    monkeypatch.setattr(DemAlgorithm, "packages_said_missing", set())  # a fresh session
    rows, columns = np.mgrid[0:12, 0:15]
    dem = make_geotiff("dem.tif", np.sin(rows / 3.0) * 10 + columns)
    for output in ("first.gpkg", "second.gpkg"):
        parameters = {"INPUT": str(dem), "BAND": 1, "TOLERANCE": 0.5, "OUTPUT": str(tmp_path / output)}
        run("demsimplifier:simplifydem", parameters, feedback=recording_feedback)
    notes = [info for info in recording_feedback.infos if "not installed" in info]
    assert notes == [missing_note("numba")]
    assert DIALOG_PATH in notes[0] and "\n" not in notes[0]
