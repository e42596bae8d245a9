"""How to install an optional pip package into the Python that QGIS runs, on each system."""


def install_hint(package):
    """Instructions, one sentence per system, for installing the pip package ``package`` where
    QGIS's Python finds it."""
    return (
        f"install the Python package {package} into the Python that QGIS runs, then restart QGIS: "
        f"on Windows, in the OSGeo4W Shell: python -m pip install {package}; "
        f"on macOS: /Applications/QGIS.app/Contents/MacOS/bin/python3 -m pip install {package} "
        "(QGIS-LTR.app for the long-term release); "
        "on Debian or Ubuntu with QGIS from the distribution: "
        f"python3 -m pip install --user --break-system-packages {package}; "
        f"elsewhere: pip install {package} in QGIS's Python"
    )
