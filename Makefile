# Quick start: `make test` (create .venv, install, run the tests) and `make run` (the study).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
CORES  ?= 2

.PHONY: venv test run lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python -m pytest -q

run: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/snakemake --cores $(CORES)

lint: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/snakemake --lint

clean:
	rm -rf $(VENV) .numba_cache

# Benchmarks (scripts, not tests): results/benchmarks/*.csv and *.png; tables in docs/PERFORMANCE.md
.PHONY: bench
bench: $(STAMP)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/step.py
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/box.py
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/run_time_vs_error.py

# Stability stress tests (issue 5): results/stress/*.csv and summary.md; tables in docs/STABILITY.md
.PHONY: stress
stress: $(STAMP)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache CORES=$(CORES) $(BIN)/python benchmarks/stress.py --jobs $(CORES)
