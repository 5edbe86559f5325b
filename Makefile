# Two entry points (README): `make repro` and `make test`.
SHELL := /bin/bash
# resolved now, before PATH gains .venv/bin (override with `make PY=/path/to/python3.11`)
PYTHON := $(or $(PY),$(shell command -v python3.11 || command -v python3))
VENV := .venv
BIN := $(abspath $(VENV))/bin
STAMP := $(VENV)/.dyngrasp-installed
# the docs extra (environment-docs.lock), for `test` and `docs`
DOCS_STAMP := $(VENV)/.dyngrasp-docs-installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
# stage commands (papermill, python) run from the venv
export PATH := $(abspath $(VENV))/bin:$(PATH)

# `make repro PROFILE=smoke|paper` runs that profile in runs/<name>/ (README "Profiles")
PROFILE ?= default
# PyTorch's CPU wheels (torch==2.13.0+cpu) live on PyTorch's own index, next to PyPI. It is added
# only when it answers within 5 s, so an install where it cannot be reached neither waits on it
# nor fails (a local wheel folder in pip's configuration then provides the wheel).
TORCH_INDEX := https://download.pytorch.org/whl/cpu
TORCH_INDEX_OK = $(shell timeout 6 $(PYTHON) -c 'import urllib.request as u; u.urlopen("$(TORCH_INDEX)/", timeout=5)' >/dev/null 2>&1 && echo yes)
PIP_INDEX = $(if $(TORCH_INDEX_OK),--extra-index-url $(TORCH_INDEX),)

.PHONY: repro test venv gpu lock clean-venv docs check check-rerun publish-data pull-data repro-from-data

venv: $(STAMP)

# Rebuilt whenever the lock or the package metadata changes (stale venv).
$(STAMP): environment.lock pyproject.toml
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11) and sys.version_info >= (3, 11, 5), "dyngrasp needs CPython 3.11.5 or newer 3.11 (the lock has packages requiring it), found " + sys.version + "; pass make PY=/path/to/python3.11"' 
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps $(PIP_INDEX) -r environment.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (dyngrasp)" >/dev/null
	$(BIN)/python -m pip check
	touch $(STAMP)

repro: $(STAMP)
ifeq ($(PROFILE),default)
	$(BIN)/dvc repro
else
	$(BIN)/python -m dyngrasp.config.profiles run $(PROFILE)
endif

test: $(STAMP) $(DOCS_STAMP)
	$(BIN)/python -m pytest

# The book (README "The book"): RESULTS.md and the executed reports as HTML in docs/_build/html, with
# Sphinx, myst-nb and the book theme from environment-docs.lock (hashes) installed into the same venv
# (DOCS_STAMP is defined above, before `test` names it).
$(DOCS_STAMP): $(STAMP) environment-docs.lock
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r environment-docs.lock
	$(BIN)/python -m pip check
	touch $(DOCS_STAMP)
docs: $(DOCS_STAMP)
	$(BIN)/python docs/book/build.py

# A re-run elsewhere against the committed numbers, claim by claim (README "Reproducibility"):
# `make check RUN=<folder with metrics/, timings/, dvc.lock>`; exits 1 if a claim is different.
check: $(STAMP)
	@test -n "$(RUN)" || { echo "make check needs RUN=<folder of another run: its metrics/, timings/ and dvc.lock>"; exit 2; }
	$(BIN)/python -m dyngrasp.review.compare $(RUN) $(if $(BASE),--base $(BASE))
# the published re-run of one commit on two machines (RESULTS.md, "Across machines")
check-rerun: $(STAMP)
	$(BIN)/python -m dyngrasp.review.compare reruns/amd-epyc-2026-12-17/rerun --base reruns/amd-epyc-2026-12-17/committed

# The datasets as a DVC remote (README "Reproducibility"): a release pushes every cached output to a
# folder (published as an archive beside the release); a reviewer unpacks it anywhere and pulls from it.
DATA_REMOTE ?= ../dyngrasp-data
publish-data: $(STAMP)
	$(BIN)/dvc remote add --local --force release $(abspath $(DATA_REMOTE))
	$(BIN)/dvc push -r release
pull-data: $(STAMP)
	@test -d "$(DATA_REMOTE)" || { echo "no data remote at $(DATA_REMOTE): unpack the release's data archive there or pass DATA_REMOTE=<folder>"; exit 2; }
	$(BIN)/dvc remote add --local --force release $(abspath $(DATA_REMOTE))
	$(BIN)/dvc pull -r release
# the committed datasets, then training, evaluation, Q1, twin and figures recomputed from them
repro-from-data: pull-data
	$(BIN)/dvc repro --force --no-run-cache --downstream train_gsnn train_dgqnn

# The optional gpu extra (dyngrasp.sim.episode.mjwarp): MuJoCo Warp with hashes, into the same venv. Neither
# `make repro` nor `make test` needs it; with it, tests/test_gpu.py runs instead of skipping.
GPU_STAMP := $(VENV)/.dyngrasp-gpu-installed
gpu: $(GPU_STAMP)
$(GPU_STAMP): $(STAMP) environment-gpu.lock
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r environment-gpu.lock
	$(BIN)/python -m pip check
	touch $(GPU_STAMP)

# Regenerate environment.lock from requirements.in (see README).
lock:
	$(PYTHON) -m venv /tmp/dyngrasp-lockenv
	/tmp/dyngrasp-lockenv/bin/pip install --quiet pip-tools
	/tmp/dyngrasp-lockenv/bin/pip-compile --generate-hashes --allow-unsafe --strip-extras \
	  $(PIP_INDEX) --no-emit-index-url --no-emit-find-links -o environment.lock requirements.in

clean-venv:
	rm -rf $(VENV)
