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

test: $(STAMP)
	NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q

bench: $(STAMP)
	NUMBA_NUM_THREADS=1 $(BIN)/python benchmarks/bench_step.py

clean:
	rm -rf $(VENV) .snakemake .pytest_cache
