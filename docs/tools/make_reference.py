"""Rewrite the generated block of every reference page from the declarations: ``make docs``.

Usage: ``python docs/tools/make_reference.py [FOLDER]`` (default docs/algorithms).

Each algorithm of the provider, and each shipped model, has a page FOLDER/<name>.md (a model's
name in lower case, "_" for spaces): hand-written prose around one block between the markers of
:mod:`plugin.help`, which holds the tables of the parameters and outputs, generated from the
declarations in plugin/ (a model's from its .model3 file).  Only that block is rewritten; a page
that does not exist yet is created with its title and the block, for its prose to be written.
"""

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

REPO = Path(__file__).resolve().parents[2]
FOLDER = REPO / "docs" / "algorithms"


def main(folder):
    package = Path(tempfile.mkdtemp(prefix="dem_simplifier_docs_"))
    (package / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    sys.path.insert(0, str(package))

    from qgis.analysis import QgsNativeAlgorithms
    from qgis.core import QgsApplication

    app = QgsApplication([], False)
    app.initQgis()
    try:
        from dem_simplifier.plugin.help import page_name, rewrite_reference
        from dem_simplifier.plugin.provider import DemSimplifierProvider

        registry = QgsApplication.processingRegistry()
        registry.addProvider(QgsNativeAlgorithms())  # the models' other steps
        registry.addProvider(DemSimplifierProvider())
        for algorithm in registry.providerById("demsimplifier").algorithms():
            path = folder / page_name(algorithm.name())
            page = path.read_text(encoding="utf-8") if path.exists() else new_page(algorithm)
            rewritten = rewrite_reference(page, algorithm)
            if rewritten != page:
                path.write_text(rewritten, encoding="utf-8")
                print(f"written: {path}")
    finally:
        app.exitQgis()


def new_page(algorithm):
    """A page of the title and an empty generated block, for an algorithm that has none yet."""
    from dem_simplifier.plugin.help import GENERATED_END, GENERATED_START

    return f"# {algorithm.displayName()} (`{algorithm.id()}`)\n\n{GENERATED_START}\n{GENERATED_END}\n"


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else FOLDER)
