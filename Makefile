# Two commands on a fresh machine (Python 3.11 + pip): `make run` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test bench bench-peers clean

# uv installs the pinned wheels in parallel (~22 s with byte-compiling, against ~54 s for pip, on a
# fresh clone); where uv cannot reach an index (a pip-only mirror), pip installs the same pins
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt uv && \
	  $(BIN)/uv pip install --python $(BIN)/python -q --compile-bytecode -c constraints.txt -e ".[pipeline,test]" || \
	  { $(BIN)/pip install -q --upgrade pip && $(BIN)/pip install -q -c constraints.txt -e ".[pipeline,test]"; }
	touch $(STAMP)

# the main job: the paper reproduction pipeline at full resolution (d0 = 0.01 m) on 2 cores. The
# engine is compiled into the numba cache first, on both cores (mps/warm.py: ~30 s on a clean
# checkout instead of ~65 s on one core inside the first run; seconds after)
run: $(STAMP)
	$(BIN)/python -m mps warm
	$(BIN)/snakemake -c2

# two single-thread workers, one per core (pytest-xdist); --dist loadfile keeps a test file on one
# worker, so a module fixture (the pipeline's DAG run, the long-wave ensemble) runs once; files go
# out longest first (tests/conftest.py SLOW_FILES_FIRST), not by their number of tests. The
# engine's kernels of every scheme are compiled into the numba cache first (mps/warm.py, under a
# minute on a clean checkout, seconds after): the pipeline tests copy the checkout with its
# caches, and a copy made from a cold cache would compile the engine again, once per copy
test: $(STAMP)
	$(BIN)/python -m mps warm --scheme paper --scheme stabilized --scheme enhanced
	NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder

bench: $(STAMP)
	NUMBA_NUM_THREADS=1 $(BIN)/python benchmarks/bench_step.py

# PySPH's dam break against ours (benchmarks/bench_peers.py): time to solution at 1 and 2 threads and
# the surge fronts against Martin & Moyce. PySPH from PYSPH_PYTHON (an interpreter that has it, e.g.
# a venv with `pip install pysph==1.0b2`) or from this venv with the `peers` extra
# (`$(BIN)/pip install -c constraints.txt -e ".[peers]"`); without it, ours only.
# BENCH_ARGS: e.g. --quick, --threads 1, --repeat 3
bench-peers: $(STAMP)
	$(BIN)/python benchmarks/bench_peers.py $(if $(PYSPH_PYTHON),--pysph-python $(PYSPH_PYTHON)) $(BENCH_ARGS)

clean:
	rm -rf $(VENV) .snakemake .pytest_cache
