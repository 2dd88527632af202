#!/usr/bin/env bash
# The sim-to-real track on the target's healthy history: import the real CWRU drive-end
# files, generate the cwru_history preset on their healthy history (the first half of
# recording 97), and train the given models on detect, size and diagnose, testing on the real
# windows that were not history (split=sim2real drops the history windows and says how many);
# print the board, with the one-class controls fitted on the history beside the others.
# Usage: scripts/run_history.sh [MODELS] [SEEDS] [PRESET]   (defaults: a fast set, 0, cwru_history)
#        CWRU=../shared/data/cwru  RESULTS=results/history_<preset>  TASKS=detect,size,diagnose
set -euo pipefail
models=${1:-random_forest,logreg,envelope_rule,majority,wdcnn}
seeds=${2:-0}
preset=${3:-cwru_history}
cwru=${CWRU:-../shared/data/cwru}
results=${RESULTS:-results/history_$preset}
bin=${BIN:-}
tasks=${TASKS:-detect,size,diagnose}
if [ ! -f "$cwru/97.mat" ]; then
    echo "no CWRU recordings at $cwru (set CWRU=...); skipping the history track"
    exit 0
fi
"${bin}brsbench-import" source=cwru src_dir="$cwru" out_dir=data/cwru_real progress=false
"${bin}brsbench-generate" dataset="$preset" background_dir=data/cwru_real \
    out_dir="data/$preset" progress=false n_threads=null
"${bin}brsbench-bench" -m data_dir="data/$preset" results_dir="$results" model="$models" \
    task="$tasks" split=sim2real split.test_dir=data/cwru_real normalize=recording \
    seed="$seeds"
"${bin}brsbench-leaderboard" "$results" --no-plots
