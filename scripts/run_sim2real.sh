#!/usr/bin/env bash
# The sim-to-real track: generate a CWRU-rig preset, import the real CWRU drive-end files,
# train every model on the synthetic windows (per-recording normalisation) and test on the
# real ones, with their controls; print the board.
# Usage: scripts/run_sim2real.sh [PRESET] [SEEDS] [MODELS]   (defaults: cwru_small, 0, a fast set)
#        CWRU=../shared/data/cwru  RESULTS=results/sim2real_<preset>
#        TASKS=detect,size,diagnose (diagnose needs a preset whose sweep places race defects)
set -euo pipefail
preset=${1:-cwru_small}
seeds=${2:-0}
models=${3:-random_forest,logreg,envelope_rule,majority,wdcnn,wdcnn_adabn}
cwru=${CWRU:-../shared/data/cwru}
results=${RESULTS:-results/sim2real_$preset}
bin=${BIN:-}
tasks=${TASKS:-detect,size}
if [ ! -f "$cwru/97.mat" ]; then
    echo "no CWRU recordings at $cwru (set CWRU=...); skipping the sim-to-real track"
    exit 0
fi
"${bin}brsbench-generate" dataset="$preset" out_dir="data/$preset" progress=false n_threads=null
"${bin}brsbench-import" source=cwru src_dir="$cwru" out_dir=data/cwru_real progress=false
"${bin}brsbench-bench" -m data_dir="data/$preset" results_dir="$results" model="$models" \
    task="$tasks" split=sim2real split.test_dir=data/cwru_real normalize=recording \
    seed="$seeds"
"${bin}brsbench-leaderboard" "$results" --no-plots
