# trajgen: two commands on a fresh machine.
#   make demo   - a simulated Panda grasps and lifts a can, then one whole episode
#                 (detect, code, trajectory, tracks, both verdicts, record, video)
#   make test   - lint, type check and the test suite (make test-fast: without the slow tier)
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-fast lint bench clean venv

$(STAMP): requirements.lock requirements-nodeps.lock pyproject.toml scripts/system-deps.sh
	./scripts/system-deps.sh
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q pip==26.3
	$(BIN)/pip install -q -r requirements.lock
	$(BIN)/pip install -q --no-deps -r requirements-nodeps.lock
	$(BIN)/pip install -q --no-deps --no-build-isolation -e .
	touch $(STAMP)

venv: $(STAMP)

DEMO_TASK ?= place_apple_in_bowl

demo: $(STAMP)
	$(BIN)/trajgen demo --out out
	$(BIN)/trajgen run --task $(DEMO_TASK) --record out

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy

# Two workers that take tests from each other's queue when idle (the suite's episodes differ
# in length); -ra (pyproject's addopts) lists every skip with its reason.
PYTEST := $(BIN)/pytest -n 2 -q --dist worksteal

test: lint
	$(PYTEST)

test-fast: $(STAMP)
	$(PYTEST) -m "not slow"

bench: $(STAMP)
	for b in benchmarks/*.py; do $(BIN)/python $$b --json; done

clean:
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache
