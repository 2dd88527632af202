#!/usr/bin/env bash
# How the sim-to-real scores move when the preset's randomisation ranges are narrowed or
# widened (issue: decisions that transfer). Each width scales every randomize range of the
# preset about its centre (randomize_width; log scale for a positive range); the widths are
# fixed here, chosen by nothing real. Width 1 is the board itself (RESULTS_1, its seed 0).
# Usage: scripts/run_sensitivity.sh [PRESET] [WIDTHS] [MODELS]
#        (defaults: cwru, "0.5 1.5", knn,svm,gboost,random_forest_nofreq,wdcnn)
#        CWRU=../shared/data/cwru  RESULTS=results/sensitivity  RESULTS_1=results/sim2real_cwru
set -euo pipefail
preset=${1:-cwru}
widths=${2:-0.5 1.5}
models=${3:-knn,svm,gboost,random_forest_nofreq,wdcnn}
cwru=${CWRU:-../shared/data/cwru}
results=${RESULTS:-results/sensitivity}
bin=${BIN:-}
tasks=${TASKS:-detect,size,diagnose}
if [ ! -f "$cwru/97.mat" ]; then
    echo "no CWRU recordings at $cwru (set CWRU=...); skipping"
    exit 0
fi
[ -f data/cwru_real/manifest.json ] || "${bin}brsbench-import" source=cwru src_dir="$cwru" \
    out_dir=data/cwru_real progress=false
for w in $widths; do
    name="${preset}_w${w/./p}"
    "${bin}brsbench-generate" dataset="$preset" name="$name" randomize_width="$w" \
        out_dir="data/$name" progress=false n_threads=null
    "${bin}brsbench-bench" -m data_dir="data/$name" results_dir="$results/$name" \
        model="$models" task="$tasks" split=sim2real split.test_dir=data/cwru_real \
        normalize=recording seed=0
    "${bin}brsbench-leaderboard" "$results/$name" --no-plots > /dev/null
done
"${bin}python" scripts/sensitivity_table.py --preset "$preset" --results "$results" \
    --widths $widths --base "${RESULTS_1:-results/sim2real_$preset}"
