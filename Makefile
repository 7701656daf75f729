# Two commands on a fresh machine (Python 3.11 + pip): `make run` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c constraints.txt -e ".[pipeline,test]"
	touch $(STAMP)

# the main job: the paper reproduction pipeline at full resolution (d0 = 0.01 m) on 2 cores
run: $(STAMP)
	$(BIN)/snakemake -c2

# two single-thread workers, one per core (pytest-xdist); --dist loadfile keeps a test file on one
# worker, so a module fixture (the pipeline's DAG run, the long-wave ensemble) runs once; files go
# out longest first (tests/conftest.py SLOW_FILES_FIRST), not by their number of tests
test: $(STAMP)
	NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder

bench: $(STAMP)
	NUMBA_NUM_THREADS=1 $(BIN)/python benchmarks/bench_step.py

clean:
	rm -rf $(VENV) .snakemake .pytest_cache
