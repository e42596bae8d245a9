"""The dialog of the optional packages (Plugins ▸ DEM Simplifier ▸ Optional packages…).

It lists :data:`..core.install.OPTIONAL_PACKAGES` with what each is for and whether QGIS's
Python has it, and installs a missing one with pip in a QGIS task, so that the GUI stays
responsive and the task can be cancelled from QGIS's task bar too; pip's output is shown as it
comes.  A package installed while QGIS runs is imported after QGIS restarts, which the dialog
says.
"""

import functools
import importlib

from qgis.core import QgsApplication, QgsTask
from qgis.PyQt.QtCore import QCoreApplication, Qt, pyqtSignal
from qgis.PyQt.QtGui import QFontDatabase
from qgis.PyQt.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QGridLayout,
    QLabel,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
)

from ..core.install import DIALOG_ACTION, OPTIONAL_PACKAGES, PLUGIN_MENU, install_packages, is_installed, qgis_python

# Milliseconds to wait for pip to stop when the plugin unloads during an install.
STOP_WAIT_MS = 10000
# The dialog's width, and its height once pip's output shows, in pixels.
WIDTH, HEIGHT_WITH_OUTPUT = 680, 460


def tr(string):
    return QCoreApplication.translate("DemSimplifier", string)


class InstallTask(QgsTask):
    """pip installing one :class:`..core.install.OptionalPackage`, its output sent line by line.

    After the run, ``outcome`` is the :class:`..core.install.InstallResult`, or ``error`` says
    why installing was not possible.
    """

    lineReceived = pyqtSignal(str)

    def __init__(self, package, python):
        super().__init__(tr("Installing {}").format(package.name))
        self.package, self.python = package, python
        self.outcome = self.error = None

    def run(self):
        try:
            self.outcome = install_packages(
                [self.package.requirement], self.python, on_line=self.lineReceived.emit, is_cancelled=self.isCanceled
            )
        except ValueError as error:
            self.error = str(error)
            return False
        return self.outcome.succeeded


class PackageDialog(QDialog):
    """The optional packages, their state, and an Install button for each missing one.

    Parameters
    ----------
    parent : QWidget, optional
    python : str, optional
        The interpreter to install into; QGIS's own (:func:`..core.install.qgis_python`) by default.
    packages : sequence of OptionalPackage
    """

    def __init__(self, parent=None, python=None, packages=OPTIONAL_PACKAGES):
        super().__init__(parent)
        self.setWindowTitle(tr("{} — {}").format(PLUGIN_MENU, DIALOG_ACTION.rstrip("…")))
        self.packages = packages
        self.task = None
        self.installed_now = set()  # installed by this dialog: importable once QGIS restarts
        try:
            self.python = qgis_python() if python is None else python
            where = tr("Install puts them into {}, the Python that QGIS runs.").format(self.python)
        except ValueError as error:
            self.python = None
            where = f"{str(error)[:1].upper()}{str(error)[1:]}."

        about = tr("DEM Simplifier works without these packages; each makes something faster or possible.")
        intro = QLabel(f"{about} {where}")
        intro.setWordWrap(True)
        intro.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        grid = QGridLayout()
        self.state_labels, self.install_buttons = {}, {}
        for row, package in enumerate(packages):
            name = QLabel(f"<b>{package.name}</b>")
            purpose = QLabel(package.purpose)
            purpose.setWordWrap(True)
            state = QLabel()
            button = QPushButton(tr("Install"))
            button.setAutoDefault(False)  # Enter installs nothing
            button.clicked.connect(functools.partial(self.install, package))
            grid.addWidget(name, row, 0, Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
            grid.addWidget(purpose, row, 1, Qt.AlignmentFlag.AlignTop)
            grid.addWidget(state, row, 2, Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
            grid.addWidget(button, row, 3, Qt.AlignmentFlag.AlignTop)
            self.state_labels[package.name], self.install_buttons[package.name] = state, button
        grid.setColumnStretch(1, 1)
        self.output = QPlainTextEdit()
        self.output.setReadOnly(True)
        self.output.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        self.output.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        self.output.hide()  # until an install starts
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        self.cancel_button = self.buttons.addButton(tr("Cancel install"), QDialogButtonBox.ButtonRole.ActionRole)
        self.cancel_button.clicked.connect(self.cancel_install)
        self.buttons.rejected.connect(self.reject)

        layout = QVBoxLayout(self)
        layout.addWidget(intro)
        layout.addLayout(grid)
        layout.addWidget(self.output, 100)
        layout.addWidget(self.status)
        layout.addStretch(1)  # takes the output's room while it is hidden
        layout.addWidget(self.buttons)
        self.resize(WIDTH, self.sizeHint().height())
        self.refresh()

    def installing(self):
        """Whether an install runs."""
        return self.task is not None

    def refresh(self):
        """Show each package's state, and the buttons that apply now."""
        importlib.invalidate_caches()  # a package installed since into a folder already on sys.path
        for package in self.packages:
            installed = is_installed(package)
            if installed:
                state = tr("installed")
            elif package.name in self.installed_now:
                state = tr("installed: restart QGIS to use it")
            else:
                state = tr("not installed")
            self.state_labels[package.name].setText(state)
            button = self.install_buttons[package.name]
            button.setVisible(not installed and package.name not in self.installed_now)
            button.setEnabled(self.python is not None and not self.installing())
        self.cancel_button.setVisible(self.installing())
        self.buttons.button(QDialogButtonBox.StandardButton.Close).setEnabled(not self.installing())

    def install(self, package):
        """Install ``package`` with pip in a QGIS task."""
        self.output.clear()
        self.output.show()
        self.resize(self.width(), max(self.height(), HEIGHT_WITH_OUTPUT))
        self.status.setText(tr("Installing {}…").format(package.name))
        self.task = InstallTask(package, self.python)
        self.task.lineReceived.connect(self.output.appendPlainText)
        self.task.taskCompleted.connect(self._finished)
        self.task.taskTerminated.connect(self._finished)
        QgsApplication.taskManager().addTask(self.task)
        self.refresh()

    def cancel_install(self):
        if self.installing():
            self.status.setText(tr("Cancelling the install of {}…").format(self.task.package.name))
            self.task.cancel()

    def reject(self):
        """Escape and the window's close button cancel a running install instead of closing."""
        if self.installing():
            self.cancel_install()
        else:
            super().reject()

    def stop(self):
        """Cancel a running install and wait for pip to stop: the plugin unloads."""
        if self.installing():
            self.task.cancel()
            self.task.waitForFinished(STOP_WAIT_MS)

    def _finished(self):
        task, self.task = self.task, None
        name = task.package.name
        if task.error is not None:
            self.status.setText(f"{task.error[:1].upper()}{task.error[1:]}.")
        elif task.outcome is not None and task.outcome.succeeded:
            self.installed_now.add(name)
            self.status.setText(tr("{} is installed: restart QGIS to use it.").format(name))
        elif task.isCanceled():  # perhaps before pip started
            self.status.setText(tr("The install of {} was cancelled.").format(name))
        else:
            self.status.setText(tr("pip could not install {}: its output above says why.").format(name))
        self.refresh()
