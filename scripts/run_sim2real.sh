#!/usr/bin/env bash
# The sim-to-real track: generate a CWRU-rig preset, import the real CWRU files, train every
# model on the synthetic windows (per-recording normalisation) and test on the real ones, with
# their controls; print the board.
# Usage: scripts/run_sim2real.sh [PRESET] [SEEDS] [MODELS]   (defaults: cwru_small, 0, a fast set)
#        CWRU=../shared/data/cwru  RESULTS=results/sim2real_<preset>
#        TASKS=detect,size,diagnose (diagnose needs a preset whose sweep places race defects)
#        REAL=<the real dataset's folder>  IMPORT_ARGS=<brsbench-import's keys for it>
# The real recordings: the drive-end import (data/cwru_real: the 44 drive-end files and 97 at
# the drive-end accelerometer); for a fan-end preset (cwru_fe, cwru_fe_small) the fan-end one
# (data/cwru_fe_real: the ball files 282-293 and 97 at the fan-end accelerometer, acc_yh2).
# Either can be set by hand, e.g.
#   REAL=data/cwru_fe_real IMPORT_ARGS="cwru_sensor=FE channel=acc_yh2 name=cwru_fe_real" \
#       scripts/run_sim2real.sh cwru_fe 0 knn,random_forest
set -euo pipefail
preset=${1:-cwru_small}
seeds=${2:-0}
models=${3:-random_forest,logreg,envelope_rule,majority,wdcnn,wdcnn_adabn}
cwru=${CWRU:-../shared/data/cwru}
results=${RESULTS:-results/sim2real_$preset}
bin=${BIN:-}
tasks=${TASKS:-detect,size}
case "$preset" in
    cwru_fe*) real=${REAL:-data/cwru_fe_real}
              import_args=${IMPORT_ARGS-cwru_sensor=FE channel=acc_yh2 name=cwru_fe_real} ;;
    *)        real=${REAL:-data/cwru_real}
              import_args=${IMPORT_ARGS-} ;;
esac
if [ ! -f "$cwru/97.mat" ]; then
    echo "no CWRU recordings at $cwru (set CWRU=...); skipping the sim-to-real track"
    exit 0
fi
"${bin}brsbench-generate" dataset="$preset" out_dir="data/$preset" progress=false n_threads=null
# shellcheck disable=SC2086  # IMPORT_ARGS is a list of key=value words
"${bin}brsbench-import" source=cwru src_dir="$cwru" out_dir="$real" progress=false $import_args
"${bin}brsbench-bench" -m data_dir="data/$preset" results_dir="$results" model="$models" \
    task="$tasks" split=sim2real split.test_dir="$real" normalize=recording \
    seed="$seeds"
"${bin}brsbench-leaderboard" "$results" --no-plots
