"""Installing the optional packages: QGIS's interpreter and the pip command on each system, and
real installs into a throwaway virtual environment from a wheel made here (no network)."""

import os
import sys
from pathlib import Path

import pytest
from throwaway_python import TINY_ANSWER, imports_in, make_venv, make_wheel

from dem_simplifier.core import install
from dem_simplifier.core.install import (
    DIALOG_PATH,
    OPTIONAL_PACKAGES,
    Interpreter,
    inspect_interpreter,
    install_command,
    install_packages,
    is_installed,
    missing_note,
    optional_package,
    pip_command,
    qgis_python,
)

VERSIONED = "python{}.{}".format(*sys.version_info[:2])
TINY = "dem_simplifier_tiny"


@pytest.fixture(scope="module")
def venv_python(tmp_path_factory):
    return make_venv(tmp_path_factory.mktemp("venv") / "venv")


@pytest.fixture
def offline(monkeypatch):
    """pip run from here never reaches an index."""
    monkeypatch.setenv("PIP_NO_INDEX", "1")


def touch(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.touch()
    return path


def as_qgis(monkeypatch, platform, executable, prefix, exec_prefix=None):
    """This Python as QGIS's embedded one on ``platform``: its sys attributes set."""
    monkeypatch.setattr(sys, "platform", platform)
    monkeypatch.setattr(sys, "executable", str(executable))
    monkeypatch.setattr(sys, "prefix", str(prefix))
    monkeypatch.setattr(sys, "exec_prefix", str(exec_prefix or prefix))


@pytest.mark.parametrize("name", ["python.exe", "python3.exe"])
def test_on_windows_the_interpreter_is_beside_qgis_python_library(tmp_path, monkeypatch, name):
    osgeo4w = tmp_path / "OSGeo4W"
    python = touch(osgeo4w / "apps" / "Python312" / name)
    touch(osgeo4w / "bin" / "python.exe")  # OSGeo4W's wrapper: not the one beside QGIS's library
    as_qgis(monkeypatch, "win32", osgeo4w / "bin" / "qgis-bin.exe", osgeo4w / "apps" / "Python312")
    assert qgis_python() == str(python)


def test_on_macos_the_interpreter_is_in_the_app_bundle(tmp_path, monkeypatch):
    contents = tmp_path / "QGIS.app" / "Contents"
    python = touch(contents / "MacOS" / "bin" / "python3")
    prefix = contents / "Frameworks" / "Python.framework" / "Versions" / "Current"
    as_qgis(monkeypatch, "darwin", contents / "MacOS" / "QGIS", prefix)
    assert qgis_python() == str(python)
    prefixed = touch(prefix / "bin" / "python3")
    assert qgis_python() == str(prefixed), "sys.prefix's interpreter comes first"


def test_on_linux_the_interpreter_of_qgis_python_version_comes_first(tmp_path, monkeypatch):
    prefix = tmp_path / "usr"
    touch(prefix / "bin" / "python3")
    versioned = touch(prefix / "bin" / VERSIONED)
    as_qgis(monkeypatch, "linux", prefix / "bin" / "qgis.bin", prefix)
    assert qgis_python() == str(versioned)


@pytest.mark.parametrize("platform, name", [("linux", "python3"), ("win32", "python.exe"), ("darwin", VERSIONED)])
def test_an_interpreter_running_the_core_is_its_own_answer(tmp_path, monkeypatch, platform, name):
    python = touch(tmp_path / "env" / "bin" / name)
    as_qgis(monkeypatch, platform, python, tmp_path / "env")
    assert qgis_python() == str(python)


def test_a_python_found_on_the_path_outside_qgis_prefix_is_not_taken(tmp_path, monkeypatch):
    # Embedded in QGIS on Linux, sys.executable is the first python3 on the PATH, e.g. a pyenv shim.
    prefix = tmp_path / "usr"
    versioned = touch(prefix / "bin" / VERSIONED)
    as_qgis(monkeypatch, "linux", touch(tmp_path / ".pyenv" / "shims" / "python3"), prefix)
    assert qgis_python() == str(versioned)


def test_a_venv_interpreter_links_outside_its_prefix_and_is_taken(tmp_path, monkeypatch):
    base = touch(tmp_path / "usr" / "bin" / VERSIONED)
    python = tmp_path / "venv" / "bin" / "python"
    python.parent.mkdir(parents=True)
    python.symlink_to(base)
    as_qgis(monkeypatch, "linux", python, tmp_path / "venv")
    assert qgis_python() == str(python)


def test_no_interpreter_found_says_where_it_looked(tmp_path, monkeypatch):
    as_qgis(monkeypatch, "darwin", tmp_path / "QGIS.app" / "Contents" / "MacOS" / "QGIS", tmp_path / "prefix")
    with pytest.raises(ValueError, match="cannot find the Python interpreter QGIS runs on") as raised:
        qgis_python()
    assert str(tmp_path / "QGIS.app" / "Contents" / "MacOS" / "bin" / "python3") in str(raised.value)
    assert "by hand" in str(raised.value)


@pytest.mark.parametrize(
    "in_venv, externally_managed, options",
    [
        (True, False, []),
        (True, True, []),  # PEP 668: the marker does not apply inside a virtual environment
        (False, False, ["--user"]),
        (False, True, ["--user", "--break-system-packages"]),  # Debian 12's /usr/bin/python3
    ],
    ids=["venv", "venv of a managed Python", "own Python", "externally managed"],
)
def test_the_pip_command_suits_the_interpreter(in_venv, externally_managed, options):
    interpreter = Interpreter("/opt/python", sys.version_info[:2], in_venv, externally_managed, True)
    assert pip_command(["numba", "clarabel"], interpreter) == [
        "/opt/python",
        "-m",
        "pip",
        "install",
        *options,
        "numba",
        "clarabel",
    ]


def test_an_interpreter_without_pip_says_how_to_get_it(tmp_path):
    python = make_venv(tmp_path / "bare", with_pip=False)
    interpreter = inspect_interpreter(str(python))
    assert not interpreter.has_pip and interpreter.in_venv
    with pytest.raises(ValueError, match="has no pip: install pip for it.*ensurepip"):
        install_command(["numba"], str(python))


def test_an_interpreter_that_does_not_run_is_refused(tmp_path):
    with pytest.raises(ValueError, match="cannot run the Python interpreter"):
        install_command(["numba"], str(tmp_path / "no-python"))


def test_another_python_version_is_refused(monkeypatch):
    other = (sys.version_info[0], sys.version_info[1] + 1)
    monkeypatch.setattr(install, "inspect_interpreter", lambda python: Interpreter(python, other, True, False, True))
    with pytest.raises(ValueError, match=r"is Python {}\.{}, but QGIS runs Python".format(*other)):
        install_command(["numba"], "/opt/python")


@pytest.mark.skipif(
    not Path(f"/usr/lib/{VERSIONED}/EXTERNALLY-MANAGED").is_file() or not os.access("/usr/bin/python3", os.X_OK),
    reason="no externally managed system Python of this version (Debian 12 and later have one)",
)
def test_the_externally_managed_system_python():
    interpreter = inspect_interpreter("/usr/bin/python3")
    assert interpreter.externally_managed and not interpreter.in_venv
    if interpreter.has_pip:
        command = install_command(["numba"], "/usr/bin/python3")
        assert command[3:] == ["install", "--user", "--break-system-packages", "numba"]


def test_a_venv_reports_itself(venv_python):
    interpreter = inspect_interpreter(str(venv_python))
    assert interpreter == Interpreter(str(venv_python), sys.version_info[:2], True, False, True)
    assert install_command(["numba"], str(venv_python)) == [str(venv_python), "-m", "pip", "install", "numba"]


def test_a_real_install_streams_pip_output_and_the_package_imports(venv_python, tmp_path, offline):
    wheel = make_wheel(tmp_path, TINY)
    streamed = []
    result = install_packages([str(wheel)], python=str(venv_python), on_line=streamed.append)

    assert result.succeeded and not result.cancelled, "\n".join(result.log)
    assert list(result.log) == streamed
    assert result.command == (str(venv_python), "-m", "pip", "install", str(wheel))
    assert result.log[0].startswith(str(venv_python)) and str(wheel) in result.log[0]
    assert any(f"Successfully installed {TINY.replace('_', '-')}-1.0" in line for line in result.log)
    assert imports_in(venv_python, TINY) == TINY_ANSWER
    assert imports_in(sys.executable, TINY) is None, "only the target Python got it"


def test_a_failed_install_returns_failure_with_pip_output(venv_python, offline):
    missing = "dem-simplifier-no-such-package"
    result = install_packages([missing], python=str(venv_python))
    assert not result.succeeded and not result.cancelled
    errors = [line for line in result.log[1:] if line.startswith("ERROR")]
    assert errors and any(missing in line for line in errors), "\n".join(result.log)


def test_a_cancelled_install_stops_pip_and_fails(venv_python, tmp_path, offline):
    wheel = make_wheel(tmp_path, "dem_simplifier_cancelled")
    result = install_packages([str(wheel)], python=str(venv_python), is_cancelled=lambda: True)
    assert result.cancelled and not result.succeeded
    assert result.log[-1] == "Cancelled: pip was stopped."
    assert imports_in(venv_python, "dem_simplifier_cancelled") is None


def test_each_package_is_declared_once_with_what_it_is_for():
    names = [package.name for package in OPTIONAL_PACKAGES]
    assert names == ["numba", "clarabel", "dask"]
    assert optional_package("dask").requirement == "dask[distributed]"
    assert optional_package("dask").module == "distributed"
    with pytest.raises(ValueError, match="no optional package is called 'numpy': choose one of numba, clarabel, dask"):
        optional_package("numpy")


def test_installed_is_looked_up_without_importing(monkeypatch):
    clarabel = optional_package("clarabel")
    monkeypatch.delitem(sys.modules, "clarabel", raising=False)
    assert is_installed(clarabel) == (install.importlib.util.find_spec("clarabel") is not None)
    assert "clarabel" not in sys.modules, "looked up, not imported"
    monkeypatch.setitem(sys.modules, "clarabel", None)  # as if it were not installed
    assert not is_installed(clarabel)


def test_the_missing_note_is_one_line_pointing_to_the_dialog_and_naming_pip():
    for package in OPTIONAL_PACKAGES:
        note = missing_note(package.name)
        assert "\n" not in note
        assert note.startswith(f"{package.name} is not installed: {package.without}; {DIALOG_PATH} installs it")
    assert 'pip install "dask[distributed]"' in missing_note("dask")
    assert "pip install numba" in missing_note("numba")


def test_the_missing_cone_solver_points_to_the_dialog_and_names_pip(monkeypatch):
    from dem_simplifier.core.realism.socp import ConeSolverMissing, cone_solver

    monkeypatch.setitem(sys.modules, "clarabel", None)  # import clarabel now raises ImportError
    with pytest.raises(ConeSolverMissing, match="smallest surface area needs the cone solver Clarabel") as raised:
        cone_solver("smallest surface area")
    message = str(raised.value)
    assert f"{DIALOG_PATH} installs it" in message and "pip install clarabel" in message
    assert message.endswith("The other objectives work without it")
