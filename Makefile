# brsbench: the two set-up commands are `make run` (the main job on its small default) and
# `make test` (the test suite). Each installs everything it needs into .venv first.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

.PHONY: install run sim2real history board-benchmark test test-slow bench analysis clean

# torch==2.13.0 is the CPU build on these machines' local disk; an unpinned torch would pull a
# multi-GB CUDA build, so it is installed first wherever no torch is present.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install "torch==2.13.0"
	$(PY) -m pip install -e ".[torch,test]"
	touch $(STAMP)

install: $(STAMP)

# the main job: generate the small dataset, train and evaluate a fast subset of models on both
# tasks, print the leaderboard (scripts/run_leaderboard.sh runs every model, split and seed)
MAIN_MODELS ?= random_forest,logreg,rms_kurtosis,envelope_rule,majority,wdcnn,wdcnn_logenv
run: $(STAMP)
	$(VENV)/bin/brsbench-generate dataset=small out_dir=data/small progress=false
	$(VENV)/bin/brsbench-bench -m data_dir=data/small results_dir=results/main \
	    model=$(MAIN_MODELS) task=detect,size split=iid seed=0 n_threads=2
	$(VENV)/bin/brsbench-leaderboard results/main --no-plots

# the sim-to-real track on the small CWRU-rig preset, when ../shared/data/cwru is there:
# import the real drive-end files, train on synthetic, test on real, print the board with its
# controls (scripts/run_sim2real.sh cwru 0,1,2 runs the full preset and three seeds)
sim2real: $(STAMP)
	BIN=$(VENV)/bin/ scripts/run_sim2real.sh cwru_small 0

# the sim-to-real track on the target's healthy history (README "Training on your machine's
# healthy history"): cwru_history on recording 97's first half, tested on the rest (2 minutes)
history: $(STAMP)
	BIN=$(VENV)/bin/ scripts/run_history.sh random_forest,logreg,envelope_rule,majority 0

# the `benchmark` preset's board as published in docs/results/benchmark: 216,000 windows
# (3.3 GiB, about 2 minutes to generate), then every model on every split at seed 0 and seeds
# 1-2 on iid (scripts/run_benchmark_board.py: one longest-first queue on two workers; its
# docstring says what is subsampled)
board-benchmark: $(STAMP)
	$(VENV)/bin/brsbench-generate dataset=benchmark out_dir=data/benchmark progress=false
	$(VENV)/bin/python scripts/run_benchmark_board.py data/benchmark results/benchmark

test: $(STAMP)
	$(VENV)/bin/pytest

test-slow: $(STAMP)
	$(VENV)/bin/pytest -m slow

bench: $(STAMP)
	$(PY) scripts/bench_simulator.py

# the figures and tables of the README's analysis section (33 s on 2 cores)
analysis: $(STAMP)
	$(VENV)/bin/brsbench-bifurcation out_dir=results/bifurcation progress=false
	mkdir -p docs/results/bifurcation
	cp results/bifurcation/bifurcation.png results/bifurcation/motion.md \
	    results/bifurcation/motion.csv docs/results/bifurcation/
	$(VENV)/bin/brsbench-paper --out docs/paper

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache
