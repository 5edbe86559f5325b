# Two entry points (README): `make repro` and `make test`.
SHELL := /bin/bash
# resolved now, before PATH gains .venv/bin (override with `make PY=/path/to/python3.11`)
PYTHON := $(or $(PY),$(shell command -v python3.11 || command -v python3))
VENV := .venv
BIN := $(abspath $(VENV))/bin
STAMP := $(VENV)/.dyngrasp-installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
# stage commands (papermill, python) run from the venv
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: repro test venv lock clean-venv

venv: $(STAMP)

# Rebuilt whenever the lock or the package metadata changes (stale venv).
$(STAMP): environment.lock pyproject.toml
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11) and sys.version_info >= (3, 11, 5), "dyngrasp needs CPython 3.11.5 or newer 3.11 (the lock has packages requiring it), found " + sys.version + "; pass make PY=/path/to/python3.11"' 
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r environment.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (dyngrasp)" >/dev/null
	$(BIN)/python -m pip check
	touch $(STAMP)

repro: $(STAMP)
	$(BIN)/dvc repro

test: $(STAMP)
	$(BIN)/python -m pytest

# Regenerate environment.lock from requirements.in (see README).
lock:
	$(PYTHON) -m venv /tmp/dyngrasp-lockenv
	/tmp/dyngrasp-lockenv/bin/pip install --quiet pip-tools
	/tmp/dyngrasp-lockenv/bin/pip-compile --generate-hashes --allow-unsafe --strip-extras \
	  --no-emit-index-url --no-emit-find-links -o environment.lock requirements.in

clean-venv:
	rm -rf $(VENV)
