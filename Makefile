# trajgen: two commands on a fresh machine.
#   make demo   - a simulated Panda grasps and lifts a can, then one whole episode
#                 (detect, code, trajectory, tracks, both verdicts, record, video)
#   make test   - lint, type check, the test suite and the LeRobot reader's check of an export
#                 (make test-fast: the suite without the slow tier)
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

# Three workers on two cores that take tests from each other's queue when idle (the suite's
# episodes differ in length, and many tests wait on a server, a display or a sleeping handler:
# measured on a 2-core machine, the whole suite in 11.1 min with three, 12.7 with two);
# -ra (pyproject's addopts) lists every skip with its reason.
PYTEST := $(BIN)/pytest -n 3 -q --dist worksteal

test: lint
	$(PYTEST)
	$(MAKE) --no-print-directory check-lerobot

test-fast: $(STAMP)
	$(PYTEST) -m "not slow"

bench: $(STAMP)
	for b in benchmarks/*.py; do $(BIN)/python $$b --json; done

clean:
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache

# The documentation: docs/cli.md regenerated from the command's own help (a test fails when
# it is stale), and the site built with mkdocs-material from requirements-docs.lock in an
# environment of its own (.venv-docs) into build/site; any warning fails the build.
.PHONY: cli-reference docs
DOCS_VENV := .venv-docs
DOCS_STAMP := $(DOCS_VENV)/.installed

$(DOCS_STAMP): requirements-docs.lock
	$(PYTHON) -m venv $(DOCS_VENV)
	$(DOCS_VENV)/bin/pip install -q pip==26.3
	$(DOCS_VENV)/bin/pip install -q -r requirements-docs.lock
	touch $(DOCS_STAMP)

cli-reference: $(STAMP)
	$(BIN)/python scripts/cli_reference.py

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(DOCS_VENV)/bin/mkdocs build --strict

# LeRobot's own reader on an export (not part of `make test`): a pinned environment of its
# own (.venv-lerobot, from requirements-lerobot.lock; lerobot's pins conflict with ours), two
# scripted-reference episodes through the bench, exported, and LeRobotDataset loading them
# offline and comparing every frame with what trajgen wrote (scripts/check_lerobot.py).
.PHONY: check-lerobot
LEROBOT_VENV := .venv-lerobot
LEROBOT_STAMP := $(LEROBOT_VENV)/.installed
LEROBOT_CHECK := build/lerobot-check

$(LEROBOT_STAMP): requirements-lerobot.lock requirements-lerobot-nodeps.lock scripts/lerobot-system-deps.sh
	./scripts/lerobot-system-deps.sh
	$(PYTHON) -m venv $(LEROBOT_VENV)
	$(LEROBOT_VENV)/bin/pip install -q pip==26.3
	$(LEROBOT_VENV)/bin/pip install -q -r requirements-lerobot.lock
	$(LEROBOT_VENV)/bin/pip install -q --no-deps -r requirements-lerobot-nodeps.lock
	touch $(LEROBOT_STAMP)

check-lerobot: $(STAMP) $(LEROBOT_STAMP)
	$(BIN)/python scripts/lerobot_fixture.py $(LEROBOT_CHECK)
	HF_HUB_OFFLINE=1 HF_HOME=$(LEROBOT_CHECK)/hf-home $(LEROBOT_VENV)/bin/python \
		scripts/check_lerobot.py $(LEROBOT_CHECK)/dataset $(LEROBOT_CHECK)/expected.npz
