# brsbench-bench task=diagnose data_dir=data/small_races   (a dataset made with 'sweep.defect_location=[ball,inner,outer]')
# Where the defect is: healthy, ball, inner or outer race: accuracy, balanced accuracy, macro-F1, confusion.
name: diagnose
