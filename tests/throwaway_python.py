"""A throwaway Python to install packages into, and a tiny wheel to install, with no network.

The installer tests of the core and of the plugin's dialog share these.
"""

import base64
import hashlib
import subprocess
import sys
import zipfile
from pathlib import Path

# The tiny package's module: what importing it in the throwaway Python prints.
TINY_ANSWER = "42"


def make_venv(directory, with_pip=True, system_site_packages=False):
    """A virtual environment in ``directory``, made by this Python (``python -m venv``, pip from
    its bundled wheel), seeing the base Python's packages if ``system_site_packages``; returns the
    path of its interpreter."""
    command = [sys.executable, "-m", "venv", str(directory)]
    command += [] if with_pip else ["--without-pip"]
    command += ["--system-site-packages"] if system_site_packages else []
    subprocess.run(command, check=True, capture_output=True, timeout=300)
    python = Path(directory) / ("Scripts/python.exe" if sys.platform == "win32" else "bin/python")
    assert python.is_file(), f"python -m venv made no interpreter at {python}"
    return python


def make_wheel(directory, name, version="1.0"):
    """Write the wheel of a one-module pure-Python package ``name`` into ``directory``, by hand
    (a zip with the module and its dist-info); returns its path."""
    dist_info = f"{name}-{version}.dist-info"
    files = {
        f"{name}.py": f"ANSWER = {TINY_ANSWER}\n",
        f"{dist_info}/METADATA": f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n",
        f"{dist_info}/WHEEL": (
            "Wheel-Version: 1.0\nGenerator: dem-simplifier-tests\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
        ),
    }
    record = [f"{path},sha256={_digest(text)},{len(text.encode())}" for path, text in files.items()]
    files[f"{dist_info}/RECORD"] = "\n".join([*record, f"{dist_info}/RECORD,,"]) + "\n"
    wheel = Path(directory) / f"{name}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as archive:
        for path, text in files.items():
            archive.writestr(path, text)
    return wheel


def imports_in(python, module):
    """What ``import module; print(module.ANSWER)`` prints in the interpreter ``python``, or None
    when the import fails."""
    completed = subprocess.run(
        [str(python), "-c", f"import {module}; print({module}.ANSWER)"], capture_output=True, text=True, timeout=60
    )
    return completed.stdout.strip() if completed.returncode == 0 else None


def _digest(text):
    """The RECORD hash of ``text``: urlsafe base64 of its SHA-256, unpadded."""
    return base64.urlsafe_b64encode(hashlib.sha256(text.encode()).digest()).rstrip(b"=").decode()
