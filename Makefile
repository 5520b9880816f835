# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export NUMBA_CACHE_DIR ?= $(CURDIR)/.cache/numba
export GAITATLAS_CACHE ?= $(CURDIR)/.cache/gaitatlas

.PHONY: demo test test-heavy venv bench coldstart clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/gaitatlas demo

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

# the tests that compile for minutes (outside CI's 30 minutes)
test-heavy: $(STAMP)
	$(BIN)/python -m pytest -q -m heavy

bench: $(STAMP)
	$(BIN)/python benchmarks/poincare_map.py

# cold (empty kernel cache) vs warm `gaitatlas demo`, in temporary cache folders
coldstart: $(STAMP)
	$(BIN)/python benchmarks/coldstart.py

clean:
	rm -rf $(VENV) .cache build *.egg-info
