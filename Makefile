# Two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: setup demo test test-libemg bench lint clean

setup: $(STAMP)

# torch first, pinned to the local CPU wheel, so pip never pulls a multi-GB CUDA build.
$(STAMP): pyproject.toml
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e ".[dev]"
	touch $(STAMP)

# The main job on the embedded synthetic default: data summary, then the paper's comparison
# (Plain / RCtx / OCtx x 5 base classifiers + CtxNet) on two subjects (A9 the hard one) with
# 5 outer folds instead of the paper's 10 (under 3 minutes after installation; the full
# protocol: python evaluate.py 'classifiers=[svl,svr,nb,nn,rf,ctxnet]' n_jobs=2), then
# train.py's CtxNet run (checkpoint, metrics, training curve).
DEMO_OUT := outputs/demo
demo: $(STAMP)
	$(BIN)/python -m ctxnet.jobs.summary
	$(BIN)/python evaluate.py subjects=[A1,A9] 'classifiers=[svl,svr,nb,nn,rf,ctxnet]' protocol.n_folds=5 n_jobs=2 out_dir=$(DEMO_OUT)
	$(BIN)/python train.py model=ctxnet subjects=[A1,A9] out_dir=$(DEMO_OUT)/ctxnet
	@echo "tables: $(DEMO_OUT)/tables.md  (LaTeX $(DEMO_OUT)/tables.tex, plots $(DEMO_OUT)/*.png)"
	@echo "train.py CtxNet (OCtx, MLP encoder): $(DEMO_OUT)/ctxnet/{metrics.csv,*/curve.png}"

# Two pytest workers (pytest-xdist): the suite's processes fill both cores (session 16: 5.7
# min against 8.1-8.9 min in one process, 2-core VM); TEST_WORKERS=0 runs it in one. Work
# stealing: a worker left without tests takes some of the other's, so the long end-to-end
# tests do not end the run on one core.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) $(if $(filter 0,$(TEST_WORKERS)),,--dist worksteal)

# LibEMG pins numpy<2: its streaming test runs in a virtual environment of its own (numpy
# 1.26), so the main one keeps numpy 2; the same file checks that features are bit-identical.
LIBEMG_VENV  := .venv-libemg
LIBEMG_STAMP := $(LIBEMG_VENV)/.installed
$(LIBEMG_STAMP): pyproject.toml
	test -d $(LIBEMG_VENV) || $(PYTHON) -m venv $(LIBEMG_VENV)
	$(LIBEMG_VENV)/bin/pip install -q --upgrade pip
	$(LIBEMG_VENV)/bin/pip install -q torch==2.13.0
	$(LIBEMG_VENV)/bin/pip install -q -e ".[libemg]" pytest hypothesis
	$(LIBEMG_VENV)/bin/python -c "import numpy; assert numpy.__version__ < '2', numpy.__version__"
	touch $(LIBEMG_STAMP)

test-libemg: $(LIBEMG_STAMP)
	$(LIBEMG_VENV)/bin/python -m pytest -q -p no:cacheprovider tests/test_online_libemg.py

bench: $(STAMP)
	$(BIN)/python -m benchmarks.features
	$(BIN)/python -m benchmarks.optimisers
	$(BIN)/python -m benchmarks.selection
	$(BIN)/python -m benchmarks.protocol
	$(BIN)/python -m benchmarks.ctxnet --settings synthetic
	$(BIN)/python -m benchmarks.latency

lint: $(STAMP)
	$(BIN)/ruff check ctxnet tests benchmarks train.py evaluate.py

clean:
	rm -rf $(VENV) $(LIBEMG_VENV) outputs multirun .pytest_cache
