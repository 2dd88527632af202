#!/usr/bin/env bash
# The leaderboard of the `benchmark` preset (216,000 windows) on a 2-core machine: every model
# on every split (seed 0, seeds 1-2 on iid; SEEDS=0,1,2 adds seeds for the feature models
# everywhere), on the fixed test sets (split_seed 0, never subsampled). Two streams share the
# cores, one thread each:
#   torch models: a random 10,000 of the ~130,000 training windows and 3,000 of the ~43,000
#                 validation windows (max_train_windows / max_val_windows, in each record);
#   feature models: every training window, except the RBF SVM (20,000: its fit is quadratic).
# Usage: scripts/run_benchmark_board.sh [DATA_DIR] [RESULTS_DIR]; STREAMS=torch|features|both.
# It writes the board with brsbench-leaderboard; `brsbench-bench` skips nothing, so a rerun
# repeats every run (the feature cache under RESULTS_DIR/_feature_cache is kept).
set -euo pipefail
data=${1:-data/benchmark}
results=${2:-results/benchmark}
bench=${BENCH:-brsbench-bench}
streams=${STREAMS:-both}
detect_splits='iid,size_shift,speed_shift,noise_shift,clearance_shift'
size_splits='iid,speed_shift,noise_shift,clearance_shift'
common=(data_dir="$data" results_dir="$results" n_threads=1)
# seeds 1-2 only where asked (SEEDS=0,1,2), for the feature models: the majority, RMS-kurtosis,
# logreg, envelope-rule and k-NN fits do not depend on the seed at all
seeds=${SEEDS:-0}

# the two streams balance the work (84 and 109 minutes on the 2-core machine): `torch` holds the torch
# models and the SVM, `features` every other feature model
torch_models() {
    local sub=(max_train_windows=10000 max_val_windows=3000)
    local nets=wdcnn_logenv,wdcnn,resnet1d,wdcnn_logenv_speed
    $bench -m "${common[@]}" "${sub[@]}" task=detect split=$detect_splits seed=0 model=$nets
    $bench -m "${common[@]}" "${sub[@]}" task=size split=$size_splits seed=0 model=$nets
    $bench -m "${common[@]}" max_train_windows=20000 task=detect split=$detect_splits \
        seed=$seeds model=svm
    $bench -m "${common[@]}" max_train_windows=20000 task=size split=$size_splits \
        seed=$seeds model=svm
    # seeds 1-2 on iid for every model whose fit depends on its seed (but the forest without
    # the frequency lines): the spread over seeds where the intervals are tightest
    $bench -m "${common[@]}" "${sub[@]}" task=detect,size split=iid seed=1,2 model=$nets
    if [[ $seeds == 0 ]]; then  # SEEDS=0,1,2 has run them
        $bench -m "${common[@]}" task=detect,size split=iid seed=1,2 model=gboost,random_forest
        $bench -m "${common[@]}" max_train_windows=20000 task=detect,size split=iid seed=1,2 \
            model=svm
    fi
}

feature_models() {
    # cheapest first
    local models=majority,rms_kurtosis,logreg,envelope_rule,knn,gboost,random_forest_nofreq,random_forest
    $bench -m "${common[@]}" task=detect split=$detect_splits seed=$seeds model=$models
    $bench -m "${common[@]}" task=size split=$size_splits seed=$seeds model=$models
}

case $streams in
    torch) torch_models ;;
    features) feature_models ;;
    both) torch_models & t=$!; feature_models & f=$!; wait $t; wait $f ;;  # each must succeed
    *) echo "STREAMS must be torch, features or both, got $streams" >&2; exit 2 ;;
esac
${LEADERBOARD:-brsbench-leaderboard} "$results"
