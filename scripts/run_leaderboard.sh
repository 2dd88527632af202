#!/usr/bin/env bash
# The full leaderboard on one dataset: every model, every split, three seeds, both tasks
# (size_shift is a detection split). Usage: scripts/run_leaderboard.sh DATA_DIR RESULTS_DIR
set -euo pipefail
data=${1:-data/small}
results=${2:-results/$(basename "$data")}
bench=${BENCH:-brsbench-bench}
$bench -m data_dir="$data" results_dir="$results" 'model=glob(*)' 'split=glob(*,exclude=sim2real)' task=detect seed=0,1,2
$bench -m data_dir="$data" results_dir="$results" 'model=glob(*)' \
    split=iid,speed_shift,noise_shift,clearance_shift task=size seed=0,1,2
brsbench-leaderboard "$results"
