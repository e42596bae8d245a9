SHELL := bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := help

# Local overrides of the variables below, e.g. `DEMO_TOLERANCE = 5` (not committed).
-include .localconfig.mk

#
# Configure
#

PLUGIN_NAME = dem_simplifier
VERSION := $(shell sed -n 's/^version=//p' metadata.txt)

# Debian 12 is the reference platform: QGIS's Python is the system one, and its qgis_process
# wrapper is broken, so the real binary is called.
SYSTEM_PYTHON ?= /usr/bin/python3
QGIS_PROCESS ?= qgis_process.bin
VENV ?= .venv
PYTHON ?= $(VENV)/bin/python
SUDO ?= $(if $(filter 0,$(shell id -u)),,sudo)

APT_PACKAGES ?= qgis python3-qgis qgis-providers gdal-bin python3-gdal python3-scipy python3-numpy \
	python3-matplotlib fonts-dejavu-core python3-pytest python3-venv python3-pip python3-setuptools
# The Debian packages are installed when the system Python cannot import one of these modules.
SYSTEM_MODULES ?= qgis.core,osgeo.gdal,numpy,scipy,matplotlib,pytest,ensurepip,setuptools
# pip-only packages of the venv (test tools; dask.distributed, for tiled runs on Dask; clarabel, the realism
# cone solver; numba, the ε-TIN's compiled loops; hypothesis, the property tests; trimesh, the independent
# reader of the 3D exports), as package:module pairs.
TEST_PIP_PACKAGES ?= pytest-qgis:pytest_qgis dask[distributed]:distributed clarabel:clarabel numba:numba hypothesis:hypothesis \
	trimesh:trimesh
BENCH_PIP_PACKAGES ?= pydelatin:pydelatin pymartini:pymartini
# The linters, at exact versions: a new release brings new rules, and CI would fail on code that
# did not change. pip keeps them at these versions (a no-op when they are).
LINT_PIP_PACKAGES ?= ruff==0.17.8 mypy==2.5.0
# Debian packages of the benchmarks' peers, as package:command pairs (installed when a command is missing).
BENCH_APT_PACKAGES ?= saga:saga_cmd grass-core:grass
# Debian packages of the tests beside QGIS's, as package:command pairs: chromium, the browser the CesiumJS
# client runs in headless, and npm, which installs the npm packages below.
TEST_APT_PACKAGES ?= chromium:chromium npm:npm
# npm packages of the tests, each at an exact version in its own folder under $(BUILD_DIR), as
# folder:package@version: CesiumJS, the terrain client that loads the terrain tiles' pyramid; the Khronos
# glTF Validator, which checks the .glb exports.
TEST_NPM_PACKAGES ?= cesium:cesium@1.148.0 gltf-validator:gltf-validator@2.0.0-dev.3.10

BUILD_DIR ?= build
DIST_DIR ?= dist
PYTEST_ARGS ?= -q

DEMO_DEM ?= resources/sample_dem/landlab_srtm_frontrange_CO.tif
DEMO_TOLERANCE ?= 10
DEMO_OUTPUT ?= $(BUILD_DIR)/demo_tin.gpkg

export QT_QPA_PLATFORM ?= offscreen

.PHONY: help deps bench-deps demo lint test test-nightly package wheel bench screenshots clean

help:
	@echo "make deps         install what is missing: Debian packages, $(VENV) and its test and lint tools"
	@echo "make demo         simplify $(DEMO_DEM) with qgis_process, ε = $(DEMO_TOLERANCE)"
	@echo "make lint         ruff (rules and format) over the tree, mypy over core/"
	@echo "make test         run the whole test suite"
	@echo "make test-nightly the property tests and the fault injections at nightly size"
	@echo "make package      build $(PACKAGE_ZIP) for the QGIS plugin repository"
	@echo "make wheel        build $(WHEEL), the library and the dem-simplifier command for pip"
	@echo "make screenshots  render the README's pictures into resources/doc with QGIS (and CesiumJS), headless"
	@echo "make docs         rewrite the parameter tables of docs/algorithms from the algorithms' declarations"
	@echo "make bench        measure every subsystem side by side with its peers (BENCHES=$(BENCHES))"

#
# Set-up: each step runs only when what it provides is missing
#

# pip_install(package:module ...): pip-install each package whose module the venv cannot import.
define pip_install
@for spec in $(1); do \
		$(PYTHON) -c "import $${spec#*:}" 2>/dev/null || $(PYTHON) -m pip install --quiet "$${spec%%:*}"; \
	done
endef

# apt_install(package:command ...): apt-get install the Debian packages whose command is missing.
define apt_install
@missing=""; for spec in $(1); do \
		command -v "$${spec#*:}" >/dev/null || missing="$$missing $${spec%%:*}"; \
	done; \
	if [ -n "$$missing" ]; then \
		echo "Installing Debian packages:$$missing"; \
		$(SUDO) apt-get update; \
		$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; \
	fi
endef

# npm_install(folder:package@version ...): npm-install each package into $(BUILD_DIR)/<folder> unless
# that version is there.
define npm_install
@for spec in $(1); do \
		folder="$(BUILD_DIR)/$${spec%%:*}"; package="$${spec#*:}"; \
		installed=$$(node -p "require('./$$folder/node_modules/$${package%@*}/package.json').version" 2>/dev/null || true); \
		[ "$$installed" = "$${package##*@}" ] || { echo "Installing npm's $$package into $$folder"; \
			mkdir -p "$$folder" && npm install --silent --no-audit --no-fund --no-save --prefix "$$folder" "$$package"; }; \
	done
endef

deps:
	@if ! $(SYSTEM_PYTHON) -c 'import $(SYSTEM_MODULES)' 2>/dev/null || ! command -v $(QGIS_PROCESS) >/dev/null; then \
		echo "Installing Debian packages: $(APT_PACKAGES)"; \
		$(SUDO) apt-get update; \
		$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $(APT_PACKAGES); \
	fi
	@[ -x $(PYTHON) ] || $(SYSTEM_PYTHON) -m venv --system-site-packages $(VENV)
	$(call pip_install,$(TEST_PIP_PACKAGES))
	@$(PYTHON) -m pip install --quiet --disable-pip-version-check $(LINT_PIP_PACKAGES)
	$(call apt_install,$(TEST_APT_PACKAGES))
	$(call npm_install,$(TEST_NPM_PACKAGES))

bench-deps: deps
	$(call pip_install,$(BENCH_PIP_PACKAGES))
	$(call apt_install,$(BENCH_APT_PACKAGES))

#
# Demo: the checkout as plugin $(PLUGIN_NAME) in a throwaway QGIS profile, run headless
#

demo: deps
	@profile=$$(mktemp -d); trap 'rm -rf "$$profile"' EXIT; \
	mkdir -p "$$profile/plugins" $(BUILD_DIR); \
	ln -s "$(CURDIR)" "$$profile/plugins/$(PLUGIN_NAME)"; \
	export QGIS_CUSTOM_CONFIG_PATH="$$profile/config" QGIS_PLUGINPATH="$$profile/plugins" GDAL_PAM_ENABLED=NO; \
	$(QGIS_PROCESS) plugins enable $(PLUGIN_NAME) > $(BUILD_DIR)/demo.log 2>&1 || { cat $(BUILD_DIR)/demo.log; exit 1; }; \
	rm -f $(DEMO_OUTPUT); \
	echo "qgis_process run demsimplifier:simplifydem on $(DEMO_DEM), ε = $(DEMO_TOLERANCE)"; \
	started=$$(date +%s.%N); \
	$(QGIS_PROCESS) run demsimplifier:simplifydem --json -- \
		INPUT=$(abspath $(DEMO_DEM)) BAND=1 TOLERANCE=$(DEMO_TOLERANCE) OUTPUT=$(abspath $(DEMO_OUTPUT)) \
		> $(BUILD_DIR)/demo.json 2> $(BUILD_DIR)/demo.log || { cat $(BUILD_DIR)/demo.log; exit 1; }; \
	finished=$$(date +%s.%N); \
	$(SYSTEM_PYTHON) -c 'import json, sys; \
		r = json.load(open(sys.argv[1]))["results"]; \
		print("vertices:  %d" % r["VERTEX_COUNT"]); \
		print("triangles: %d" % r["TRIANGLE_COUNT"]); \
		print("max error: %g (tolerance %s)" % (r["MAX_ERROR"], sys.argv[2])); \
		print("seconds:   %.1f (whole qgis_process run)" % (float(sys.argv[4]) - float(sys.argv[3]))); \
		print("written:   %s" % r["OUTPUT"])' \
		$(BUILD_DIR)/demo.json $(DEMO_TOLERANCE) $$started $$finished

#
# Lint: ruff's rules and format over the tree, mypy over core/ (settings in pyproject.toml)
#

lint: deps
	$(PYTHON) -m ruff check .
	$(PYTHON) -m ruff format --check .
	$(PYTHON) -m mypy

#
# Tests
#

test: deps
	$(PYTHON) -m pytest $(PYTEST_ARGS) tests

# The property tests with 1000 fresh examples per method and nodata mode (about 6 minutes), and a
# fault-injection soak of 200 kills, SIGTERMs and full disks (about 10 minutes).
test-nightly: deps
	DEM_SIMPLIFIER_HYPOTHESIS=nightly $(PYTHON) -m pytest $(PYTEST_ARGS) tests/core/tin/test_properties.py
	DEM_SIMPLIFIER_FAULTS=200 $(PYTHON) -m pytest $(PYTEST_ARGS) tests/plugin/test_fault_injection.py

#
# Packaging: the zip the QGIS plugin repository accepts
#

# Hand-written, not qgis-plugin-ci: that tool stops when metadata.txt lacks `repository` or
# `tracker` (values only the maintainers can give), zips `git archive` of a plugin folder (here the
# checkout itself, tests and all) as <name>.<version>.zip, and edits metadata.txt in place, then
# undoes that with `git reset --hard` or `git checkout -- .` on a working tree several people share.
# The files are those git tracks (`git ls-files`), so untracked ones (numba caches, .aux.xml
# statistics, editor backups) never get in; their working-tree content is what the tests ran.
PACKAGE_FILES = metadata.txt __init__.py LICENSE README.md CHANGELOG.md plugin core resources
# Documentation stays out, apart from README.md: resources/doc holds the README's pictures.
PACKAGE_EXCLUDES = resources/doc **/__pycache__/** **/*.pyc **/*.nbi **/*.nbc **/.* **/*.aux.xml

PACKAGE_ZIP = $(DIST_DIR)/$(PLUGIN_NAME)-$(VERSION).zip

package:
	@rm -rf $(BUILD_DIR)/package && mkdir -p $(BUILD_DIR)/package/$(PLUGIN_NAME) $(DIST_DIR)
	@git ls-files -z -- $(PACKAGE_FILES) $(foreach pattern,$(PACKAGE_EXCLUDES),':(exclude,glob)$(pattern)') \
		| xargs -0 cp --parents -t $(BUILD_DIR)/package/$(PLUGIN_NAME)
	@rm -f $(PACKAGE_ZIP) && $(SYSTEM_PYTHON) -c 'import os, shutil, sys, zipfile; \
		shutil.make_archive(sys.argv[1][:-len(".zip")], "zip", sys.argv[2], sys.argv[3]); \
		print("%s: %d files, %d KiB" % (sys.argv[1], \
			sum(not name.endswith("/") for name in zipfile.ZipFile(sys.argv[1]).namelist()), \
			os.path.getsize(sys.argv[1]) // 1024))' \
		$(PACKAGE_ZIP) $(BUILD_DIR)/package $(PLUGIN_NAME)

#
# Packaging: the wheel of the library (package dem_simplifier: the root's __init__.py and core/)
#

# Built by the system's setuptools, offline, from a copy of the tracked files that pyproject.toml
# takes, as the plugin's zip is: in the checkout, setuptools would leave an egg-info beside the
# code and pack whatever earlier builds left in build/lib, deleted modules included.
WHEEL_FILES = pyproject.toml __init__.py README.md LICENSE core resources/styles
WHEEL = $(DIST_DIR)/$(PLUGIN_NAME)-$(VERSION)-py3-none-any.whl

wheel:
	@rm -rf $(BUILD_DIR)/wheel && mkdir -p $(BUILD_DIR)/wheel $(DIST_DIR)
	@git ls-files -z -- $(WHEEL_FILES) | xargs -0 cp --parents -t $(BUILD_DIR)/wheel
	@rm -f $(WHEEL) && $(SYSTEM_PYTHON) -m pip wheel --quiet --disable-pip-version-check --no-index --no-deps \
		--no-build-isolation --wheel-dir $(DIST_DIR) $(BUILD_DIR)/wheel
	@[ -f $(WHEEL) ] || { echo "no $(WHEEL): pyproject.toml's version is not metadata.txt's, $(VERSION)" >&2; exit 1; }
	@echo $(WHEEL)

#
# Documentation pictures: every algorithm's result (resources/doc/result_<algorithm>.png) opened
# with its stored default style, the README's two maps and the dialog; QGIS renders them
# offscreen, at fixed sizes, extents and fonts. The terrain tiles in CesiumJS (terrain_tiles.png)
# are the browser test's screenshot, written there when DEM_SIMPLIFIER_CESIUM_SCREENSHOT says so
#

screenshots: deps
	$(PYTHON) docs/tools/make_screenshots.py resources/doc
	DEM_SIMPLIFIER_CESIUM_SCREENSHOT=resources/doc/terrain_tiles.png \
		$(PYTHON) -m pytest $(PYTEST_ARGS) -p no:cacheprovider tests/plugin/test_cesium_client.py

#
# Documentation: the tables of docs/algorithms/<name>.md, generated from the declarations in plugin/
#

.PHONY: docs

# Rewrites only each page's block between its "generated" markers; the prose around it is kept.
docs: deps
	$(PYTHON) docs/tools/make_reference.py docs/algorithms

#
# Benchmark (a measurement, never a test)
#

# Each bench/bench_<name>.py measures one subsystem and writes build/bench_<name>.md;
# `make bench BENCHES=tin` runs a subset, `BENCH_ARGS=--quick` passes options to each script.
# The long ones run only when named (huge: a 50 000² raster, about an hour and 11 GB of disk).
LONG_BENCHES = huge
BENCHES ?= $(filter-out $(LONG_BENCHES),$(patsubst bench/bench_%.py,%,$(wildcard bench/bench_*.py)))
BENCH_ARGS ?=

bench: bench-deps
	@for name in $(BENCHES); do \
		echo "== make bench: $$name"; \
		$(PYTHON) bench/bench_$$name.py $(BENCH_ARGS) || exit $$?; \
	done

clean:
	rm -rf $(BUILD_DIR) $(DIST_DIR)
