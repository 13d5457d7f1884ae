PY := .venv/bin/python
VENV_STAMP := .venv/.installed
LOCK := requirements.lock
EXTRAS := test,dev,dmp,dask,datasets,dm

.PHONY: install lock check-lock test test-fast test-pythons run lint typecheck bench clean

# The venv holds exactly the locked versions (requirements.lock, made from pyproject.toml by
# `make lock`); fwmg itself is installed editable on top, without resolving anything. Then
# every numba kernel is compiled once into its cache (experiments/jit_warmup.py), so that no
# command, test worker or pool worker compiles them again.
$(VENV_STAMP): pyproject.toml $(LOCK)
	test -x $(PY) || python3 -m venv .venv
	$(PY) -m pip install -q "pip==$$(sed -n 's/^pip==//p' $(LOCK))"
	$(PY) -m pip install -q --no-deps -r $(LOCK)
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	$(PY) -m pip check
	$(PY) -m experiments.jit_warmup
	touch $(VENV_STAMP)

install: $(VENV_STAMP)

# Refresh the lock with what PyPI serves now (LOCK_DATE=2026-12-15T00:00:00Z for another date).
lock: $(VENV_STAMP)
	PY=$(PY) tools/lock.sh $(LOCK_DATE)

# The venv's versions against the lock, and the lock against pyproject.toml.
check-lock: $(VENV_STAMP)
	$(PY) -m tools.check_lock

# The suite on both cores (pytest-xdist, 2 workers: the machine's cores; each test is one
# process, so more workers only queue), then the tests marked serial alone (X windows, signals,
# pools, timings). Each run prints its closing summary (the first also its 15 slowest tests);
# either failing fails the target.
# worksteal: each worker starts on half of the tests, the longest first (tests/conftest.py),
# and an idle worker takes over the other's remaining tests, so neither waits on the other.
TEST_WORKERS ?= 2
PYTEST := MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) -m pytest

# The wall time of a run that passed (install apart) goes to .make_test.json, which `make bench`
# reports beside the goal (tools/test_timing.py).
test: $(VENV_STAMP) check-lock
	@date +%s.%N > .make_test.start
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy
	$(PYTEST) -n $(TEST_WORKERS) --dist worksteal -m "not serial" --durations=15
	$(PYTEST) -p no:xdist -m serial
	@$(PY) -m tools.test_timing

test-fast: $(VENV_STAMP)
	$(PY) -m ruff check .
	$(PYTEST) -n $(TEST_WORKERS) --dist worksteal -m "not slow and not serial"
	$(PYTEST) -p no:xdist -m "serial and not slow"

# The oldest and newest supported Pythons that pyenv has here (override: make test-pythons PYTHONS=...).
PYENV_ROOT ?= $(HOME)/.pyenv
PYTHONS ?= $(lastword $(sort $(wildcard $(PYENV_ROOT)/versions/3.10.*/bin/python))) $(lastword $(sort $(wildcard $(PYENV_ROOT)/versions/3.13.*/bin/python)))

test-pythons:
	.ci/check-pythons $(PYTHONS)

run: $(VENV_STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} .venv/bin/fwmg paper

bench: $(VENV_STAMP)
	for f in benchmarks/bench_*.py; do MUJOCO_GL=egl $(PY) $$f || exit 1; done

clean:
	rm -rf .venv .pytest_cache .mypy_cache .ruff_cache
	find fwmg envs experiments tests -name __pycache__ -prune -exec rm -rf {} +  # numba's caches too
