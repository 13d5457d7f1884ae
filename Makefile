PY := .venv/bin/python
VENV_STAMP := .venv/.installed

.PHONY: test test-fast test-pythons run lint typecheck bench clean

$(VENV_STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv .venv
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[test,dev,dmp,dask,datasets,dm]'
	touch $(VENV_STAMP)

test: $(VENV_STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) -m pytest

test-fast: $(VENV_STAMP)
	$(PY) -m ruff check .
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) -m pytest -m "not slow"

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
