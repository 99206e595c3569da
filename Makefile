# evorob: every target sets itself up on a fresh machine (venv, Python packages,
# and the Debian packages that offscreen rendering and browser tests need).

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCHSTAMP := $(VENV)/.installed-bench
RLSTAMP := $(VENV)/.installed-rl
SYSSTAMP := $(VENV)/.system-packages
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

# Debian packages: Mesa's software EGL/GL for MuJoCo offscreen rendering,
# Chromium for the labelling page's browser tests.
LINT_PATHS := $(wildcard src tests benchmarks examples)

APT_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libglx-mesa0 chromium

.PHONY: demo test bench rl lint format clean system-packages venv lock check-wheel

demo: $(STAMP)
	$(VENV)/bin/evorob demo --out runs --workers 2

# The tests include the soccer PPO baseline's, so they install the rl extra too.
test: $(RLSTAMP)
	$(VENV)/bin/ruff check $(LINT_PATHS)
	$(VENV)/bin/ruff format --check $(LINT_PATHS)
	$(PY) -m pytest

bench: $(BENCHSTAMP)
	$(PY) benchmarks/run_all.py

lint: $(STAMP)
	$(VENV)/bin/ruff check $(LINT_PATHS)

format: $(STAMP)
	$(VENV)/bin/ruff format $(LINT_PATHS)

venv: $(STAMP)

$(SYSSTAMP):
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" -ne 0 ] && SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
	@mkdir -p $(VENV) && touch $@

# Installs come from the lock files (exact versions and hashes); pyproject.toml
# keeps the ranges for people who `pip install evorob`. `make lock` refreshes them.
# A lock file lists every package, so pip installs it as it is (--no-deps) and
# `pip check` confirms the set is whole: resolving again lets pip 23 fetch a
# newer release for a dependency's extra (google-api-core[grpc] of the rl lock)
# and then refuse it as unpinned.
$(STAMP): pyproject.toml requirements.lock $(SYSSTAMP)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --no-deps --require-hashes -r requirements.lock
	$(PY) -m pip check
	$(PY) -m pip install -q --no-deps -e .
	@touch $@

# The benchmarks' peers (DEAP, gplearn, pyoperon, pymunk): only `make bench` needs them.
$(BENCHSTAMP): requirements-bench.lock $(STAMP)
	$(PY) -m pip install -q --no-deps --require-hashes -r requirements-bench.lock
	$(PY) -m pip check
	@touch $@

# The rl extra (skrl + JAX, 617 MiB, so not in `all` and not needed by `make demo`):
# `make rl` installs it; `make test` does too, so the soccer PPO baseline's tests run.
rl: $(RLSTAMP)

$(RLSTAMP): requirements-rl.lock $(STAMP)
	$(PY) -m pip install -q --no-deps --require-hashes -r requirements-rl.lock
	$(PY) -m pip check
	@touch $@

LOCK_FLAGS := --generate-hashes --universal --python-version 3.11 --quiet

lock: $(STAMP)
	$(PY) -m pip install -q uv
	$(VENV)/bin/uv pip compile pyproject.toml --extra dev $(LOCK_FLAGS) -o requirements.lock
	$(VENV)/bin/uv pip compile pyproject.toml --extra dev --extra bench $(LOCK_FLAGS) \
	  -c requirements.lock -o requirements-bench.lock
	$(VENV)/bin/uv pip compile pyproject.toml --extra dev --extra rl $(LOCK_FLAGS) \
	  -c requirements.lock -o requirements-rl.lock

# The wheel a user installs: built from the tree, installed with its declared
# dependencies (held at the locked versions) into a clean venv, and run.
WHEEL_DIR := build/wheel-check
check-wheel: $(STAMP)
	rm -rf $(WHEEL_DIR) && mkdir -p $(WHEEL_DIR)
	$(PY) -m pip wheel -q --no-deps -w $(WHEEL_DIR) .
	$(PYTHON) -m venv $(WHEEL_DIR)/venv
	sed -e 's/ *\\$$//' -e '/--hash/d' -e '/^ *#/d' requirements.lock > $(WHEEL_DIR)/constraints.txt
	$(WHEEL_DIR)/venv/bin/pip install -q -c $(WHEEL_DIR)/constraints.txt $(WHEEL_DIR)/evorob-*.whl
	$(WHEEL_DIR)/venv/bin/evorob --help > /dev/null
	@echo "check-wheel: the wheel installs in a clean venv and 'evorob --help' runs"

clean:
	rm -rf $(VENV) runs build .pytest_cache .ruff_cache
