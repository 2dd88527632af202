# brsbench-bench split=sim2real split.test_dir=data/cwru_real data_dir=data/cwru
# Train on the synthetic dataset, test on every window the task poses of a real dataset
# imported by brsbench-import (the ball tasks leave race faults out). Validation (early
# stopping, the rig-shift score a user reads to choose a model): rig_shift, the fifth of the
# simulations whose randomised rig lies furthest toward a corner of the rig space drawn from
# split_seed, a region no training simulation reaches (brsbench.datasets.splits.
# rig_shift_region); random: a stratified fifth, as before.
# target_part: which real windows a model that adapts (adabn, dann, coral, self_training,
# envelope_families_coral) sees, unlabelled: "test", every window of test_dir whatever its
# condition, the test windows among them (transductive; the windows a task scores are chosen
# by their labels, those an adapter sees never are); "first_half", the first half in time of
# each real recording (by window index), the run then scored on the second half;
# "dir", every window of another real import, target_dir (the machine's recordings of unknown
# condition, say), whose labels are never read.
# history_recordings: the recordings of test_dir that the user knows were healthy (e.g. [97]):
# the first history_fraction (null: 0.5) of each (by window index) is the machine's healthy
# history, held out of training and testing alike, read by the one-class controls and by the
# "history" correction (each model's healthy decision set so that 99 % of the history is
# called healthy). With target_part=first_half, the first half is taken of what the history
# leaves; with target_part=dir, the other import is the user's and may hold anything.
# validate_adapted: a model that adapts is validated as it is used (true; null is true): a
# copy of it, trained alike, adapted to validation windows (unlabelled) as target_part chose
# the real ones (test: all of them, each scored; first_half: each validation simulation's
# first half, the second halves scored; dir: every other validation simulation of each
# class, the others scored), so that its validation score, the pick and the val offsets see
# the adaptation at work on rigs it has not seen; false reads every validation window
# through the model adapted to the real target (half the training of a torch adapter).
name: sim2real
test_dir: ???
fractions: [0.8, 0.2, 0.0]
validation: rig_shift
target_part: test
target_dir: null
history_recordings: null
history_fraction: null
validate_adapted: true
