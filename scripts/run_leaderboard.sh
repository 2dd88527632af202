#!/usr/bin/env bash
# The full leaderboard on one dataset: every model, every split, three seeds, both tasks
# (size_shift is a detection split), on fixed test sets (split_seed 0). The adapting WDCNNs adapt
# only on sim2real (scripts/run_sim2real.sh); resnet1d_logenv, the slowest, runs on iid.
# Usage: scripts/run_leaderboard.sh DATA_DIR RESULTS_DIR
set -euo pipefail
data=${1:-data/small}
results=${2:-results/$(basename "$data")}
bench=${BENCH:-brsbench-bench}
models='glob(*,exclude=[wdcnn_adabn,wdcnn_dann,wdcnn_coral,wdcnn_selftrain,resnet1d_logenv])'
$bench -m data_dir="$data" results_dir="$results" "model=$models" \
    'split=glob(*,exclude=sim2real)' task=detect seed=0,1,2 n_threads=2
$bench -m data_dir="$data" results_dir="$results" "model=$models" \
    split=iid,speed_shift,noise_shift,clearance_shift task=size seed=0,1,2 n_threads=2
$bench -m data_dir="$data" results_dir="$results" model=resnet1d_logenv split=iid \
    task=detect,size seed=0 n_threads=2
${LEADERBOARD:-brsbench-leaderboard} "$results"
