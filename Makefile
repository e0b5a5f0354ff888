# Quick start: `make test` (create .venv, install, run the tests) and `make run` (the study).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
CORES  ?= 2

.PHONY: venv test run lint clean progress

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

# The suite in $(CORES) pytest-xdist workers, one test file per worker at a time (a file's
# module-scoped runs are made once); the numba kernels compile into the shared cache.
# More pytest options: make test PYTEST_ARGS="--durations=10"
PYTEST_ARGS ?=
test: $(STAMP)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python -m pytest -q -n $(CORES) --dist loadfile $(PYTEST_ARGS)

run: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/snakemake --cores $(CORES)

# The summary of a study still running, beside snakemake: results/progress/summary.md and .csv
# (`make progress PROFILE=figures`; without PROFILE the one in params/study.yaml).
progress: $(STAMP)
	$(BIN)/python workflow/scripts/progress.py $(if $(PROFILE),--profile $(PROFILE))

lint: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/snakemake --lint

clean:
	rm -rf $(VENV) .numba_cache

# SLURM integration tests (cluster/README.md): install and start a one-node SLURM cluster on this
# machine (needs root), add snakemake-executor-plugin-slurm to the venv, run the tests marked slurm.
.PHONY: test-slurm
test-slurm: $(STAMP)
	bash cluster/install_slurm.sh
	bash cluster/start_slurm.sh
	$(BIN)/python -c 'import snakemake_executor_plugin_slurm' 2>/dev/null || $(BIN)/python -m pip install -e '.[slurm]'
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python -m pytest -m slurm tests/slurm -p no:cacheprovider -v -rA

# Performance benchmarks (scripts, not tests): results/benchmarks/*.csv and *.png; tables in docs/performance.md
.PHONY: bench
bench: $(STAMP)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/step.py
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/threads.py
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/box.py
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/allocation.py
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python benchmarks/run_time_vs_error.py

# Stability stress tests and the paper scheme's disc noise (studies/README.md): results/stress/*.csv and
# summary.md, results/studies/disc_noise.*; tables in docs/stability.md
.PHONY: stress
stress: $(STAMP)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache CORES=$(CORES) $(BIN)/python studies/stress.py --jobs $(CORES)
	NUMBA_CACHE_DIR=$(CURDIR)/.numba_cache $(BIN)/python studies/disc_noise.py --jobs $(CORES)
