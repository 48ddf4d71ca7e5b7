# The README's two commands: `make reproduce` and `make test`.
# Both create .venv from environment.lock when it is missing or older than the lock or this file.
SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-from-lock
UV := $(PYTHON) -m uv
PYTEST_WORKERS ?= 2

KERNEL_NAME := nao-fusion
KERNEL_DISPLAY := Python 3 (nao-fusion)
KERNEL := $(VENV)/share/jupyter/kernels/$(KERNEL_NAME)/kernel.json
LAB_CONFIG := $(VENV)/etc/jupyter/labconfig/page_config.json
LAB_PORT ?= 8888

.PHONY: venv quick-data test unit notebooks browser lint format reproduce bench lock clean-venv system-deps lab

venv: $(STAMP) $(KERNEL) $(LAB_CONFIG)

# open3d needs libusb-1.0 at import time (Debian package libusb-1.0-0); the browser test drives
# Debian's chromium (never a downloaded build); the find-the-ball demo speaks with the espeak-ng
# program (Debian package espeak-ng).
system-deps:
	@if ! ldconfig -p | grep -q 'libusb-1.0.so.0'; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing libusb-1.0-0 (needed by open3d)"; \
	    (apt-get install -y -q libusb-1.0-0 || (apt-get update -q && apt-get install -y -q libusb-1.0-0)) >/dev/null; \
	  else \
	    echo "error: open3d needs the system library libusb-1.0 (Debian/Ubuntu: sudo apt-get install libusb-1.0-0)." >&2; \
	    exit 1; \
	  fi; \
	fi
	@if ! command -v chromium >/dev/null; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing chromium (the browser test drives it headless)"; \
	    (apt-get install -y -q chromium || (apt-get update -q && apt-get install -y -q chromium)) >/dev/null; \
	  else \
	    echo "warning: chromium is not installed (Debian/Ubuntu: sudo apt-get install chromium); tests/test_browser.py will skip." >&2; \
	  fi; \
	fi
	@if ! command -v espeak-ng >/dev/null; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing espeak-ng (speech synthesis of the find-the-ball demo)"; \
	    (apt-get install -y -q espeak-ng || (apt-get update -q && apt-get install -y -q espeak-ng)) >/dev/null; \
	  else \
	    echo "error: the find-the-ball demo needs espeak-ng (Debian/Ubuntu: sudo apt-get install espeak-ng)." >&2; \
	    exit 1; \
	  fi; \
	fi

# Bytecode is compiled once, here: where PYTHONDONTWRITEBYTECODE is set (as on the machines
# this project runs on) Python never caches it, and every process (test workers, Dask workers,
# kernels) compiled pandas and the rest again (measured: `import pandas` 4.8 s -> 1.4 s, a
# two-worker Dask cluster 8.6 s -> 3.8 s). The package's own modules too; a module edited
# later is compiled in memory, as before.
$(STAMP): environment.lock pyproject.toml Makefile | system-deps
	@$(PYTHON) -m uv --version >/dev/null 2>&1 || $(PYTHON) -m pip install -q uv
	$(UV) venv -q --allow-existing --python $(PYTHON) $(VENV)
	$(UV) pip sync -q --require-hashes --compile-bytecode --python $(PY) environment.lock
	$(UV) pip install -q --python $(PY) --no-deps -e .
	$(PY) -m compileall -q -j 0 nao_fusion >/dev/null
	@touch $(STAMP)

# The kernel every notebook declares (metadata.kernelspec): this venv's Python, registered inside
# the venv (--sys-prefix), so that JupyterLab, papermill and nbmake started from .venv find it.
$(KERNEL): $(STAMP)
	$(PY) -m ipykernel install --sys-prefix --name $(KERNEL_NAME) --display-name "$(KERNEL_DISPLAY)" >/dev/null
	@touch $@

# JupyterLab's "Build Recommended" dialog comes from an old extension that open3d's dash installs;
# nothing here needs a lab build, so the venv's lab config turns the check off.
$(LAB_CONFIG): $(STAMP)
	@mkdir -p $(dir $@)
	@printf '{\n  "buildAvailable": false,\n  "buildCheck": false\n}\n' > $@

# JupyterLab from .venv on the notebooks; --allow-root only when run as root.
lab: venv
	$(VENV)/bin/jupyter lab --notebook-dir=notebooks --port=$(LAB_PORT) --no-browser \
	  --MappingKernelManager.default_kernel_name=$(KERNEL_NAME) \
	  $$(if [ "$$(id -u)" = 0 ]; then echo --allow-root; fi)

lint: venv
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check -q .
	$(VENV)/bin/lint-imports --no-cache

format: venv
	$(VENV)/bin/ruff format .

# The quick datasets several tests read, built (or verified) once before pytest spreads the
# tests over workers, so that two workers never build the same dataset at once.
quick-data: venv
	$(VENV)/bin/nao-fusion data build balls_quick
	$(VENV)/bin/nao-fusion data build objects_quick

unit: quick-data
	$(PY) -m pytest -n $(PYTEST_WORKERS) --doctest-modules nao_fusion tests --ignore=tests/test_browser.py

# JupyterLab in headless Chromium (tests/test_browser.py): one server and one browser, so not
# spread over pytest workers.
browser: quick-data
	$(PY) -m pytest tests/test_browser.py

notebooks: venv
	NAO_FUSION_QUICK=1 NAO_FUSION_BATCH=1 $(PY) -m pytest -n $(PYTEST_WORKERS) --nbmake --nbmake-timeout=1200 notebooks

# One pytest session for all three: the browser tests (an xdist group, so they share one worker,
# one server and one browser) mostly wait on JupyterLab and Chromium, and the other worker runs
# unit tests and notebooks meanwhile (docs/design.md §4.54). The notebooks, the longest single
# tests, are named first, so that xdist hands them out first and none is left running alone at
# the end. The quick-mode variables reach the unit tests too, which set or clear them
# themselves where they matter.
test: lint quick-data
	NAO_FUSION_QUICK=1 NAO_FUSION_BATCH=1 $(PY) -m pytest -n $(PYTEST_WORKERS) --dist loadgroup \
	  --doctest-modules --nbmake --nbmake-timeout=1200 notebooks nao_fusion tests

reproduce: venv
	$(VENV)/bin/nao-fusion reproduce

# pyfuzzylite (GPL-3) is a benchmark peer only: installed outside .venv, never a dependency.
GPL_BENCH := .bench-gpl

$(GPL_BENCH)/.installed: benchmarks/requirements-gpl.txt | venv
	$(UV) pip install -q --python $(PY) --no-deps --require-hashes --target $(GPL_BENCH) \
	  -r benchmarks/requirements-gpl.txt
	@touch $@

bench: venv $(GPL_BENCH)/.installed
	PYTHONPATH=$(GPL_BENCH) $(VENV)/bin/nao-fusion bench

# Regenerate the hashed lock after editing pyproject.toml.
# rfc3987-syntax (and lark, which only it needs) is left out: jsonschema's format-nongpl extra
# pulls it in, and it builds 39 Earley parsers when imported, ~4 s in every process that
# imports nbformat or jupyter_events (each pytest process, through nbmake; papermill;
# JupyterLab). jsonschema skips the iri checks without it, and no schema installed in .venv
# uses them (docs/design.md §4.51).
lock:
	$(UV) pip compile pyproject.toml --extra test --extra bench --generate-hashes \
	  --python-version 3.11 --no-emit-package rfc3987-syntax --no-emit-package lark \
	  -o environment.lock

clean-venv:
	rm -rf $(VENV)
